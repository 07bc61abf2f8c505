//! The route planner against brute force over all stop orders: same feasibility and the same
//! optimal cost, for both pruning strategies (proptest, fixed seed, 10,000 instances, with
//! one seat per request and with parties of several seats), and fewer search nodes with
//! proactive pruning.

mod common;

use common::{
    brute_force, grid_oracle, grid_oracle_cached, leg_rule, request, seat_parties, vehicle, Lcg,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use ridepool_dispatch::config::{PlannerConfig, Pruning};
use ridepool_dispatch::planner::Planner;
use ridepool_dispatch::{PoolRequest, Route, StopKind, VehicleState};
use ridepool_network::{NodeId, Seconds, Times, TravelTimes};

/// Re-derives a route's times and cost from scratch and checks every constraint.
fn valid(
    times: &Times<'_>,
    v: &VehicleState,
    reqs: &[&PoolRequest],
    r: &Route,
) -> Result<(), String> {
    let (mut node, mut t, mut load, mut cost) = (v.node, v.time, v.load() as i32, Seconds::ZERO);
    for (k, s) in r.stops.iter().enumerate() {
        t += leg_rule(times, v, k == 0, node, s.node, t);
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
                cost += (t - ideal).max(Seconds::ZERO);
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
        planner_agrees_with_brute_force(&Times::fixed(o), &v, &reqs)?;
    }

    /// Hourly times under the leg rule, across a slow-down or a speed-up at 03:00, with and
    /// without a leg in progress: the look-ahead's lower-metric bounds and the cost bound
    /// (delays floored at 0) still find the brute-force optimum.
    #[test]
    fn hourly_planner_equals_brute_force(seed in any::<u64>(), speed_up in any::<bool>(), cap in 1u8..=4, n_req in 0usize..=3, onboard in 0usize..=2, tight in 0u8..3) {
        let times = hourly_cached(speed_up);
        let limits = [(120, 240), (300, 600), (600, 1200)][tight as usize];
        let (v, reqs) = hourly_instance(times, seed, cap, n_req, onboard, limits);
        let view = times.view(v.time - Seconds::new(3600), v.time + Seconds::new(7200));
        planner_agrees_with_brute_force(&view, &v, &reqs)?;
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
        planner_agrees_with_brute_force(&Times::fixed(o), &v, &reqs)?;
    }
}

/// Both pruning strategies find the brute-force optimum and the same route, stop for stop,
/// and every route is valid; the insertion heuristic's routes are valid and never cheaper.
fn planner_agrees_with_brute_force(
    o: &Times<'_>,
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
                ..PlannerConfig::default()
            },
            pruning,
        );
        let mut nodes = 0;
        let got = p.plan(v, &refs, &mut nodes);
        prop_assert_eq!(got.as_ref().map(|r| r.cost), want, "{:?}", pruning);
        let mut n_feasible = 0;
        prop_assert_eq!(p.feasible(v, &refs, &mut n_feasible), got.is_some());
        prop_assert_eq!(n_feasible, nodes);
        if let Some(r) = &got {
            prop_assert!(
                valid(o, v, &refs, r).is_ok(),
                "{:?}: {:?}",
                pruning,
                valid(o, v, &refs, r)
            );
        }
        // The test without the passengers refutes only infeasible trips.
        if want.is_some() {
            let first = |j: usize| p.first_bound(v, refs[j]);
            prop_assert!(p.may_serve(v, &refs, first), "a feasible trip refuted");
        }
        results.push(got);
    }
    prop_assert_eq!(&results[0], &results[1]);
    let ins = Planner::new(
        o,
        PlannerConfig {
            exhaustive_max_stops: 2,
            ..PlannerConfig::default()
        },
        Pruning::AtArrival,
    );
    let mut nodes = 0;
    let ins_route = ins.plan(v, &refs, &mut nodes);
    prop_assert_eq!(ins.feasible(v, &refs, &mut nodes), ins_route.is_some());
    if let Some(r) = ins_route {
        prop_assert!(valid(o, v, &refs, &r).is_ok());
        prop_assert!(want.is_some_and(|w| r.cost >= w));
    }
    Ok(())
}

/// Hourly times on the test grid: hours 0–23 with the grid's times scaled by
/// `factors[h % factors.len()]` (per mille), so that routes near 03:00 cross from hour 2
/// into hour 3.
fn hourly(factors: &[u32]) -> TravelTimes {
    let base = grid_oracle();
    let net = base.network();
    let hours = (0..24)
        .map(|h| {
            let f = factors[h % factors.len()];
            let t = net
                .edge_times_ms()
                .iter()
                .map(|&ms| (ms * f / 1000).max(1))
                .collect();
            net.with_edge_times(t).expect("scaled times")
        })
        .collect();
    TravelTimes::hourly(hours, ridepool_network::oracle::Backend::Matrix, u64::MAX).expect("hourly")
}

/// A slow-down at 03:00 (hour 3 half again as slow as hour 2) and a speed-up (hour 3 at
/// 40 % of hour 2's times: the leg rule is not FIFO there).
fn hourly_cached(speed_up: bool) -> &'static TravelTimes {
    use std::sync::OnceLock;
    static SLOW: OnceLock<TravelTimes> = OnceLock::new();
    static FAST: OnceLock<TravelTimes> = OnceLock::new();
    if speed_up {
        FAST.get_or_init(|| hourly(&[1000, 1000, 1000, 400]))
    } else {
        SLOW.get_or_init(|| hourly(&[1000, 1000, 1000, 1500]))
    }
}

