//! Many columns added to a HiGHS model in one call: the crate's only `unsafe` code.
//!
//! The `highs` crate adds columns one at a time (`Highs_addCol`), and each call pays HiGHS's
//! whole per-call cost: assessing the new data, updating the simplex instance, invalidating
//! the model status. Pricing ([`super::highs_solver`]) adds hundreds of columns between two
//! LP runs. Measured with callgrind over 17:00–17:10 of the full-day scenario
//! (`valgrind --tool=callgrind ridepool --threads 1 simulate --config
//! experiments/scenarios/nyc-full-day.toml --window 17:00-17:10`): 141,862 single calls cost
//! 1.14 G instructions, about 8,000 per column, 3.0 % of the run. HiGHS's C API has
//! `Highs_addCols` for a batch, which the safe crate does not wrap, so this module does, on
//! the model's own pointer ([`highs::Model::as_mut_ptr`]).
//!
//! The safety argument is local: [`ColumnBatch`] only grows through [`ColumnBatch::push`],
//! which keeps its arrays consistent (one cost, lower and upper bound and start per column;
//! one row index and value per entry, starts ascending), and every call passes their
//! lengths with their pointers. HiGHS checks every row index against the model and
//! returns an error status for a bad one, which becomes a [`SolverError`].
#![allow(unsafe_code)]

use super::SolverError;
use highs_sys::HighsInt;

/// Columns in compressed-column form, to be added to a model at once.
#[derive(Clone, Debug, Default)]
pub(super) struct ColumnBatch {
    costs: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    starts: Vec<HighsInt>,
    indices: Vec<HighsInt>,
    values: Vec<f64>,
}

impl ColumnBatch {
    /// Appends a column of cost `cost`, bounds `[lower, upper]` (`f64::INFINITY` for none)
    /// and the given `(row index, coefficient)` entries.
    pub(super) fn push(
        &mut self,
        cost: f64,
        lower: f64,
        upper: f64,
        entries: impl IntoIterator<Item = (usize, f64)>,
    ) -> Result<(), SolverError> {
        self.starts.push(count(self.indices.len())?);
        self.costs.push(cost);
        self.lower.push(lower);
        self.upper.push(upper);
        for (row, value) in entries {
            self.indices.push(count(row)?);
            self.values.push(value);
        }
        Ok(())
    }

    /// Number of columns.
    pub(super) fn len(&self) -> usize {
        self.costs.len()
    }

    /// Adds every column to `model`, after its existing ones, in the order pushed, each
    /// nonbasic where `start` says.
    pub(super) fn add_to(&self, model: &mut highs::Model, start: Start) -> Result<(), SolverError> {
        if self.costs.is_empty() {
            return Ok(());
        }
        match start {
            Start::Lower => self.add_with_lower(model, &self.lower),
            Start::Upper => self.add_at_upper(model),
        }
    }

    /// [`Start::Upper`]: HiGHS places a new column whose bounds are of equal size at its
    /// upper bound, and changing them to the real ones keeps that status. So the columns go
    /// in with `[-upper, upper]` and then get `[lower, upper]`; each upper bound must be
    /// finite and above both 0 and the lower bound.
    fn add_at_upper(&self, model: &mut highs::Model) -> Result<(), SolverError> {
        if let Some(k) = (0..self.len()).find(|&k| {
            !(self.upper[k].is_finite() && self.upper[k] > self.lower[k] && self.upper[k] > 0.0)
        }) {
            return Err(SolverError(format!(
                "priced column {k} has bounds [{}, {}]: none to start at",
                self.lower[k], self.upper[k]
            )));
        }
        let mirrored: Vec<f64> = self.upper.iter().map(|&u| -u).collect();
        // SAFETY: the model pointer is live and borrowed mutably for the call; HiGHS reads
        // nothing through it but its own instance.
        let first = unsafe { highs_sys::Highs_getNumCol(model.as_mut_ptr()) };
        self.add_with_lower(model, &mirrored)?;
        let last = first + count(self.len())? - 1;
        // SAFETY: as above; `lower` and `upper` hold one value per added column, which is
        // the number of columns from `first` to `last` inclusive that HiGHS reads.
        let status = unsafe {
            highs_sys::Highs_changeColsBoundsByRange(
                model.as_mut_ptr(),
                first,
                last,
                self.lower.as_ptr(),
                self.upper.as_ptr(),
            )
        };
        self.check(status, "bounding")
    }

    /// Adds every column to `model` with lower bounds `lower` (one per column), in one
    /// `Highs_addCols` call.
    fn add_with_lower(&self, model: &mut highs::Model, lower: &[f64]) -> Result<(), SolverError> {
        if lower.len() != self.costs.len() {
            return Err(SolverError(format!(
                "{} lower bounds for {} columns",
                lower.len(),
                self.costs.len()
            )));
        }
        let (n, nnz) = (count(self.costs.len())?, count(self.indices.len())?);
        // SAFETY: `model.as_mut_ptr()` is a live Highs instance owned by `model`, borrowed
        // mutably for the call. `costs`, `lower` (checked above), `upper` and `starts` each
        // hold `n` values and `indices` and `values` each hold `nnz` (`push` appends to them
        // together), so every pointer is valid for the length HiGHS reads; HiGHS copies the
        // data and keeps no pointer. Row indices out of range are rejected by HiGHS with an
        // error status.
        let status = unsafe {
            highs_sys::Highs_addCols(
                model.as_mut_ptr(),
                n,
                self.costs.as_ptr(),
                lower.as_ptr(),
                self.upper.as_ptr(),
                nnz,
                self.starts.as_ptr(),
                self.indices.as_ptr(),
                self.values.as_ptr(),
            )
        };
        self.check(status, "adding")
    }

