//! The dispatcher's state across epochs (the feasibility cache's invalidation rule, the price
//! memory's epoch rule), and the rebalancers against brute force.

mod common;
use common::Lcg;
use ridepool_demand::cluster::NodeClusters;
use ridepool_demand::history::HistoryModel;
use ridepool_demand::{Request, RequestId};
use ridepool_dispatch::assign::decompose::Decomposing;
use ridepool_dispatch::assign::highs_solver::HighsSolver;
use ridepool_dispatch::assign::{
    AssignmentProblem, AssignmentSolver, RowPrices, Selection, SolverError, SolverOutput,
};
use ridepool_dispatch::config::{OneToOneConfig, ProactiveConfig, SolverConfig};
use ridepool_dispatch::rebalance::one_to_one::OneToOneRebalancer;
use ridepool_dispatch::rebalance::pnas::PnasRebalancer;
use ridepool_dispatch::rebalance::proactive::ProactiveRebalancer;
use ridepool_dispatch::rebalance::{RebalanceInput, Rebalancer};
use ridepool_dispatch::{
    DispatchConfig, Dispatcher, PoolIdx, PoolRequest, Snapshot, Techniques, VehicleId, VehicleState,
};
use ridepool_network::oracle::{self, Backend, TravelTimeOracle};
use ridepool_network::{import, LatLon, NodeId, Seconds, Times};
use std::sync::{Arc, Mutex};

fn grid(speed: f64) -> Arc<dyn TravelTimeOracle> {
    let spec = format!("grid:6x6,block=120,speed={speed},oneway=two-way,jitter=0");
    let (net, _) = import::load(&spec, &Default::default()).expect("grid");
    oracle::build(Arc::new(net), Backend::Matrix)
}

fn idle(id: u32, node: u32, now: Seconds) -> VehicleState {
    VehicleState {
        id: VehicleId(id),
        node: NodeId(node),
        time: now,
        capacity: 4,
        onboard: vec![],
        assigned: vec![],
        rebalancing: false,
        rebalance_target: None,
        heading: None,
        planned: Vec::new(),
    }
}

fn snapshot(o: &dyn TravelTimeOracle, now: Seconds, version: u64) -> Snapshot {
    let (origin, destination) = (NodeId(35), NodeId(34));
    let direct = o.tt(origin, destination);
    let t = Seconds::new(1000);
    Snapshot {
        now,
        vehicles: vec![idle(0, 0, now)],
        requests: vec![PoolRequest {
            id: RequestId(0),
            origin,
            destination,
            time: t,
            direct,
            pickup_deadline: t + Seconds::new(200),
            dropoff_deadline: t + direct + Seconds::new(400),
            seats: 1,
            assigned_to: None,
        }],
        travel_time_version: version,
    }
}

#[test]
fn cache_is_cleared_when_travel_times_change() {
    // Slow city (40 s per block): the far corner is out of reach within Ω = 200 s.
    // Then travel times drop (10 s per block): now it is reachable.
    let (slow, fast) = (grid(3.0), grid(12.0));
    let with_cache = |cache| DispatchConfig {
        techniques: Techniques {
            cache,
            ..Default::default()
        },
        ..Default::default()
    };
    let cached = Dispatcher::new(with_cache(true), None).expect("dispatcher");
    let plain = Dispatcher::new(with_cache(false), None).expect("dispatcher");
    let (t0, t1) = (Seconds::new(1000), Seconds::new(1030));
    let p0 = cached.dispatch(
        &snapshot(slow.as_ref(), t0, 0),
        &Times::fixed(slow.as_ref()),
    );
    assert_eq!(p0.stats.assigned, 0);
    // With the version bumped, the cache is cleared and agrees with no cache.
    let with_bump = cached.dispatch(
        &snapshot(fast.as_ref(), t1, 1),
        &Times::fixed(fast.as_ref()),
    );
    let reference = plain.dispatch(
        &snapshot(fast.as_ref(), t1, 1),
        &Times::fixed(fast.as_ref()),
    );
    assert_eq!(reference.stats.assigned, 1);
    assert_eq!(with_bump.plans, reference.plans);
    assert_eq!(cached.cache_invalidations(), 1);
    // Without the bump the premise is broken and the cache would (wrongly) keep the request
    // unserviceable: the rule is what keeps the cache exact.
    let stale = Dispatcher::new(with_cache(true), None).expect("dispatcher");
    stale.dispatch(
        &snapshot(slow.as_ref(), t0, 7),
        &Times::fixed(slow.as_ref()),
    );
    let wrong = stale.dispatch(
        &snapshot(fast.as_ref(), t1, 7),
        &Times::fixed(fast.as_ref()),
    );
    assert_eq!(wrong.stats.assigned, 0);
    assert_eq!(wrong.stats.unserviceable, 1);
}

