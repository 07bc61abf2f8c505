//! Each change made to the assignment solver for the full-day run changes no epoch's
//! objective on a real run: the full-day scenario's evening peak on Manhattan (3,000 vehicles,
//! the synthesized Monday at its own scale, Ω/Δ 300/600), where the LP relaxations are
//! fractional and both MIP stages run. Every epoch's problem is solved by the stock solver
//! (HiGHS's default MIP settings, the multi-vehicle components as one problem) and by the
//! current one (each component on its own, in parallel; MIP stages without HiGHS's presolve
//! and heuristics; triangle and odd-set cuts on fractional LPs; every LP solved by pricing, a
//! round of cuts sharing a HiGHS run with the columns priced in, the LP's cuts as rows of
//! the MIP stages),
//! and by each change alone; no limit is set, so every answer is optimal and the objectives
//! must be equal. The current solver chooses its pricing start by the previous epoch's duals
//! (the dispatcher's hint, here the deciding stock solver's), and the test checks that those
//! hints priced most of the rows it saw.

mod common;

use ridepool_dispatch::assign::compare::{Compare, Comparison};
use ridepool_dispatch::assign::decompose::Decomposing;
use ridepool_dispatch::assign::highs_solver::{HighsSolver, HighsStockSolver, HighsWith, Steps};
use ridepool_dispatch::assign::AssignmentSolver;
use ridepool_dispatch::assign::{AssignmentProblem, Selection, SolverError, SolverOutput};
use ridepool_dispatch::config::SolverConfig;
use ridepool_dispatch::Dispatcher;
use ridepool_sim::config::DemandSpec;
use ridepool_sim::{load, Scenario};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// Passes every problem to `inner`, counting the request rows its hint priced.
struct Hinted<S> {
    inner: S,
    rows: AtomicUsize,
    priced: AtomicUsize,
}

impl<S: AssignmentSolver> AssignmentSolver for Hinted<S> {
    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        let priced = p
            .hint
            .as_ref()
            .map_or(0, |h| h.request.iter().flatten().count());
        self.rows.fetch_add(p.n_requests, Ordering::Relaxed);
        self.priced.fetch_add(priced, Ordering::Relaxed);
        self.inner.solve(p, warm, cfg)
    }
    fn name(&self) -> &'static str {
        "hinted"
    }
}

/// The evening peak of `experiments/scenarios/nyc-full-day.toml` from a cold start, with no
/// MIP limit (the demand still drawn over the whole day, so these are the day's requests).
fn peak() -> Scenario {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../experiments/scenarios/nyc-full-day.toml");
    let mut s = Scenario::from_file(&file).expect("scenario");
    s.window = "18:00-18:08".into();
    s.dispatch.solver.time_limit_s = 0.0;
    match &mut s.demand {
        DemandSpec::Zones { day_window, .. } => *day_window = Some("00:00-24:00".into()),
        other => panic!("the full-day scenario's demand is {other:?}, not zones"),
    }
    s
}

/// Runs `s` with `reference` deciding and `candidate` solving alongside; every comparison.
fn shadow<A: AssignmentSolver + 'static, B: AssignmentSolver + 'static>(
    s: &Scenario,
    inputs: &load::Loaded,
    reference: A,
    candidate: B,
) -> Vec<Comparison> {
    let cfg = s.dispatch_config().expect("config");
    let compare = Arc::new(Compare::new(reference, candidate));
    let d = Dispatcher::with_solver(cfg, inputs.history.as_ref(), Box::new(compare.clone()))
        .expect("dispatcher");
    let res = ridepool_sim::simulate_with(s, inputs, &d, &AtomicBool::new(false), &mut |_| {})
        .expect("run");
    assert_eq!(res.summary.audit_violations, 0, "{:?}", res.audit_messages);
    compare.records()
}

fn assert_same_objectives(recs: &[Comparison], what: &str) {
    assert!(!recs.is_empty(), "{what}: no problems solved");
    for (i, r) in recs.iter().enumerate() {
        assert!(!r.limited(), "{what}: problem {i} hit a limit: {r:?}");
        let (Some(a), Some(b)) = (r.reference_objective, r.candidate_objective) else {
            panic!("{what}: problem {i} has no valid answer: {r:?}");
        };
        assert!(
            (a - b).abs() <= 1e-6,
            "{what}: problem {i}: objective {a} (stock) vs {b} ({})",
            r.candidate_status
        );
    }
}

