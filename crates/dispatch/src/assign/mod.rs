//! The assignment ILP: choose at most one trip per vehicle so that every request is covered
//! exactly once or pays the penalty `c_ko` (not allowed for requests assigned earlier).
//!
//! Costs are incremental: a column's cost is its route cost minus the vehicle's
//! passengers-only route cost, so "no trip" costs 0 and the objective equals the total delay of
//! everyone served plus `c_ko` per unassigned request (minus a constant).
//!
//! [`greedy`] gives a valid warm start; a [`AssignmentSolver`] (HiGHS by default,
//! [`highs_solver`]) improves it. Whatever the solver returns is validated; if it fails or
//! returns something unusable the greedy solution is used and the reason recorded.

pub mod compare;
pub mod cuts;
pub mod decompose;
pub mod fixing;
pub mod greedy;
mod highs_batch;
pub mod highs_solver;

use serde::{Deserialize, Serialize};

/// One column: vehicle `vehicle` takes trip `trip` (index into its trips).
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Vehicle index.
    pub vehicle: u32,
    /// Trip index within that vehicle's trips.
    pub trip: u32,
    /// Pool indices of the requests covered.
    pub requests: Vec<u32>,
    /// Incremental cost, seconds.
    pub cost: f64,
}

/// The ILP instance.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AssignmentProblem {
    /// Vehicles (rows `≤ 1`).
    pub n_vehicles: usize,
    /// Requests (rows `= 1`).
    pub n_requests: usize,
    /// Columns.
    pub columns: Vec<Column>,
    /// Per request: the penalty of leaving it unassigned, or `None` if it must be covered.
    pub slack: Vec<Option<f64>>,
    /// Row prices a solver may start from, if any (the dispatcher passes the previous
    /// epoch's LP duals of the vehicles and requests still there). Only where a solve
    /// starts depends on them, never its answer's objective.
    pub hint: Option<RowPrices>,
}

/// Prices of the ILP's rows, per vehicle and per request (`None`: not known), as one
/// solve hands them to the next: what [`SolverOutput::prices`] returns and
/// [`AssignmentProblem::hint`] takes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RowPrices {
    /// Per vehicle row.
    pub vehicle: Vec<Option<f64>>,
    /// Per request row.
    pub request: Vec<Option<f64>>,
}

impl RowPrices {
    /// Every price unknown, for `n_vehicles` and `n_requests` rows.
    pub fn unknown(n_vehicles: usize, n_requests: usize) -> Self {
        RowPrices {
            vehicle: vec![None; n_vehicles],
            request: vec![None; n_requests],
        }
    }
}

/// A choice of columns.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Selection {
    /// Chosen column indices, ascending.
    pub columns: Vec<usize>,
}

impl AssignmentProblem {
    /// Objective of a selection (incremental costs + penalties), or `None` if it is invalid:
    /// a vehicle with two trips, a request covered twice, or a must-cover request uncovered.
    pub fn evaluate(&self, sel: &Selection) -> Option<f64> {
        let mut vehicle_used = vec![false; self.n_vehicles];
        let mut covered = vec![false; self.n_requests];
        let mut obj = 0.0;
        for &c in &sel.columns {
            let col = self.columns.get(c)?;
            let v = col.vehicle as usize;
            if std::mem::replace(vehicle_used.get_mut(v)?, true) {
                return None;
            }
            for &r in &col.requests {
                if std::mem::replace(covered.get_mut(r as usize)?, true) {
                    return None;
                }
            }
            obj += col.cost;
        }
        for (r, &cov) in covered.iter().enumerate() {
            if !cov {
                obj += self.slack[r]?;
            }
        }
        Some(obj)
    }

    /// Number of rows the ILP has (vehicle rows with at least one column, plus request rows).
    pub fn rows(&self) -> usize {
        let mut used = vec![false; self.n_vehicles];
        for c in &self.columns {
            used[c.vehicle as usize] = true;
        }
        used.iter().filter(|u| **u).count() + self.n_requests
    }
}

/// What a solver returned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverOutput {
    /// Chosen columns (values > 0.5).
    pub columns: Vec<usize>,
    /// Solver status text.
    pub status: String,
    /// Relative MIP gap reported.
    pub gap: f64,
    /// The duals of the LP relaxation (before any cut), where the solver solved one: the
    /// next epoch's [`AssignmentProblem::hint`].
    pub prices: Option<RowPrices>,
}

/// A solver failure.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("assignment solver: {0}")]
pub struct SolverError(pub String);

/// The seam to the MIP solver (so faults can be injected in tests).
pub trait AssignmentSolver: Send + Sync {
    /// Solves `p`, warm-started from `warm`.
    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &crate::config::SolverConfig,
    ) -> Result<SolverOutput, SolverError>;
    /// Short name for reports.
    fn name(&self) -> &'static str;
}

/// A shared solver (so a caller can keep a handle on one it lent to a dispatcher, as
/// [`compare::Compare`]'s records are read after a run; `Arc<dyn AssignmentSolver>` also
/// picks a solver at run time, as `compare_solvers` does).
impl<S: AssignmentSolver + ?Sized> AssignmentSolver for std::sync::Arc<S> {
    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &crate::config::SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        (**self).solve(p, warm, cfg)
    }
    fn name(&self) -> &'static str {
        (**self).name()
    }
}