/// The default solver, recording the hint of every problem it is given.
struct Probe {
    inner: Decomposing<HighsSolver>,
    hints: Mutex<Vec<Option<RowPrices>>>,
}

impl AssignmentSolver for Probe {
    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        self.hints.lock().expect("hints").push(p.hint.clone());
        self.inner.solve(p, warm, cfg)
    }
    fn name(&self) -> &'static str {
        "probe"
    }
}

/// The last LP's duals reach the next epoch's problem by request id, and only a later
/// epoch's: an epoch solved again, or an earlier one (a run replayed from its start by the
/// same dispatcher), gets no hint, so it is solved as it was the first time.
#[test]
fn prices_go_to_later_epochs_only() {
    let o = grid(12.0);
    let probe = Arc::new(Probe {
        inner: Decomposing::new(HighsSolver),
        hints: Mutex::new(Vec::new()),
    });
    let d = Dispatcher::with_solver(DispatchConfig::default(), None, Box::new(probe.clone()))
        .expect("dispatcher");
    // Two vehicles that both reach the request: one component of two vehicles, so the LP
    // runs and has duals.
    let at = |now: i64| {
        let mut s = snapshot(o.as_ref(), Seconds::new(now), 0);
        s.vehicles.push(idle(1, 1, s.now));
        d.dispatch(&s, &Times::fixed(o.as_ref()))
    };
    for now in [1000, 1030, 1030, 1000, 1060] {
        assert_eq!(at(now).stats.assigned, 1, "epoch at {now}");
    }
    let hints = probe.hints.lock().expect("hints").clone();
    let priced = |h: &Option<RowPrices>| h.as_ref().and_then(|h| h.request[0]);
    assert_eq!(hints.len(), 5);
    assert_eq!(hints[0], None, "the first epoch has no earlier one");
    assert!(
        priced(&hints[1]).is_some_and(f64::is_finite),
        "{:?}",
        hints[1]
    );
    assert_eq!(hints[2], None, "the same epoch again");
    assert_eq!(hints[3], None, "an earlier epoch");
    assert!(priced(&hints[4]).is_some(), "{:?}", hints[4]);
}

fn random_input(o: &dyn TravelTimeOracle, rng: &mut Lcg, nv: usize, nr: usize) -> Snapshot {
    let now = Seconds::new(5000);
    let n = o.network().num_nodes() as u64;
    let vehicles = (0..nv)
        .map(|i| idle(i as u32, rng.below(n) as u32, now))
        .collect();
    let requests = (0..nr)
        .map(|i| {
            let origin = NodeId(rng.below(n) as u32);
            PoolRequest {
                id: RequestId(i as u32),
                origin,
                destination: NodeId(((origin.0 as u64 + 1) % n) as u32),
                time: now,
                direct: Seconds::new(10),
                pickup_deadline: now + Seconds::new(300),
                dropoff_deadline: now + Seconds::new(900),
                seats: 1,
                assigned_to: None,
            }
        })
        .collect();
    Snapshot {
        now,
        vehicles,
        requests,
        travel_time_version: 0,
    }
}

