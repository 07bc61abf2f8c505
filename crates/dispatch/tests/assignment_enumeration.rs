//! RTV + ILP against exhaustive enumeration of every assignment on tiny random instances:
//! the same optimal objective. Also: the solver seam falls back to greedy on failure.

mod common;

use common::{brute_force, grid_oracle, request, vehicle, Lcg};
use ridepool_dispatch::assign::{
    AssignmentProblem, AssignmentSolver, Selection, SolverError, SolverOutput,
};
use ridepool_dispatch::config::SolverConfig;
use ridepool_dispatch::rebalance::NoRebalancing;
use ridepool_dispatch::{DispatchConfig, DispatchTuning, Dispatcher, PoolRequest, Snapshot};
use ridepool_network::{Seconds, Times, TravelTimeOracle};

const C_KO: f64 = 10_000.0;

/// Minimum over all maps request → vehicle or unassigned, each vehicle's set feasible and of
/// size ≤ capacity, of Σ route costs + c_ko · unassigned.
fn enumerate(o: &dyn TravelTimeOracle, snap: &Snapshot) -> Option<f64> {
    let nv = snap.vehicles.len();
    let nr = snap.requests.len();
    let mut best: Option<f64> = None;
    let mut choice = vec![0usize; nr];
    let total = (nv + 1).pow(nr as u32);
    let mut memo = std::collections::HashMap::new();
    for code in 0..total {
        let mut c = code;
        for x in choice.iter_mut() {
            *x = c % (nv + 1);
            c /= nv + 1;
        }
        let mut obj = 0.0;
        let mut ok = true;
        for v in 0..nv {
            let set: Vec<usize> = (0..nr).filter(|&r| choice[r] == v).collect();
            if set.len() > snap.vehicles[v].capacity as usize {
                ok = false;
                break;
            }
            let cost = *memo.entry((v, set.clone())).or_insert_with(|| {
                let refs: Vec<&PoolRequest> = set.iter().map(|&r| &snap.requests[r]).collect();
                brute_force(&Times::fixed(o), &snap.vehicles[v], &refs)
            });
            match cost {
                Some(c) => obj += c.as_secs_f64(),
                None => {
                    ok = false;
                    break;
                }
            }
        }
        if !ok {
            continue;
        }
        obj += C_KO * choice.iter().filter(|&&x| x == nv).count() as f64;
        if best.is_none_or(|b| obj < b) {
            best = Some(obj);
        }
    }
    best
}

fn instance(o: &dyn TravelTimeOracle, seed: u64) -> Snapshot {
    let mut rng = Lcg(seed);
    let now = Seconds::new(20_000);
    let vehicles = (0..3)
        .map(|i| vehicle(o, &mut rng, i, now, 2 + (i % 2) as u8, 1))
        .collect();
    let requests = (0..6)
        .map(|i| request(o, &mut rng, i, now, 300, 600))
        .collect();
    Snapshot {
        now,
        vehicles,
        requests,
        travel_time_version: 0,
    }
}

#[test]
fn rtv_plus_ilp_equals_enumeration() {
    let o = grid_oracle();
    let d = Dispatcher::with_parts(
        DispatchConfig {
            tuning: DispatchTuning {
                c_ko_s: C_KO,
                ..Default::default()
            },
            ..Default::default()
        },
        Box::new(ridepool_dispatch::assign::highs_solver::HighsSolver),
        Box::new(NoRebalancing),
    );
    let mut checked = 0;
    let mut served_some = 0;
    for seed in 0..60 {
        let snap = instance(o.as_ref(), seed);
        let Some(want) = enumerate(o.as_ref(), &snap) else {
            continue;
        };
        let plan = d.dispatch(&snap, &Times::fixed(o.as_ref()));
        assert!(
            !plan.stats.ilp_fallback,
            "seed {seed}: {}",
            plan.stats.ilp_status
        );
        assert!(
            (plan.stats.objective - want).abs() < 1e-6,
            "seed {seed}: dispatcher {} vs enumeration {want}",
            plan.stats.objective
        );
        assert!(plan.stats.greedy_objective >= plan.stats.objective - 1e-6);
        checked += 1;
        served_some += (plan.stats.assigned > 0) as usize;
    }
    assert!(
        checked >= 40,
        "only {checked} instances had a feasible base"
    );
    assert!(
        served_some >= 20,
        "instances too hard: {served_some} served anything"
    );
}

/// A solver that always fails, or returns nonsense.
struct Broken(bool);
impl AssignmentSolver for Broken {
    fn solve(
        &self,
        p: &AssignmentProblem,
        _: &Selection,
        _: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        if self.0 {
            Err(SolverError("injected failure".into()))
        } else {
            // Every column at once: invalid.
            Ok(SolverOutput {
                columns: (0..p.columns.len()).collect(),
                status: "Optimal".into(),
                gap: 0.0,
                prices: None,
            })
        }
    }
    fn name(&self) -> &'static str {
        "broken"
    }
}

#[test]
fn solver_failure_falls_back_to_greedy() {
    let o = grid_oracle();
    for erring in [true, false] {
        let d = Dispatcher::with_parts(
            DispatchConfig::default(),
            Box::new(Broken(erring)),
            Box::new(NoRebalancing),
        );
        let snap = instance(o.as_ref(), 3);
        let plan = d.dispatch(&snap, &Times::fixed(o.as_ref()));
        assert!(plan.stats.ilp_fallback, "{}", plan.stats.ilp_status);
        assert!((plan.stats.objective - plan.stats.greedy_objective).abs() < 1e-9);
        // The plan is still a valid assignment: no request twice, no vehicle twice.
        let mut seen = std::collections::HashSet::new();
        for p in &plan.plans {
            for r in &p.requests {
                assert!(seen.insert(*r));
            }
        }
        let mut vs: Vec<_> = plan.plans.iter().map(|p| p.vehicle).collect();
        vs.dedup();
        assert_eq!(vs.len(), plan.plans.len());
    }
}