    /// HiGHS's `status` of a call on the batch as a result; `doing` names the call.
    fn check(&self, status: HighsInt, doing: &str) -> Result<(), SolverError> {
        if status == highs_sys::kHighsStatusOk {
            Ok(())
        } else {
            Err(SolverError(format!(
                "{doing} {} priced columns: HiGHS status {status}",
                self.len()
            )))
        }
    }
}

/// Where added columns start, nonbasic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Start {
    /// Where HiGHS places a new column: at the bound nearer to zero (the lower one for
    /// `[0, u]`).
    Lower,
    /// At the upper bound, where a negative reduced cost is dual feasible, so the dual
    /// simplex re-solves without a phase 1.
    Upper,
}

/// `n` as HiGHS's integer type; an error past its range.
fn count(n: usize) -> Result<HighsInt, SolverError> {
    HighsInt::try_from(n).map_err(|_| SolverError(format!("{n} exceeds HiGHS's index range")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use highs::{ColProblem, HighsModelStatus, Sense};

    /// A quiet model with one row `x0 = 1` and its column `x0 ≥ 0` of cost `cost`.
    fn one_row_model(cost: f64) -> highs::Model {
        let mut pb = ColProblem::default();
        let r0 = pb.add_row(1.0..=1.0);
        pb.add_column(cost, 0.0.., [(r0, 1.0)]);
        let mut model = pb.optimise(Sense::Minimise);
        model.make_quiet();
        model
    }

    /// min x0 + 2 x1 + 3 x2 with x0 + x1 + x2 = 1 and x1 + x2 ≥ 1 (rows 0 and 1), the last two
    /// columns added by a batch after a first solve: the optimum moves from infeasible to x1.
    #[test]
    fn batch_adds_columns_with_their_entries() {
        let mut pb = ColProblem::default();
        let r0 = pb.add_row(1.0..=1.0);
        let _r1 = pb.add_row(1.0..);
        pb.add_column(1.0, 0.0.., [(r0, 1.0)]);
        let mut model = pb.optimise(Sense::Minimise);
        model.make_quiet();
        let solved = model.solve();
        assert_eq!(solved.status(), HighsModelStatus::Infeasible);
        let mut model = highs::Model::from(solved);
        let mut batch = ColumnBatch::default();
        batch
            .push(2.0, 0.0, f64::INFINITY, [(0, 1.0), (1, 1.0)])
            .expect("push");
        batch
            .push(3.0, 0.0, f64::INFINITY, [(0, 1.0), (1, 1.0)])
            .expect("push");
        assert_eq!(batch.len(), 2);
        batch.add_to(&mut model, Start::Lower).expect("added");
        let solved = model.solve();
        assert_eq!(solved.status(), HighsModelStatus::Optimal);
        assert_eq!(solved.get_solution().columns(), &[0.0, 1.0, 0.0]);
        assert!((solved.objective_value() - 2.0).abs() < 1e-9);
    }

    /// HiGHS's status of every column of `model` (0 at lower, 1 basic, 2 at upper).
    fn column_statuses(model: &mut highs::Model) -> Vec<HighsInt> {
        // SAFETY: the pointer is live; the arrays hold one value per column and per row, the
        // lengths HiGHS writes.
        unsafe {
            let ptr = model.as_mut_ptr();
            let (cols, rows) = (
                highs_sys::Highs_getNumCol(ptr),
                highs_sys::Highs_getNumRow(ptr),
            );
            let mut col = vec![-1; cols as usize];
            let mut row = vec![-1; rows as usize];
            let status = highs_sys::Highs_getBasis(ptr, col.as_mut_ptr(), row.as_mut_ptr());
            assert_eq!(status, highs_sys::kHighsStatusOk);
            col
        }
    }

    /// min 5 x0 + 2 x1 + 3 x2 with x0 + x1 + x2 = 1, x1 and x2 added after a first solve
    /// with bounds [0, 1]: `Start::Lower` leaves them at 0, `Start::Upper` at 1, and both
    /// re-solve to x1 = 1.
    #[test]
    fn columns_added_at_upper_start_there_and_reach_the_same_optimum() {
        for at_upper in [false, true] {
            let solved = one_row_model(5.0).solve();
            assert_eq!(solved.status(), HighsModelStatus::Optimal);
            let mut model = highs::Model::from(solved);
            let mut batch = ColumnBatch::default();
            batch.push(2.0, 0.0, 1.0, [(0, 1.0)]).expect("push");
            batch.push(3.0, 0.0, 1.0, [(0, 1.0)]).expect("push");
            let start = if at_upper { Start::Upper } else { Start::Lower };
            batch.add_to(&mut model, start).expect("added");
            let status = if at_upper { 2 } else { 0 };
            assert_eq!(column_statuses(&mut model), vec![1, status, status]);
            let solved = model.solve();
            assert_eq!(solved.status(), HighsModelStatus::Optimal);
            assert_eq!(solved.get_solution().columns(), &[0.0, 1.0, 0.0]);
            assert!((solved.objective_value() - 2.0).abs() < 1e-9);
        }
    }

    #[test]
    fn columns_without_a_finite_upper_bound_cannot_start_there() {
        let mut model = one_row_model(1.0);
        let mut batch = ColumnBatch::default();
        batch
            .push(1.0, 0.0, f64::INFINITY, [(0, 1.0)])
            .expect("push");
        assert!(batch.add_to(&mut model, Start::Upper).is_err());
    }

    #[test]
    fn a_row_index_out_of_range_is_an_error() {
        let mut model = one_row_model(1.0);
        let mut batch = ColumnBatch::default();
        batch
            .push(1.0, 0.0, f64::INFINITY, [(5, 1.0)])
            .expect("push");
        assert!(batch.add_to(&mut model, Start::Lower).is_err());
    }
}
