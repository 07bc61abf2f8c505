//! The assignment ILP in HiGHS (the only module that links the solver).

use super::{AssignmentProblem, AssignmentSolver, Selection, SolverError, SolverOutput};
use crate::config::SolverConfig;
use highs::{ColProblem, HighsModelStatus, Sense};

/// HiGHS MIP solver.
#[derive(Clone, Copy, Debug, Default)]
pub struct HighsSolver;

impl AssignmentSolver for HighsSolver {
    fn name(&self) -> &'static str {
        "highs"
    }

    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        // The LP relaxation first: set-partitioning LPs of this kind are usually integral, and
        // an integral LP optimum is an ILP optimum. HiGHS's MIP machinery costs milliseconds
        // even on tiny problems, so this saves most of the ILP time.
        if let Ok(Some(out)) = solve_once(p, warm, cfg, false) {
            return Ok(out);
        }
        solve_once(p, warm, cfg, true)?
            .ok_or_else(|| SolverError("MIP returned no solution".into()))
    }
}

/// One HiGHS run; with `integer = false` the LP relaxation, returned only if integral.
fn solve_once(
    p: &AssignmentProblem,
    warm: &Selection,
    cfg: &SolverConfig,
    integer: bool,
) -> Result<Option<SolverOutput>, SolverError> {
    {
        let mut pb = ColProblem::default();
        let mut vrow = vec![None; p.n_vehicles];
        for c in &p.columns {
            let v = c.vehicle as usize;
            if vrow[v].is_none() {
                vrow[v] = Some(pb.add_row(..=1.0));
            }
        }
        let rrow: Vec<_> = (0..p.n_requests).map(|_| pb.add_row(1.0..=1.0)).collect();
        for c in &p.columns {
            let mut coefs = Vec::with_capacity(c.requests.len() + 1);
            if let Some(row) = vrow[c.vehicle as usize] {
                coefs.push((row, 1.0));
            }
            coefs.extend(c.requests.iter().map(|&r| (rrow[r as usize], 1.0)));
            pb.add_column_with_integrality(c.cost, 0.0..=1.0, &coefs, integer);
        }
        let mut slack_cols = Vec::new();
        for (r, s) in p.slack.iter().enumerate() {
            if let Some(cost) = s {
                pb.add_column_with_integrality(*cost, 0.0..=1.0, [(rrow[r], 1.0)], integer);
                slack_cols.push(r);
            }
        }
        let n_cols = p.columns.len() + slack_cols.len();
        let mut model = pb
            .try_optimise(Sense::Minimise)
            .map_err(|e| SolverError(format!("{e:?}")))?;
        model.make_quiet();
        let set = |m: &mut highs::Model, k: &str, v: f64| {
            m.try_set_option(k, v)
                .map_err(|e| SolverError(format!("option {k}: {e:?}")))
        };
        if cfg.time_limit_s > 0.0 {
            set(&mut model, "time_limit", cfg.time_limit_s)?;
        }
        set(&mut model, "mip_rel_gap", cfg.mip_gap)?;
        model
            .try_set_option("threads", cfg.threads as i32)
            .map_err(|e| SolverError(format!("option threads: {e:?}")))?;
        // Warm start: chosen columns and the slacks of what they leave uncovered.
        let mut x = vec![0.0; n_cols];
        let mut covered = vec![false; p.n_requests];
        for &c in &warm.columns {
            x[c] = 1.0;
            for &r in &p.columns[c].requests {
                covered[r as usize] = true;
            }
        }
        for (k, &r) in slack_cols.iter().enumerate() {
            if !covered[r] {
                x[p.columns.len() + k] = 1.0;
            }
        }
        if n_cols > 0 && integer {
            model
                .try_set_solution(Some(&x), None, None, None)
                .map_err(|e| SolverError(format!("warm start: {e:?}")))?;
        }
        let solved = model
            .try_solve()
            .map_err(|e| SolverError(format!("run: {e:?}")))?;
        let status = solved.status();
        let usable = matches!(
            status,
            HighsModelStatus::Optimal
                | HighsModelStatus::ReachedTimeLimit
                | HighsModelStatus::ReachedIterationLimit
                | HighsModelStatus::ObjectiveBound
                | HighsModelStatus::ObjectiveTarget
                | HighsModelStatus::ReachedSolutionLimit
        );
        if !usable {
            return Err(SolverError(format!("status {status:?}")));
        }
        let sol = solved.get_solution();
        let vals = sol.columns();
        if vals.len() != n_cols {
            return Err(SolverError(format!(
                "{} values for {n_cols} columns (no incumbent)",
                vals.len()
            )));
        }
        if !integer {
            let fractional = vals.iter().any(|&x| x > 1e-7 && x < 1.0 - 1e-7);
            if status != HighsModelStatus::Optimal || fractional {
                return Ok(None);
            }
            let columns = (0..p.columns.len()).filter(|&c| vals[c] > 0.5).collect();
            let status = "Optimal (integral LP)".to_string();
            return Ok(Some(SolverOutput {
                columns,
                status,
                gap: 0.0,
            }));
        }
        let columns = (0..p.columns.len()).filter(|&c| vals[c] > 0.5).collect();
        let gap = solved.mip_gap();
        Ok(Some(SolverOutput {
            columns,
            status: format!("{status:?}"),
            gap,
        }))
    }
}
