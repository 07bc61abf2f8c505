//! Triangle clique cuts for the assignment LP.
//!
//! Number the rows of the ILP globally: vehicle `v` is row `v`, request `r` is row
//! `n_vehicles + r`; a column covers its vehicle's row and its requests' rows, a slack column
//! only its request's row. Take any three rows `T`. Two columns that each cover at least two
//! rows of `T` share a row (two 2-subsets of a 3-set meet), so no valid selection holds both:
//!
//! ```text
//! Σ_{j : |rows(j) ∩ T| ≥ 2} x_j ≤ 1        for every valid selection x.
//! ```
//!
//! The LP relaxation does not know this. Its typical fractional optimum at the peak is an odd
//! cycle: vehicle 1 takes `{a, b}` at ½, vehicle 2 `{b, c}` at ½, vehicle 3 `{a, c}` at ½, so
//! three requests are served by 1½ trips and the LP bound lies about half a penalty `c_ko`
//! below the integer optimum. That gap is what made the exact MIP slow: reduced-cost fixing
//! against a gap of ~4,000–10,000 s keeps nearly every column (40–80k), and HiGHS then spends
//! 0.5–1 s at the root of a model that size. The triangle cut over `{a, b, c}` cuts that
//! point off.
//!
//! [`separate`] finds triangles violated by an LP point: for two columns with positive value
//! that share a row `b`, a row `a` of the first only and a row `c` of the second only give
//! `T = {a, b, c}`; it is kept if the columns covering two of its rows sum to more than 1.
//! A [`Triangle`] holds every column of the problem that covers two of its rows (the cut
//! "lifted" to all columns), so it is valid by construction whatever point it was found from.
//! Measured on the full-day scenario's 17:30–17:50 (a prototype with the same separation,
//! re-solving from scratch; 34 fractional LPs): one to four rounds of 1–33 cuts made 13 of the
//! 34 LPs integral, among them one whose MIP had stopped at its 1 s limit with an incumbent
//! 9,273 s above the optimum; in the 12 others whose optimum the MIP found, the bound came
//! within 7–77 s of it (from 103–406 s without cuts).

use super::AssignmentProblem;
use std::collections::HashSet;

/// A violated point must exceed the cut's right-hand side 1 by this much.
const MIN_VIOLATION: f64 = 1e-6;

/// Per global row, the columns that cover it (columns are not slack columns).
pub struct RowIndex {
    columns_of_row: Vec<Vec<u32>>,
}

impl RowIndex {
    /// The index of `p`.
    pub fn new(p: &AssignmentProblem) -> Self {
        let mut columns_of_row = vec![Vec::new(); p.n_vehicles + p.n_requests];
        for (j, c) in p.columns.iter().enumerate() {
            columns_of_row[c.vehicle as usize].push(j as u32);
            for &r in &c.requests {
                columns_of_row[p.n_vehicles + r as usize].push(j as u32);
            }
        }
        RowIndex { columns_of_row }
    }
}

/// The values that occur at least twice in `sorted` (ascending), once each.
fn repeated<T: PartialEq + Copy>(sorted: &[T]) -> impl Iterator<Item = T> + '_ {
    sorted
        .chunk_by(|a, b| a == b)
        .filter(|run| run.len() >= 2)
        .map(|run| run[0])
}

/// The global rows of column `j`: its vehicle's, then its requests'.
fn rows_of(p: &AssignmentProblem, j: usize) -> impl Iterator<Item = u32> + '_ {
    let c = &p.columns[j];
    std::iter::once(c.vehicle).chain(c.requests.iter().map(|&r| p.n_vehicles as u32 + r))
}

/// One triangle cut: its three rows, ascending, and every column covering at least two.
#[derive(Clone, Debug, PartialEq)]
pub struct Triangle {
    rows: [u32; 3],
    columns: Vec<u32>,
}

impl Triangle {
    /// The cut over rows `rows` (distinct, ascending) of `p`.
    pub fn new(p: &AssignmentProblem, index: &RowIndex, rows: [u32; 3]) -> Self {
        let lists = rows.map(|r| &index.columns_of_row[r as usize]);
        // A column in two or three of the rows' lists is in the cut.
        let mut all: Vec<u32> = lists.iter().flat_map(|l| l.iter().copied()).collect();
        all.sort_unstable();
        let columns: Vec<u32> = repeated(&all).collect();
        debug_assert!(columns
            .iter()
            .all(|&j| rows_of(p, j as usize).filter(|r| rows.contains(r)).count() >= 2));
        Triangle { rows, columns }
    }

