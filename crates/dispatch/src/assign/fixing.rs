//! Reduced-cost fixing: which columns can be dropped from the assignment MIP without losing
//! any solution at least as good as a known one.
//!
//! Take any row prices `y` (request rows `= 1`, vehicle rows `≤ 1`; in practice the LP
//! relaxation's duals) and the reduced costs `d_j = c_j − Σ_i y_i a_ij`. For every integer
//! feasible selection `x`,
//!
//! ```text
//! c·x = Σ_i y_i (A x)_i + d·x  ≥  L + d·x,   L = Σ_requests y_r + Σ_vehicles min(0, y_v),
//! ```
//!
//! because request rows are exactly 1 and vehicle rows are 0 or 1. With `N = Σ_k min(0, d_k)`
//! (0 at an LP optimum; it absorbs numerical noise), a selection that uses column `j` costs at
//! least `L + N + d_j`. So if that exceeds the objective `U` of a known valid selection, no
//! selection with `x_j = 1` beats it and `x_j` is fixed to 0. Every optimal selection — in
//! particular every optimum of the full MIP — uses only kept columns, and so does the known
//! selection itself. The argument holds for *any* `y`, so the result does not depend on the LP
//! solver's accuracy; a tolerance only guards the floating-point sums. Slack columns
//! (`χ_r`, one row, cost `c_ko`) are treated the same way.
//!
//! Valid inequalities `Σ_j a_kj x_j ≤ b_k` with `a_kj ≥ 0` ([`super::cuts`]'s odd sets) are
//! rows like the vehicle rows: every valid selection gives them a value in `[0, b_k]`, so
//! with prices `π_k` (≤ 0 at an LP optimum) they add `Σ_k min(0, π_k b_k)` to `L` and take
//! `π_k a_kj` off the reduced cost of column `j`. Their prices come from the LP with the
//! cuts, whose bound is stronger, so fixing removes more.

use super::cuts::OddSet;
use super::AssignmentProblem;

/// Row prices: one per request row, one per vehicle (0 for vehicles without columns), one
/// per cut row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Prices {
    /// Per request.
    pub request: Vec<f64>,
    /// Per vehicle.
    pub vehicle: Vec<f64>,
    /// Per cut: the cut and its price.
    pub cuts: Vec<(OddSet, f64)>,
}

/// What survives fixing.
#[derive(Clone, Debug, PartialEq)]
pub struct Kept {
    /// Per column of the problem: may be 1 in a selection at least as good as the known one.
    pub columns: Vec<bool>,
    /// Per request: its slack may be used (false also for requests that have none).
    pub slacks: Vec<bool>,
    /// The lower bound `L + N` on every selection's objective.
    pub bound: f64,
}

impl Kept {
    /// Number of kept columns (slacks included).
    pub fn count(&self) -> usize {
        self.columns.iter().filter(|k| **k).count() + self.slacks.iter().filter(|k| **k).count()
    }
}

/// Reduced cost `c_j − Σ_i y_i a_ij` of every column.
pub fn reduced_costs(p: &AssignmentProblem, y: &Prices) -> Vec<f64> {
    let mut d: Vec<f64> = p
        .columns
        .iter()
        .map(|c| {
            c.cost
                - y.vehicle[c.vehicle as usize]
                - c.requests
                    .iter()
                    .map(|&r| y.request[r as usize])
                    .sum::<f64>()
        })
        .collect();
    for (cut, price) in &y.cuts {
        for (&j, &a) in cut.columns().iter().zip(cut.coefficients()) {
            d[j as usize] -= price * f64::from(a);
        }
    }
    d
}

/// Applies reduced-cost fixing with prices `y` against a valid selection of objective `upper`.
pub fn fix(p: &AssignmentProblem, y: &Prices, upper: f64) -> Kept {
    fix_with(p, y, &reduced_costs(p, y), upper)
}

/// [`fix`] with the columns' reduced costs under `y` already computed ([`reduced_costs`]).
pub fn fix_with(p: &AssignmentProblem, y: &Prices, col_d: &[f64], upper: f64) -> Kept {
    let slack_d: Vec<Option<f64>> = p
        .slack
        .iter()
        .zip(&y.request)
        .map(|(s, yr)| s.map(|c| c - yr))
        .collect();
    let mut used_vehicle = vec![false; p.n_vehicles];
    for c in &p.columns {
        used_vehicle[c.vehicle as usize] = true;
    }
    let l: f64 = y.request.iter().sum::<f64>()
        + y.vehicle
            .iter()
            .zip(&used_vehicle)
            .filter(|(_, u)| **u)
            .map(|(v, _)| v.min(0.0))
            .sum::<f64>()
        + y.cuts
            .iter()
            .map(|(cut, pi)| (pi * f64::from(cut.rhs())).min(0.0))
            .sum::<f64>();
    let n: f64 = col_d.iter().map(|d| d.min(0.0)).sum::<f64>()
        + slack_d.iter().flatten().map(|d| d.min(0.0)).sum::<f64>();
    let bound = l + n;
    // Guards the floating-point sums (costs are seconds, at most ~1e7 in total).
    let scale = 1.0
        + upper.abs()
        + y.request.iter().map(|v| v.abs()).sum::<f64>()
        + y.vehicle.iter().map(|v| v.abs()).sum::<f64>()
        + y.cuts
            .iter()
            .map(|(cut, pi)| pi.abs() * f64::from(cut.rhs()))
            .sum::<f64>();
    let tol = 1e-9 * scale + 1e-6;
    let keep = |d: f64| bound + d <= upper + tol;
    Kept {
        columns: col_d.iter().map(|&d| keep(d)).collect(),
        slacks: slack_d.iter().map(|d| d.is_some_and(keep)).collect(),
        bound,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assign::{Column, Selection};

    fn col(vehicle: u32, requests: &[u32], cost: f64) -> Column {
        Column {
            vehicle,
            trip: 0,
            requests: requests.to_vec(),
            cost,
        }
    }

    /// Request 0 is served at 5 by vehicle 0 or at 50 by vehicle 1, or pays 100.
    fn one_request() -> AssignmentProblem {
        AssignmentProblem {
            n_vehicles: 2,
            n_requests: 1,
            columns: vec![col(0, &[0], 5.0), col(1, &[0], 50.0)],
            slack: vec![Some(100.0)],
            hint: None,
        }
    }

    #[test]
    fn zero_prices_keep_what_is_cheap_enough() {
        let p = one_request();
        let y = Prices {
            request: vec![0.0],
            vehicle: vec![0.0, 0.0],
            cuts: Vec::new(),
        };
        // Known selection: column 0, objective 5. Bound L = 0, so anything costing > 5 goes.
        let upper = p.evaluate(&Selection { columns: vec![0] }).expect("valid");
        let k = fix(&p, &y, upper);
        assert_eq!(k.columns, vec![true, false]);
        assert_eq!(k.slacks, vec![false]);
    }

    #[test]
    fn optimal_duals_fix_dominated_columns() {
        // y_r = 5 is dual optimal.
        let p = one_request();
        let y = Prices {
            request: vec![5.0],
            vehicle: vec![0.0, 0.0],
            cuts: Vec::new(),
        };
        let k = fix(&p, &y, 5.0);
        assert!((k.bound - 5.0).abs() < 1e-12);
        assert_eq!(k.columns, vec![true, false]);
        // A worse known selection keeps more.
        let k = fix(&p, &y, 60.0);
        assert_eq!(k.columns, vec![true, true]);
        assert_eq!(k.slacks, vec![false]);
    }
}