/// A vehicle near 03:00, sometimes driving a path (a heading to one of its stops or elsewhere,
/// timed by the hour its leg started in).
fn hourly_instance(
    times: &TravelTimes,
    seed: u64,
    cap: u8,
    n_req: usize,
    onboard: usize,
    (omega, delta): (i64, i64),
) -> (VehicleState, Vec<PoolRequest>) {
    let mut rng = Lcg(seed);
    let now = Seconds::new(3 * 3600 - 900 + rng.below(900) as i64);
    let o = times.oracle_at(now);
    let mut v = vehicle(o.as_ref(), &mut rng, 0, now, cap, onboard);
    let reqs: Vec<PoolRequest> = (0..n_req)
        .map(|i| request(o.as_ref(), &mut rng, i as u32, now, omega, delta))
        .collect();
    if rng.below(2) == 0 {
        let node = match (rng.below(3), v.onboard.first(), reqs.first()) {
            (0, Some(p), _) => p.destination,
            (1, _, Some(r)) => r.origin,
            _ => NodeId(rng.below(o.network().num_nodes() as u64) as u32),
        };
        let since = now - Seconds::new(rng.below(600) as i64);
        let arrive = v.time + times.oracle_at(since).tt(v.node, node);
        v.heading = Some(ridepool_dispatch::Heading {
            node,
            arrive,
            since,
        });
    }
    (v, reqs)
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
                &Times::fixed(o),
                PlannerConfig {
                    exhaustive_max_stops: 12,
                    ..PlannerConfig::default()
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

/// The test without the passengers on board (`Planner::may_serve`) refutes a good part of
/// the infeasible trips of two and three requests for vehicles with passengers (here, with
/// random passengers whose deadlines often decide, about half), and no feasible one (brute
/// force decides); it is not run for vehicles without passengers or when switched off.
#[test]
fn the_test_without_passengers_refutes_infeasible_trips_only() {
    let o = grid_oracle_cached();
    let times = Times::fixed(o);
    let mut rng = Lcg(11);
    let now = Seconds::new(10_000);
    let on = Planner::new(&times, PlannerConfig::default(), Pruning::AtArrival);
    let off = Planner::new(
        &times,
        PlannerConfig {
            refute_without_passengers: false,
            ..PlannerConfig::default()
        },
        Pruning::AtArrival,
    );
    let (mut infeasible, mut refuted, mut feasible) = (0, 0, 0);
    for i in 0..3000 {
        let v = vehicle(o, &mut rng, 0, now, 6, 1 + i % 3);
        let reqs: Vec<PoolRequest> = (0..2 + i % 2)
            .map(|k| request(o, &mut rng, k as u32, now, 300, 600))
            .collect();
        let refs: Vec<&PoolRequest> = reqs.iter().collect();
        let first = |j: usize| on.first_bound(&v, refs[j]);
        let passes = on.may_serve(&v, &refs, first);
        assert!(off.may_serve(&v, &refs, first), "switched off, it refuted");
        match brute_force(&times, &v, &refs) {
            Some(_) => {
                feasible += 1;
                assert!(passes, "instance {i}: a feasible trip refuted");
            }
            None if !v.onboard.is_empty() => {
                infeasible += 1;
                refuted += usize::from(!passes);
            }
            None => assert!(passes, "no passengers: nothing to test without"),
        }
    }
    eprintln!("feasible {feasible}, infeasible {infeasible}, refuted {refuted}");
    assert!(feasible > 100, "feasible {feasible}");
    assert!(
        infeasible > 100 && 3 * refuted > infeasible,
        "refuted {refuted} of {infeasible} infeasible"
    );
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
        match brute_force(&Times::fixed(o), &v, &refs) {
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
fn the_hourly_generator_crosses_the_hour_and_binds() {
    // Guards against hourly instances that never see two hours, or where the hours never
    // change an answer: some optimal routes must differ from the same instance under hour 2's
    // times alone.
    let (mut crossing, mut changed, mut feasible) = (0, 0, 0);
    for seed in 0..400u64 {
        let speed_up = seed % 2 == 0;
        let times = hourly_cached(speed_up);
        let (v, reqs) = hourly_instance(times, seed, 3, 2, 1, (300, 600));
        let refs: Vec<&PoolRequest> = reqs.iter().collect();
        let view = times.view(v.time - Seconds::new(3600), v.time + Seconds::new(7200));
        let hourly = brute_force(&view, &v, &refs);
        let fixed = brute_force(&Times::fixed(times.oracle_for_hour(2).as_ref()), &v, &refs);
        let latest = reqs
            .iter()
            .map(|r| r.dropoff_deadline)
            .max()
            .unwrap_or(v.time);
        crossing += usize::from(latest >= Seconds::new(3 * 3600));
        feasible += usize::from(hourly.is_some());
        changed += usize::from(hourly != fixed);
    }
    assert!(
        crossing > 200 && feasible > 50 && changed > 40,
        "crossing {crossing}, feasible {feasible}, changed {changed}"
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
            brute_force(&Times::fixed(o), &v, &refs)
        };
        seat_parties(&mut rng, &mut v, &mut reqs);
        let refs: Vec<&PoolRequest> = reqs.iter().collect();
        match (single, brute_force(&Times::fixed(o), &v, &refs)) {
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
