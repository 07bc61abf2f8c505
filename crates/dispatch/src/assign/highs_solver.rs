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
        let mut lp_bound = None;
        let warm = match solve_once(p, warm, cfg, false) {
            Ok(Ok(out)) => return Ok(out),
            // Fractional LP: a greedy guided by the LP values may beat the plain greedy as the
            // MIP's incumbent (what a time limit returns if HiGHS finds nothing better).
            Ok(Err((values, bound))) => {
                lp_bound = Some(bound);
                let guided = super::greedy::lp_guided(p, &values);
                match (p.evaluate(&guided), p.evaluate(warm)) {
                    (Some(g), Some(w)) if g < w => guided,
                    (Some(_), None) => guided,
                    _ => warm.clone(),
                }
            }
            Err(_) => warm.clone(),
        };
        let warm_obj = p.evaluate(&warm);
        let mip = solve_once(p, &warm, cfg, true);
        let mut out = match mip {
            Ok(Ok(out)) => {
                let obj = p.evaluate(&Selection {
                    columns: out.columns.clone(),
                });
                match (obj, warm_obj) {
                    (None, Some(_)) => SolverOutput {
                        columns: warm.columns.clone(),
                        status: format!("{} (no valid incumbent; warm start kept)", out.status),
                        gap: f64::INFINITY,
                    },
                    (Some(o), Some(w)) if o > w => SolverOutput {
                        columns: warm.columns.clone(),
                        status: format!("{} (warm start kept)", out.status),
                        gap: f64::INFINITY,
                    },
                    _ => out,
                }
            }
            // No incumbent from HiGHS (e.g. a time limit hit first): keep the warm start.
            Ok(Err(_)) | Err(_) if warm_obj.is_some() && lp_bound.is_some() => SolverOutput {
                columns: warm.columns.clone(),
                status: "MIP stopped without incumbent (LP-guided warm start kept)".into(),
                gap: f64::INFINITY,
            },
            Ok(Err(_)) => return Err(SolverError("MIP returned no solution".into())),
            Err(e) => return Err(e),
        };
        // A time limit may stop HiGHS before it has a bound: report the gap to the LP bound.
        if !out.gap.is_finite() {
            if let (Some(lb), Some(obj)) = (
                lp_bound,
                p.evaluate(&Selection {
                    columns: out.columns.clone(),
                }),
            ) {
                out.gap = if obj.abs() > 1e-9 {
                    ((obj - lb) / obj.abs()).max(0.0)
                } else {
                    0.0
                };
            }
        }
        Ok(out)
    }
}

/// One HiGHS run; with `integer = false` the LP relaxation (no time limit), returned only if
/// integral (otherwise `Err((values, objective))` with the fractional column values).
fn solve_once(
    p: &AssignmentProblem,
    warm: &Selection,
    cfg: &SolverConfig,
    integer: bool,
) -> Result<Result<SolverOutput, (Vec<f64>, f64)>, SolverError> {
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
        if cfg.time_limit_s > 0.0 && integer {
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
                return Ok(Err((
                    vals[..p.columns.len()].to_vec(),
                    solved.objective_value(),
                )));
            }
            let columns = (0..p.columns.len()).filter(|&c| vals[c] > 0.5).collect();
            let status = "Optimal (integral LP)".to_string();
            return Ok(Ok(SolverOutput {
                columns,
                status,
                gap: 0.0,
            }));
        }
        let columns = (0..p.columns.len()).filter(|&c| vals[c] > 0.5).collect();
        let gap = solved.mip_gap();
        Ok(Ok(SolverOutput {
            columns,
            status: format!("{status:?}"),
            gap,
        }))
    }
}