    /// The three rows.
    pub fn rows(&self) -> [u32; 3] {
        self.rows
    }

    /// Columns with coefficient 1 (indices into the problem's columns), ascending.
    pub fn columns(&self) -> &[u32] {
        &self.columns
    }

    /// `Σ x_j` over the cut's columns.
    pub fn activity(&self, values: &[f64]) -> f64 {
        self.columns.iter().map(|&j| values[j as usize]).sum()
    }
}

/// Triangles violated by `values` (one per column of `p`), not among `known`, at most `max`
/// of them, most violated first (ties by rows), so the result depends only on the inputs.
pub fn separate(
    p: &AssignmentProblem,
    index: &RowIndex,
    values: &[f64],
    known: &HashSet<[u32; 3]>,
    max: usize,
) -> Vec<Triangle> {
    let positive: Vec<usize> = (0..p.columns.len())
        .filter(|&j| values[j] > MIN_VIOLATION)
        .collect();
    let mut positive_of_row: Vec<Vec<usize>> = vec![Vec::new(); p.n_vehicles + p.n_requests];
    for &j in &positive {
        for r in rows_of(p, j) {
            positive_of_row[r as usize].push(j);
        }
    }
    let mut tried: HashSet<[u32; 3]> = HashSet::new();
    let mut found: Vec<(f64, Triangle)> = Vec::new();
    for &a in &positive {
        if values[a] >= 1.0 - MIN_VIOLATION {
            continue;
        }
        let rows_a: Vec<u32> = rows_of(p, a).collect();
        for &shared in &rows_a {
            for &b in &positive_of_row[shared as usize] {
                if b <= a || values[b] >= 1.0 - MIN_VIOLATION {
                    continue;
                }
                let rows_b: Vec<u32> = rows_of(p, b).collect();
                for &x in rows_a.iter().filter(|r| !rows_b.contains(r)) {
                    for &z in rows_b.iter().filter(|r| !rows_a.contains(r)) {
                        let mut t = [x, shared, z];
                        t.sort_unstable();
                        if known.contains(&t) || !tried.insert(t) {
                            continue;
                        }
                        // Activity over the positive columns (the others are 0).
                        let mut near: Vec<usize> = t
                            .iter()
                            .flat_map(|&r| positive_of_row[r as usize].iter().copied())
                            .collect();
                        near.sort_unstable();
                        let activity: f64 = repeated(&near).map(|j| values[j]).sum();
                        if activity > 1.0 + MIN_VIOLATION {
                            found.push((activity, Triangle::new(p, index, t)));
                        }
                    }
                }
            }
        }
    }
    found.sort_by(|(va, ta), (vb, tb)| vb.total_cmp(va).then(ta.rows.cmp(&tb.rows)));
    found.truncate(max);
    found.into_iter().map(|(_, t)| t).collect()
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

    /// Three vehicles, three requests, one pair trip each: the LP's ½-cycle.
    fn cycle() -> AssignmentProblem {
        AssignmentProblem {
            n_vehicles: 3,
            n_requests: 3,
            columns: vec![
                col(0, &[0, 1], 10.0),
                col(1, &[1, 2], 10.0),
                col(2, &[0, 2], 10.0),
                col(0, &[0], 50.0),
            ],
            slack: vec![Some(100.0); 3],
        }
    }

    #[test]
    fn the_half_cycle_is_cut_off_and_the_cut_is_valid() {
        let p = cycle();
        let index = RowIndex::new(&p);
        let half = [0.5, 0.5, 0.5, 0.0];
        let cuts = separate(&p, &index, &half, &HashSet::new(), 10);
        // Requests 0, 1, 2 are rows 3, 4, 5.
        let t = cuts
            .iter()
            .find(|t| t.rows() == [3, 4, 5])
            .expect("the request triangle");
        assert_eq!(t.columns(), &[0, 1, 2]);
        assert!(t.activity(&half) > 1.0);
        // Every valid selection satisfies every cut found.
        for mask in 0u32..16 {
            let sel = Selection {
                columns: (0..4).filter(|&c| mask & (1 << c) != 0).collect(),
            };
            if p.evaluate(&sel).is_some() {
                let mut x = [0.0; 4];
                for &c in &sel.columns {
                    x[c] = 1.0;
                }
                for t in &cuts {
                    assert!(t.activity(&x) <= 1.0, "{sel:?} violates {t:?}");
                }
            }
        }
        // An integral point violates nothing.
        assert!(separate(&p, &index, &[1.0, 0.0, 0.0, 0.0], &HashSet::new(), 10).is_empty());
    }
}
