//! The route planner against brute force over all stop orders: same feasibility and the same
//! optimal cost, for both pruning strategies (proptest, fixed seed, 10,000 instances, with
//! one seat per request and with parties of several seats), and fewer search nodes with
//! proactive pruning.

mod common;

use common::{brute_force, grid_oracle, request, seat_parties, vehicle, Lcg};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use ridepool_dispatch::config::{PlannerConfig, Pruning};
use ridepool_dispatch::planner::Planner;
use ridepool_dispatch::{PoolRequest, Route, StopKind, VehicleState};
use ridepool_network::{Seconds, TravelTimeOracle};

/// Re-derives a route's times and cost from scratch and checks every constraint.
fn valid(
    o: &dyn TravelTimeOracle,
    v: &VehicleState,
    reqs: &[&PoolRequest],
    r: &Route,
) -> Result<(), String> {
    let (mut node, mut t, mut load, mut cost) = (v.node, v.time, v.load() as i32, Seconds::ZERO);
    for s in &r.stops {
        t += o.tt(node, s.node);
        node = s.node;
        if t != s.time {
            return Err(format!("stop time {} != {}", s.time, t));
        }
        match s.kind {
            StopKind::Pickup => {
                let q = reqs
                    .iter()
                    .find(|q| q.id == s.request)
                    .ok_or("unknown pickup")?;
                if t > q.pickup_deadline {
                    return Err("late pickup".into());
                }
                load += i32::from(q.seats);
            }
            StopKind::Dropoff => {
                let (deadline, ideal, seats) =
                    match v.onboard.iter().find(|p| p.request == s.request) {
                        Some(p) => (p.deadline, p.ideal_dropoff, p.seats),
                        None => {
                            let q = reqs
                                .iter()
                                .find(|q| q.id == s.request)
                                .ok_or("unknown drop-off")?;
                            (q.dropoff_deadline, q.time + q.direct, q.seats)
                        }
                    };
                if t > deadline {
                    return Err("late drop-off".into());
                }
                cost += t - ideal;
                load -= i32::from(seats);
            }
        }
        if load > v.capacity as i32 {
            return Err("over capacity".into());
        }
    }
    if r.stops.len() != v.onboard.len() + 2 * reqs.len() {
        return Err("missing stops".into());
    }
    if cost != r.cost {
        return Err(format!("cost {} != {}", r.cost, cost));
    }
    Ok(())
}

proptest! {
    #![proptest_config(Config { cases: 10_000, rng_seed: RngSeed::Fixed(0x0001_0000_5eed), ..Config::default() })]

    #[test]
    fn exhaustive_planner_equals_brute_force(seed in any::<u64>(), cap in 1u8..=4, n_req in 0usize..=3, onboard in 0usize..=3, tight in 0u8..3) {
        let o = grid_oracle_cached();
        let mut rng = Lcg(seed);
        let now = Seconds::new(10_000);
        let (omega, delta) = [(120, 240), (300, 600), (600, 1200)][tight as usize];
        let v = vehicle(o, &mut rng, 0, now, cap, onboard);
        let reqs: Vec<PoolRequest> = (0..n_req).map(|i| request(o, &mut rng, i as u32, now, omega, delta)).collect();
        planner_agrees_with_brute_force(o, &v, &reqs)?;
    }

    /// Parties of several seats: the load counts seats, so a party that does not fit with
    /// the others on board must wait for a drop-off (or the trip is infeasible).
    #[test]
    fn multi_seat_parties_equal_brute_force(seed in any::<u64>(), cap in 2u8..=6, n_req in 0usize..=3, onboard in 0usize..=3, tight in 0u8..3) {
        let o = grid_oracle_cached();
        let mut rng = Lcg(seed);
        let now = Seconds::new(10_000);
        let (omega, delta) = [(120, 240), (300, 600), (600, 1200)][tight as usize];
        let mut v = vehicle(o, &mut rng, 0, now, cap, onboard);
        let mut reqs: Vec<PoolRequest> = (0..n_req).map(|i| request(o, &mut rng, i as u32, now, omega, delta)).collect();
        seat_parties(&mut rng, &mut v, &mut reqs);
        planner_agrees_with_brute_force(o, &v, &reqs)?;
    }
}