/// Min total travel time over one-to-one matchings of size min(|V|, |R|).
fn brute_one_to_one(cost: &[Vec<i64>]) -> i64 {
    let (nv, nr) = (cost.len(), cost[0].len());
    let k = nv.min(nr);
    fn go(
        v: usize,
        used: &mut Vec<bool>,
        left: usize,
        cost: &[Vec<i64>],
        acc: i64,
        best: &mut i64,
    ) {
        if left == 0 {
            *best = (*best).min(acc);
            return;
        }
        if v == cost.len() || cost.len() - v < left {
            return;
        }
        go(v + 1, used, left, cost, acc, best);
        for r in 0..used.len() {
            if !used[r] {
                used[r] = true;
                go(v + 1, used, left - 1, cost, acc + cost[v][r], best);
                used[r] = false;
            }
        }
    }
    let mut best = i64::MAX;
    go(0, &mut vec![false; nr], k, cost, 0, &mut best);
    best
}

fn move_cost(
    o: &dyn TravelTimeOracle,
    s: &Snapshot,
    moves: &[ridepool_dispatch::rebalance::Move],
) -> i64 {
    moves
        .iter()
        .map(|m| o.tt(s.vehicles[m.vehicle.idx()].node, m.target).millis())
        .sum()
}

#[test]
fn rebalancers_are_optimal() {
    let o = grid(8.0);
    let mut rng = Lcg(5);
    for case in 0..200 {
        let (nv, nr) = (1 + rng.below(5) as usize, 1 + rng.below(5) as usize);
        let s = random_input(o.as_ref(), &mut rng, nv, nr);
        let idle: Vec<VehicleId> = (0..nv as u32).map(VehicleId).collect();
        let unassigned: Vec<PoolIdx> = (0..nr as u32).map(PoolIdx).collect();
        let inp = RebalanceInput {
            snapshot: &s,
            idle: &idle,
            unassigned: &unassigned,
            times: &Times::fixed(o.as_ref()),
        };
        let cost: Vec<Vec<i64>> = s
            .vehicles
            .iter()
            .map(|v| {
                s.requests
                    .iter()
                    .map(|r| o.tt(v.node, r.origin).millis())
                    .collect()
            })
            .collect();
        // One-to-one, caps not binding: the optimal matching.
        let big = OneToOneConfig {
            r_max: 100,
            v_max: 100,
            gamma: 100.0,
        };
        let oto = OneToOneRebalancer::new(big, 1).rebalance(&inp);
        assert_eq!(
            move_cost(o.as_ref(), &s, &oto.moves),
            brute_one_to_one(&cost),
            "case {case}"
        );
        let mut targets: Vec<_> = oto.moves.iter().map(|m| m.request).collect();
        targets.sort();
        targets.dedup();
        assert_eq!(
            targets.len(),
            oto.moves.len(),
            "one target per vehicle and vice versa"
        );
        // PNAS: the k vehicles with the nearest targets, targets shareable.
        let pnas = PnasRebalancer.rebalance(&inp);
        let mut mins: Vec<i64> = cost
            .iter()
            .map(|row| *row.iter().min().expect("row"))
            .collect();
        mins.sort_unstable();
        let want: i64 = mins[..nv.min(nr)].iter().sum();
        assert_eq!(move_cost(o.as_ref(), &s, &pnas.moves), want, "case {case}");
    }
}

#[test]
fn one_to_one_respects_caps_and_does_not_reroute() {
    let o = grid(8.0);
    let mut rng = Lcg(77);
    let mut s = random_input(o.as_ref(), &mut rng, 30, 20);
    s.vehicles[0].rebalancing = true;
    let idle: Vec<VehicleId> = (0..30).map(VehicleId).collect();
    let unassigned: Vec<PoolIdx> = (0..20).map(PoolIdx).collect();
    let inp = RebalanceInput {
        snapshot: &s,
        idle: &idle,
        unassigned: &unassigned,
        times: &Times::fixed(o.as_ref()),
    };
    let cfg = OneToOneConfig {
        r_max: 5,
        v_max: 300,
        gamma: 2.0,
    };
    let r = OneToOneRebalancer::new(cfg.clone(), 3).rebalance(&inp);
    // At most R_max targets → at most R_max moves; never the rebalancing vehicle.
    assert!(r.moves.len() <= 5);
    assert!(r.moves.iter().all(|m| m.vehicle != VehicleId(0)));
    // Seeded: same answer twice.
    assert_eq!(OneToOneRebalancer::new(cfg, 3).rebalance(&inp), r);
}

