//! The last epoch's cheapest orders (`ridepool_dispatch::reuse`): wherever the rule takes an
//! order again, it is the route the search returns for the vehicle's new state, stop for
//! stop and time for time (proptest, fixed seed, 3,000 instances: vehicles with 0–3
//! passengers and 2–4 requests, moved on between the epochs by standing still, by driving
//! along a shortest path to one of their stops with or without a leg in progress, or by
//! waiting on the way); and the rule does take orders again in each of these cases.

mod common;

use common::{grid_oracle_cached as oracle, request, vehicle, Lcg};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use ridepool_dispatch::config::{PlannerConfig, Pruning};
use ridepool_dispatch::planner::Planner;
use ridepool_dispatch::reuse::OrderMemory;
use ridepool_dispatch::rtv::{RtvGraph, Trip, VehicleTrips};
use ridepool_dispatch::{Heading, PoolIdx, PoolRequest, Snapshot, VehicleId, VehicleState};
use ridepool_network::{NodeId, Seconds, Times, TravelTimeOracle};

/// A snapshot of the one vehicle `v` at `now`.
fn snapshot(v: &VehicleState, now: Seconds, requests: &[PoolRequest]) -> Snapshot {
    Snapshot {
        now,
        vehicles: vec![v.clone()],
        requests: requests.to_vec(),
        travel_time_version: 0,
    }
}

/// Every subset of `0..n` of at least `min` elements, by size and then lexicographically
/// (the order the RTV step keeps trips in).
fn subsets(n: usize, min: usize) -> Vec<Vec<usize>> {
    let mut all: Vec<Vec<usize>> = (1u32..1 << n)
        .map(|m| (0..n).filter(|&i| m & (1 << i) != 0).collect::<Vec<_>>())
        .filter(|s| s.len() >= min)
        .collect();
    all.sort_by(|a, b| (a.len(), a).cmp(&(b.len(), b)));
    all
}

/// How the vehicle moves on between the two epochs.
#[derive(Clone, Copy, Debug)]
enum Move {
    /// Idle at its node: only time passes.
    Stand,
    /// Along a shortest path towards one of the stops, no leg in progress.
    Drive,
    /// The same, along a leg in progress that ends at that stop.
    DriveHeading,
    /// Along a shortest path, then waiting a few seconds.
    DriveAndWait,
}

/// The next state of `a` after moving by `how` towards `target`: at a node on a shortest
/// path from `a`'s node to `target`.
fn moved(
    o: &dyn TravelTimeOracle,
    rng: &mut Lcg,
    a: &VehicleState,
    how: Move,
    target: NodeId,
) -> VehicleState {
    let mut b = a.clone();
    match how {
        Move::Stand => b.time = a.time + Seconds::new(30),
        _ => {
            let n = o.network().num_nodes() as u32;
            let on_path: Vec<NodeId> = (0..n)
                .map(NodeId)
                .filter(|&x| o.tt(a.node, x) + o.tt(x, target) == o.tt(a.node, target))
                .collect();
            let x = on_path[rng.below(on_path.len() as u64) as usize];
            b.node = x;
            b.time = a.time + o.tt(a.node, x);
            if let Move::DriveAndWait = how {
                b.time += Seconds::new(1 + rng.below(20) as i64);
            }
        }
    }
    b
}