/// Both pruning strategies find the brute-force optimum and the same route, stop for stop,
/// and every route is valid; the insertion heuristic's routes are valid and never cheaper.
fn planner_agrees_with_brute_force(
    o: &dyn TravelTimeOracle,
    v: &VehicleState,
    reqs: &[PoolRequest],
) -> Result<(), TestCaseError> {
    let refs: Vec<&PoolRequest> = reqs.iter().collect();
    let want = brute_force(o, v, &refs);
    let mut results = Vec::new();
    for pruning in [Pruning::AtArrival, Pruning::LookAhead] {
        let p = Planner::new(
            o,
            PlannerConfig {
                exhaustive_max_stops: 12,
            },
            pruning,
        );
        let mut nodes = 0;
        let got = p.plan(v, &refs, &mut nodes);
        prop_assert_eq!(got.as_ref().map(|r| r.cost), want, "{:?}", pruning);
        if let Some(r) = &got {
            prop_assert!(
                valid(o, v, &refs, r).is_ok(),
                "{:?}: {:?}",
                pruning,
                valid(o, v, &refs, r)
            );
        }
        results.push(got);
    }
    prop_assert_eq!(&results[0], &results[1]);
    let ins = Planner::new(
        o,
        PlannerConfig {
            exhaustive_max_stops: 2,
        },
        Pruning::AtArrival,
    );
    let mut nodes = 0;
    if let Some(r) = ins.plan(v, &refs, &mut nodes) {
        prop_assert!(valid(o, v, &refs, &r).is_ok());
        prop_assert!(want.is_some_and(|w| r.cost >= w));
    }
    Ok(())
}

fn grid_oracle_cached() -> &'static dyn TravelTimeOracle {
    use std::sync::OnceLock;
    static O: OnceLock<std::sync::Arc<dyn TravelTimeOracle>> = OnceLock::new();
    O.get_or_init(grid_oracle).as_ref()
}

#[test]
fn proactive_pruning_searches_fewer_nodes() {
    // Runs after (or alongside) the property test in the same binary; compute our own sample
    // to be independent of test order.
    let o = grid_oracle_cached();
    let mut rng = Lcg(42);
    let now = Seconds::new(10_000);
    let (mut a, mut b) = (0u64, 0u64);
    for i in 0..2000 {
        let v = vehicle(o, &mut rng, 0, now, 4, 2);
        let reqs: Vec<PoolRequest> = (0..3)
            .map(|k| request(o, &mut rng, k, now, 120 + (i % 3) * 90, 240 + (i % 3) * 180))
            .collect();
        let refs: Vec<&PoolRequest> = reqs.iter().collect();
        for (pruning, n) in [(Pruning::AtArrival, &mut a), (Pruning::LookAhead, &mut b)] {
            Planner::new(
                o,
                PlannerConfig {
                    exhaustive_max_stops: 12,
                },
                pruning,
            )
            .plan(&v, &refs, n);
        }
    }
    eprintln!(
        "search nodes: at-arrival {a}, proactive {b} ({:.1} %)",
        100.0 * b as f64 / a as f64
    );
    assert!(b < a, "proactive {b} vs at-arrival {a}");
}

#[test]
fn the_property_test_sees_both_feasible_and_infeasible_instances() {
    // Guards against a generator that makes every instance trivially (in)feasible.
    let o = grid_oracle_cached();
    let mut rng = Lcg(7);
    let now = Seconds::new(10_000);
    let (mut feasible, mut infeasible) = (0, 0);
    for _ in 0..500 {
        let v = vehicle(o, &mut rng, 0, now, 3, 2);
        let reqs: Vec<PoolRequest> = (0..2)
            .map(|k| request(o, &mut rng, k, now, 300, 600))
            .collect();
        let refs: Vec<&PoolRequest> = reqs.iter().collect();
        match brute_force(o, &v, &refs) {
            Some(_) => feasible += 1,
            None => infeasible += 1,
        }
    }
    assert!(
        feasible > 50 && infeasible > 50,
        "feasible {feasible}, infeasible {infeasible}"
    );
}

#[test]
fn the_multi_seat_generator_makes_seats_bind() {
    // Guards against parties too small to matter: in a good share of instances the seats make
    // a feasible one-seat instance infeasible, or make its optimal route dearer (a party had
    // to wait for a drop-off).
    let o = grid_oracle_cached();
    let mut rng = Lcg(11);
    let now = Seconds::new(10_000);
    let (mut infeasible, mut dearer, mut feasible) = (0, 0, 0);
    for _ in 0..500 {
        let mut v = vehicle(o, &mut rng, 0, now, 4, 3);
        let mut reqs: Vec<PoolRequest> = (0..2)
            .map(|k| request(o, &mut rng, k, now, 600, 1200))
            .collect();
        let single = {
            let refs: Vec<&PoolRequest> = reqs.iter().collect();
            brute_force(o, &v, &refs)
        };
        seat_parties(&mut rng, &mut v, &mut reqs);
        let refs: Vec<&PoolRequest> = reqs.iter().collect();
        match (single, brute_force(o, &v, &refs)) {
            (Some(_), None) => infeasible += 1,
            (Some(a), Some(b)) if b > a => dearer += 1,
            (Some(_), Some(_)) => feasible += 1,
            _ => {}
        }
    }
    assert!(
        infeasible > 25 && dearer > 10 && feasible > 25,
        "made infeasible {infeasible}, dearer {dearer}, unchanged {feasible}"
    );
}
