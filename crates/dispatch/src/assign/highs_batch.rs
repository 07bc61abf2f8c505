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
//! one row index and value per entry, starts ascending), and [`ColumnBatch::add_to`] passes
//! their lengths with their pointers. HiGHS checks every row index against the model and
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

    /// Adds every column to `model`, after its existing ones, in the order pushed.
    pub(super) fn add_to(&self, model: &mut highs::Model) -> Result<(), SolverError> {
        if self.costs.is_empty() {
            return Ok(());
        }
        let (n, nnz) = (count(self.costs.len())?, count(self.indices.len())?);
        // SAFETY: `model.as_mut_ptr()` is a live Highs instance owned by `model`, borrowed
        // mutably for the call. `costs`, `lower`, `upper` and `starts` each hold `n` values and
        // `indices` and `values` each hold `nnz` (`push` appends to them together), so every
        // pointer is valid for the length HiGHS reads; HiGHS copies the data and keeps no
        // pointer. Row indices out of range are rejected by HiGHS with an error status.
        let status = unsafe {
            highs_sys::Highs_addCols(
                model.as_mut_ptr(),
                n,
                self.costs.as_ptr(),
                self.lower.as_ptr(),
                self.upper.as_ptr(),
                nnz,
                self.starts.as_ptr(),
                self.indices.as_ptr(),
                self.values.as_ptr(),
            )
        };
        if status == highs_sys::kHighsStatusOk {
            Ok(())
        } else {
            Err(SolverError(format!(
                "adding {} priced columns: HiGHS status {status}",
                self.len()
            )))
        }
    }
}

/// `n` as HiGHS's integer type; an error past its range.
fn count(n: usize) -> Result<HighsInt, SolverError> {
    HighsInt::try_from(n).map_err(|_| SolverError(format!("{n} exceeds HiGHS's index range")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use highs::{ColProblem, HighsModelStatus, Sense};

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
        batch.add_to(&mut model).expect("added");
        let solved = model.solve();
        assert_eq!(solved.status(), HighsModelStatus::Optimal);
        assert_eq!(solved.get_solution().columns(), &[0.0, 1.0, 0.0]);
        assert!((solved.objective_value() - 2.0).abs() < 1e-9);
    }

    #[test]
    fn a_row_index_out_of_range_is_an_error() {
        let mut pb = ColProblem::default();
        let r0 = pb.add_row(1.0..=1.0);
        pb.add_column(1.0, 0.0.., [(r0, 1.0)]);
        let mut model = pb.optimise(Sense::Minimise);
        model.make_quiet();
        let mut batch = ColumnBatch::default();
        batch
            .push(1.0, 0.0, f64::INFINITY, [(5, 1.0)])
            .expect("push");
        assert!(batch.add_to(&mut model).is_err());
    }
}
