//! User decisions in the loop: an acceptance rule declines requests (they end as `declined`,
//! audited), a rebalancer's targets replace the dispatcher's, and bad answers are errors that
//! leave a consistent, audited state.

mod common;

use ridepool_demand::Request;
use ridepool_dispatch::VehicleId;
use ridepool_network::{NodeId, Seconds};
use ridepool_sim::engine::EpochLoop;
use ridepool_sim::hooks::{HookError, Hooks, RebalanceView};
use ridepool_sim::metrics::Status;
use ridepool_sim::{Scenario, SimResult};
use std::time::Instant;

/// Steps `s` to the end with `hooks`, collecting every hook error (the run goes on).
fn run(s: &Scenario, hooks: &mut dyn Hooks) -> (SimResult, Vec<HookError>) {
    let (inputs, d, p) = common::prepare(s);
    let mut lp = EpochLoop::new(inputs.run_inputs(), &d, &p);
    let mut errors = Vec::new();
    while !lp.all_ended() && !lp.overran() {
        if let Err(e) = lp.step_with(hooks) {
            errors.push(e);
        }
    }
    (lp.finish(true, Instant::now()), errors)
}

struct DeclineEveryThird;
impl Hooks for DeclineEveryThird {
    fn accept(&mut self, r: &Request, _: Seconds) -> Result<bool, HookError> {
        Ok(r.id.0 % 3 != 0)
    }
}

#[test]
fn declined_requests_end_at_arrival_and_the_run_stays_clean() {
    let (res, errors) = run(&common::small_speedup(), &mut DeclineEveryThird);
    assert!(errors.is_empty());
    let s = &res.summary;
    assert_eq!(s.audit_violations, 0, "{:?}", res.audit_messages);
    let declined: Vec<_> = res
        .requests
        .iter()
        .filter(|r| r.status == Status::Declined)
        .collect();
    assert_eq!(declined.len(), res.requests.len().div_ceil(3));
    assert!(declined
        .iter()
        .all(|r| r.id % 3 == 0 && r.vehicle.is_none()));
    assert_eq!(s.n_declined, declined.len());
    assert_eq!(s.n_served + s.n_rejected + s.n_declined, s.n_requests);
}

/// Sends every idle vehicle to node 0 (or to `bad` if set, an index past the network).
struct AllToOneNode {
    bad: Option<NodeId>,
    asked: usize,
}
impl Hooks for AllToOneNode {
    fn rebalance(
        &mut self,
        v: &RebalanceView<'_>,
    ) -> Result<Option<Vec<(VehicleId, NodeId)>>, HookError> {
        self.asked += 1;
        let to = self.bad.unwrap_or(NodeId(0));
        Ok(Some(v.idle.iter().map(|&(id, _)| (id, to)).collect()))
    }
}

#[test]
fn a_rebalancer_replaces_the_dispatchers_moves_and_bad_answers_are_errors() {
    let s = common::small_speedup();
    let (plain, _) = run(&s, &mut ridepool_sim::hooks::NoHooks);
    let mut one = AllToOneNode {
        bad: None,
        asked: 0,
    };
    let (steered, errors) = run(&s, &mut one);
    assert!(errors.is_empty(), "{errors:?}");
    assert!(one.asked > 0);
    assert_eq!(steered.summary.audit_violations, 0);
    assert!(
        steered.summary.rebalancing_km > 2.0 * plain.summary.rebalancing_km + 1.0,
        "{} vs {}",
        steered.summary.rebalancing_km,
        plain.summary.rebalancing_km
    );
    // An invalid node: every epoch with idle vehicles reports it, the dispatcher's moves are
    // used instead, and the run is the plain one.
    let mut bad = AllToOneNode {
        bad: Some(NodeId(1_000_000)),
        asked: 0,
    };
    let (fallback, errors) = run(&s, &mut bad);
    assert!(!errors.is_empty());
    assert!(
        errors[0]
            .0
            .contains("node index 1000000 is not in the network")
            && errors[0].0.contains("vehicle"),
        "{}",
        errors[0]
    );
    assert_eq!(fallback.summary.audit_violations, 0);
    assert_eq!(fallback.requests, plain.requests);
}