#[test]
fn every_solver_change_keeps_every_epochs_objective() {
    if common::shared_data().is_none() {
        return;
    }
    if std::env::var_os("RIDEPOOL_REAL_DATA").is_none() {
        eprintln!("skipped: set RIDEPOOL_REAL_DATA=1 to run the full-density evening peak");
        return;
    }
    let s = peak();
    let inputs = load::load(&s).expect("inputs");
    let stock = || Decomposing::merged(HighsStockSolver);
    // All changes together.
    let current = Arc::new(Hinted {
        inner: Decomposing::new(HighsSolver),
        rows: AtomicUsize::new(0),
        priced: AtomicUsize::new(0),
    });
    let all = shadow(&s, &inputs, stock(), current.clone());
    assert_same_objectives(&all, "current solver");
    // The first epoch has no hint; after it, a request row is unpriced if its request
    // arrived in the last epoch or had no LP there (a single-vehicle component).
    let (rows, priced) = (
        current.rows.load(Ordering::Relaxed),
        current.priced.load(Ordering::Relaxed),
    );
    assert!(
        priced * 2 > rows,
        "the hints priced only {priced} of {rows} request rows"
    );
    eprintln!("hints priced {priced} of {rows} request rows");
    // The MIP stages that ran: fractional LPs, so both MIP stages were exercised.
    let fractional = all
        .iter()
        .filter(|r| r.reference_status.contains("MIP"))
        .count();
    assert!(
        fractional >= 3,
        "only {fractional} of {} epochs needed a MIP: {:?}",
        all.len(),
        all.iter().map(|r| &r.reference_status).collect::<Vec<_>>()
    );
    // Each change alone.
    let lean = shadow(
        &s,
        &inputs,
        stock(),
        Decomposing::merged(HighsWith(Steps::BEFORE_CUTS)),
    );
    assert_same_objectives(&lean, "lean MIP stages alone");
    let cuts = HighsWith(Steps {
        cut_rounds: Steps::CURRENT.cut_rounds,
        ..Steps::STOCK
    });
    let cuts = shadow(&s, &inputs, stock(), Decomposing::merged(cuts));
    assert_same_objectives(&cuts, "triangle cuts alone");
    let odd = HighsWith(Steps {
        cut_rounds: Steps::CURRENT.cut_rounds,
        odd_sets: true,
        ..Steps::STOCK
    });
    let odd = shadow(&s, &inputs, stock(), Decomposing::merged(odd));
    assert_same_objectives(&odd, "triangle and odd-set cuts alone");
    let split = shadow(&s, &inputs, stock(), Decomposing::new(HighsStockSolver));
    assert_same_objectives(&split, "components apart alone");
    let priced = HighsWith(Steps {
        pricing: Steps::CURRENT.pricing,
        ..Steps::STOCK
    });
    let priced = shadow(&s, &inputs, stock(), Decomposing::merged(priced));
    assert_same_objectives(&priced, "LP pricing alone");
    // Cuts in the pricing runs needs both the cuts and the pricing; with the stock MIP.
    let shared = HighsWith(Steps {
        cut_rounds: Steps::CURRENT.cut_rounds,
        odd_sets: true,
        pricing: Steps::CURRENT.pricing,
        shared_runs: true,
        ..Steps::STOCK
    });
    let shared = shadow(&s, &inputs, stock(), Decomposing::merged(shared));
    assert_same_objectives(&shared, "cuts and pricing in shared runs");
    // The LP's cuts as rows of the MIPs needs the cuts; with the stock MIP.
    let mip_cuts = HighsWith(Steps {
        cut_rounds: Steps::CURRENT.cut_rounds,
        odd_sets: true,
        mip_cuts: true,
        ..Steps::STOCK
    });
    let mip_cuts = shadow(&s, &inputs, stock(), Decomposing::merged(mip_cuts));
    assert_same_objectives(&mip_cuts, "the LP's cuts in the MIPs");
}
