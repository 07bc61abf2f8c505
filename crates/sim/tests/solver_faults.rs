//! Solver faults injected into a whole run: errors, "time limit without incumbent", and
//! invalid solutions. Every such epoch falls back to the greedy assignment, is counted, and the
//! run completes with the auditor clean.

use ridepool_dispatch::assign::highs_solver::HighsSolver;
use ridepool_dispatch::assign::{
    AssignmentProblem, AssignmentSolver, Selection, SolverError, SolverOutput,
};
use ridepool_dispatch::config::SolverConfig;
use ridepool_dispatch::rebalance::pnas::PnasRebalancer;
use ridepool_dispatch::Dispatcher;
use ridepool_sim::{load, Scenario};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Fails in turn: error, no incumbent, infeasible status, invalid answer, then works once.
struct Flaky {
    calls: AtomicUsize,
}

impl AssignmentSolver for Flaky {
    fn name(&self) -> &'static str {
        "flaky"
    }
    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        match self.calls.fetch_add(1, Ordering::SeqCst) % 5 {
            0 => Err(SolverError("injected: HiGHS run failed".into())),
            1 => Err(SolverError(
                "injected: status ReachedTimeLimit, no incumbent".into(),
            )),
            2 => Err(SolverError("injected: status Infeasible".into())),
            3 => Ok(SolverOutput {
                columns: (0..p.columns.len()).collect(),
                status: "Optimal".into(),
                gap: 0.0,
                prices: None,
            }),
            _ => HighsSolver.solve(p, warm, cfg),
        }
    }
}

#[test]
fn faults_fall_back_and_the_run_stays_clean() {
    let s = Scenario {
        vehicles: 25,
        window: "08:00-08:10".into(),
        ..Default::default()
    };
    let inputs = load::load(&s).expect("inputs");
    let d = Dispatcher::with_parts(
        s.dispatch_config().expect("config"),
        Box::new(Flaky {
            calls: AtomicUsize::new(0),
        }),
        Box::new(PnasRebalancer),
    );
    let res = ridepool_sim::simulate_with(&s, &inputs, &d, &AtomicBool::new(false), &mut |_| {})
        .expect("run");
    let sm = &res.summary;
    assert!(sm.complete);
    assert_eq!(sm.audit_violations, 0, "{:?}", res.audit_messages);
    assert_eq!(sm.n_served + sm.n_rejected, sm.n_requests);
    assert!(sm.ilp_fallbacks >= 4, "fallbacks {}", sm.ilp_fallbacks);
    let statuses: Vec<&str> = res
        .epochs
        .iter()
        .filter(|e| e.ilp_fallback)
        .map(|e| e.ilp_status.as_str())
        .collect();
    assert!(statuses.iter().any(|s| s.contains("no incumbent")));
    assert!(statuses.iter().any(|s| s.contains("invalid solution")));
    assert!(res
        .epochs
        .iter()
        .filter(|e| e.ilp_fallback)
        .all(|e| (e.objective - e.greedy_objective).abs() < 1e-6));
}

#[test]
fn interruption_marks_the_run_incomplete() {
    let s = Scenario {
        vehicles: 25,
        window: "08:00-08:10".into(),
        ..Default::default()
    };
    let inputs = load::load(&s).expect("inputs");
    let stop = AtomicBool::new(false);
    let mut epochs = 0;
    let res = ridepool_sim::simulate(&s, &inputs, &stop, &mut |_| {
        epochs += 1;
        if epochs == 5 {
            stop.store(true, Ordering::SeqCst);
        }
    })
    .expect("run");
    assert!(!res.summary.complete);
    assert_eq!(res.epochs.len(), 5);
}