#[test]
fn proactive_adds_likely_virtual_requests_away_from_idle_vehicles() {
    let o = grid(8.0);
    let net = o.network();
    // Two clusters: left half (rep node 0) and right half (rep node 35).
    let of_node: Vec<u32> = net
        .nodes()
        .map(|n| if n.0 % 6 < 3 { 0 } else { 1 })
        .collect();
    let clusters = NodeClusters {
        of_node,
        centroids: vec![LatLon { lat: 0.0, lon: 0.0 }; 2],
        representative: vec![NodeId(0), NodeId(35)],
    };
    let req = |t: i64, o: u32| Request {
        id: RequestId(0),
        source_id: 0,
        time: Seconds::new(t),
        origin: NodeId(o),
        destination: NodeId(1),
        origin_coord: None,
        destination_coord: None,
        date: None,
        seats: 1,
    };
    // Interval 0..300 s; both clusters see 3, 3, 2, 1 requests over four days:
    // P(3) = 1/2, P(2) = P(1) = 1/4, so p = [1, 0.75, 0.5]: two virtual requests each at
    // p_min = 0.75.
    let days: Vec<Vec<Request>> = [3usize, 3, 2, 1]
        .iter()
        .map(|&k| {
            (0..k)
                .flat_map(|i| [req(10 + i as i64, 0), req(20 + i as i64, 5)])
                .collect()
        })
        .collect();
    let model = HistoryModel::build(days.iter().map(Vec::as_slice), clusters, Seconds::new(300))
        .expect("model");
    let cfg = ProactiveConfig {
        p_min: 0.75,
        ..Default::default()
    };
    let reb = ProactiveRebalancer::new(
        model,
        cfg,
        Seconds::new(200),
        OneToOneRebalancer::new(OneToOneConfig::default(), 1),
    );
    let now = Seconds::new(100);
    // One idle vehicle right at cluster 0's representative: cluster 0 is covered.
    let s = Snapshot {
        now,
        vehicles: vec![idle(0, 0, now), idle(1, 14, now)],
        requests: vec![],
        travel_time_version: 0,
    };
    let idle_ids = [VehicleId(0), VehicleId(1)];
    let inp = RebalanceInput {
        snapshot: &s,
        idle: &idle_ids,
        unassigned: &[],
        times: &Times::fixed(o.as_ref()),
    };
    let v = reb.virtual_targets(&inp);
    // 15 s per block. Vehicle 1 at node 14 is 6 blocks (90 s) from node 35, within
    // Ω/2 = 100 s: cluster 1 is covered too. Node 0 is 10 blocks (150 s) away: not covering.
    assert!(v.is_empty(), "{v:?}");
    let far = Snapshot {
        vehicles: vec![idle(0, 0, now)],
        ..s.clone()
    };
    let inp = RebalanceInput {
        snapshot: &far,
        idle: &[VehicleId(0)],
        unassigned: &[],
        times: &Times::fixed(o.as_ref()),
    };
    let v = reb.virtual_targets(&inp);
    assert_eq!(v, vec![(NodeId(35), None); 2]);
    let out = reb.rebalance(&inp);
    assert_eq!(out.virtual_targets, 2);
    assert_eq!(out.moves.len(), 1);
    assert_eq!(out.moves[0].target, NodeId(35));
}

#[test]
fn proactive_rebalancing_without_history_is_an_error_not_a_downgrade() {
    let cfg = DispatchConfig {
        techniques: Techniques {
            rebalancer: ridepool_dispatch::config::RebalancerKind::Proactive,
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(
        Dispatcher::new(cfg, None).err(),
        Some(ridepool_dispatch::DispatchError::MissingHistory)
    );
}