/// Plans every trip at `a`, moves the vehicle, and checks every order the rule takes again
/// against the search at the new state. Returns the orders taken again and the trips tried.
fn check(
    seed: u64,
    cap: u8,
    n_req: usize,
    onboard: usize,
    tight: u8,
    how: Move,
) -> Result<(u64, u64), TestCaseError> {
    let o = oracle();
    let times = Times::fixed(o);
    let planner = Planner::new(&times, PlannerConfig::default(), Pruning::LookAhead);
    let mut rng = Lcg(seed);
    let now = Seconds::new(10_000);
    let (omega, delta) = [(120, 240), (300, 600), (600, 1200)][tight as usize];
    let mut a = vehicle(o, &mut rng, 0, now, cap, onboard);
    let reqs: Vec<PoolRequest> = (0..n_req)
        .map(|i| request(o, &mut rng, i as u32, now, omega, delta))
        .collect();
    let trips_of = |v: &VehicleState| -> Vec<Trip> {
        let mut n = 0;
        subsets(n_req, 1)
            .into_iter()
            .filter_map(|s| {
                let batch: Vec<&PoolRequest> = s.iter().map(|&i| &reqs[i]).collect();
                let route = planner.plan(v, &batch, &mut n)?;
                Some(Trip {
                    requests: s.iter().map(|&i| PoolIdx(i as u32)).collect(),
                    route,
                })
            })
            .collect()
    };
    // Where the vehicle heads: the first stop of one of its routes, else a random stop.
    let first_trips = trips_of(&a);
    let target = match first_trips.len() {
        0 => reqs[rng.below(n_req as u64) as usize].origin,
        k => first_trips[rng.below(k as u64) as usize].route.stops[0].node,
    };
    if let Move::DriveHeading = how {
        a.heading = Some(Heading {
            node: target,
            arrive: a.time + o.tt(a.node, target),
            since: a.time,
        });
    }
    let trips = trips_of(&a);
    let b = moved(o, &mut rng, &a, how, target);
    let mut memory = OrderMemory::default();
    memory.remember(
        &snapshot(&a, now, &reqs),
        RtvGraph {
            vehicles: vec![VehicleTrips {
                trips,
                ..Default::default()
            }],
        },
    );
    let later = snapshot(&b, now + Seconds::new(30), &reqs);
    let known = memory
        .vehicle(&later, &times, VehicleId(0))
        .ok_or_else(|| TestCaseError::fail("the same passengers, yet nothing known"))?;
    let (mut taken, mut tried) = (0, 0);
    for s in subsets(n_req, 2) {
        let batch: Vec<&PoolRequest> = s.iter().map(|&i| &reqs[i]).collect();
        let prior: Vec<PoolIdx> = batch
            .iter()
            .map(|r| known.prior_index(r))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| TestCaseError::fail("a request of the same pool not known"))?;
        tried += 1;
        let shift = |j: usize| known.pickup_shift(&times, &b, batch[j]);
        if let Some(route) = known.route(&planner, &b, &batch, &prior, shift) {
            let mut n = 0;
            prop_assert_eq!(
                Some(route),
                planner.plan(&b, &batch, &mut n),
                "{:?} {:?}",
                how,
                s
            );
            taken += 1;
        }
    }
    Ok((taken, tried))
}

const MOVES: [Move; 4] = [
    Move::Stand,
    Move::Drive,
    Move::DriveHeading,
    Move::DriveAndWait,
];

proptest! {
    #![proptest_config(Config { cases: 3_000, rng_seed: RngSeed::Fixed(0x0002_0000_5eed), ..Config::default() })]

    #[test]
    fn a_reused_order_is_the_searchs_order(seed in any::<u64>(), cap in 2u8..=6, n_req in 2usize..=4, onboard in 0usize..=3, tight in 0u8..3, how in 0usize..4) {
        check(seed, cap, n_req, onboard, tight, MOVES[how])?;
    }
}

/// The rule is not idle: in each kind of move it takes orders again (a fixed sample).
#[test]
fn orders_are_reused_in_every_kind_of_move() {
    for how in MOVES {
        let (mut taken, mut tried) = (0, 0);
        let mut rng = Lcg(7);
        for _ in 0..400 {
            let seed = rng.next();
            let (t, n) = check(seed, 4, 3, (rng.below(3)) as usize, 2, how).expect("agrees");
            taken += t;
            tried += n;
        }
        eprintln!("{how:?}: {taken} of {tried} trips taken again");
        assert!(
            taken * 20 > tried,
            "{how:?}: only {taken} of {tried} taken again"
        );
    }
}

/// A vehicle whose passengers changed (one was dropped off) is planned afresh.
#[test]
fn a_vehicle_with_other_passengers_is_not_known() {
    let o = oracle();
    let times = Times::fixed(o);
    let mut rng = Lcg(3);
    let now = Seconds::new(10_000);
    let a = loop {
        let a = vehicle(o, &mut rng, 0, now, 4, 3);
        if !a.onboard.is_empty() {
            break a;
        }
    };
    let mut b = a.clone();
    b.onboard.pop();
    b.time += Seconds::new(30);
    let mut memory = OrderMemory::default();
    memory.remember(
        &snapshot(&a, now, &[]),
        RtvGraph {
            vehicles: vec![VehicleTrips::default()],
        },
    );
    assert!(memory
        .vehicle(
            &snapshot(&b, now + Seconds::new(30), &[]),
            &times,
            VehicleId(0)
        )
        .is_none());
    // The same epoch again (a benchmark's iterations) is not an earlier one either.
    assert!(memory
        .vehicle(&snapshot(&a, now, &[]), &times, VehicleId(0))
        .is_none());
}
