//! Arbitrary small routing instances on a fixed grid: both pruning strategies must agree with
//! a brute force over all stop orders (feasibility and optimal cost), and every returned route
//! must pass an independent re-check of times, deadlines and capacity.
#![no_main]
use libfuzzer_sys::fuzz_target;
use ridepool_demand::RequestId;
use ridepool_dispatch::config::{PlannerConfig, Pruning};
use ridepool_dispatch::planner::Planner;
use ridepool_dispatch::{Passenger, PoolRequest, StopKind, VehicleId, VehicleState};
use ridepool_network::oracle::{self, Backend, TravelTimeOracle};
use ridepool_network::{import, NodeId, Seconds};
use std::sync::{Arc, OnceLock};

fn oracle() -> &'static Arc<dyn TravelTimeOracle> {
    static O: OnceLock<Arc<dyn TravelTimeOracle>> = OnceLock::new();
    O.get_or_init(|| {
        let (n, _) = import::load("grid:5x5,seed=3", &Default::default()).expect("grid");
        oracle::build(Arc::new(n), Backend::Matrix)
    })
}

#[derive(Clone, Copy)]
struct S {
    node: NodeId,
    deadline: Seconds,
    pickup: bool,
    after: Option<usize>,
    ideal: Seconds,
}

fn brute(o: &dyn TravelTimeOracle, v: &VehicleState, stops: &[S]) -> Option<Seconds> {
    fn go(o: &dyn TravelTimeOracle, v: &VehicleState, st: &[S], used: &mut Vec<bool>, node: NodeId, t: Seconds, load: i32, cost: Seconds, best: &mut Option<Seconds>) {
        if used.iter().all(|&u| u) {
            if best.is_none_or(|b| cost < b) {
                *best = Some(cost);
            }
            return;
        }
        for i in 0..st.len() {
            if used[i] || st[i].after.is_some_and(|a| !used[a]) {
                continue;
            }
            let s = st[i];
            let t2 = t + o.tt(node, s.node);
            let l2 = if s.pickup { load + 1 } else { load - 1 };
            if t2 > s.deadline || l2 > v.capacity as i32 {
                continue;
            }
            used[i] = true;
            let c2 = if s.pickup { cost } else { cost + (t2 - s.ideal) };
            go(o, v, st, used, s.node, t2, l2, c2, best);
            used[i] = false;
        }
    }
    let mut best = None;
    go(o, v, stops, &mut vec![false; stops.len()], v.node, v.time, v.onboard.len() as i32, Seconds::ZERO, &mut best);
    best
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let o = oracle().as_ref();
    let n = o.network().num_nodes() as u8;
    let mut it = data.iter().copied();
    let mut next = || it.next().unwrap_or(0);
    let now = Seconds::new(1000);
    let cap = 1 + next() % 4;
    let node = NodeId((next() % n) as u32);
    let n_on = (next() % 3).min(cap) as usize;
    let n_req = (next() % 4) as usize;
    let mut stops = Vec::new();
    let onboard: Vec<Passenger> = (0..n_on)
        .map(|j| {
            let d = NodeId((next() % n) as u32);
            let deadline = now + Seconds::new(next() as i64 * 4);
            let ideal = now - Seconds::new(next() as i64);
            stops.push(S { node: d, deadline, pickup: false, after: None, ideal });
            Passenger { request: RequestId(100 + j as u32), destination: d, deadline, ideal_dropoff: ideal }
        })
        .collect();
    let v = VehicleState { id: VehicleId(0), node, time: now, capacity: cap, onboard, assigned: vec![], rebalancing: false, rebalance_target: None, heading: None, planned: vec![] };
    let reqs: Vec<PoolRequest> = (0..n_req)
        .map(|k| {
            let origin = NodeId((next() % n) as u32);
            let destination = NodeId((next() % n) as u32);
            let time = now - Seconds::new(next() as i64);
            let direct = o.tt(origin, destination);
            let pd = time + Seconds::new(next() as i64 * 3);
            let dd = time + direct + Seconds::new(next() as i64 * 5);
            let pi = stops.len();
            stops.push(S { node: origin, deadline: pd, pickup: true, after: None, ideal: Seconds::ZERO });
            stops.push(S { node: destination, deadline: dd, pickup: false, after: Some(pi), ideal: time + direct });
            PoolRequest { id: RequestId(k as u32), origin, destination, time, direct, pickup_deadline: pd, dropoff_deadline: dd, assigned_to: None }
        })
        .collect();
    let refs: Vec<&PoolRequest> = reqs.iter().collect();
    let want = brute(o, &v, &stops);
    for pruning in [Pruning::AtArrival, Pruning::LookAhead] {
        let mut nodes = 0;
        let got = Planner::new(o, PlannerConfig { exhaustive_max_stops: 12, ..PlannerConfig::default() }, pruning).plan(&v, &refs, &mut nodes);
        assert_eq!(got.as_ref().map(|r| r.cost), want, "{pruning:?}");
        if let Some(r) = got {
            // Independent re-check of the route.
            let (mut at, mut t, mut load, mut cost) = (v.node, v.time, v.onboard.len() as i32, Seconds::ZERO);
            for s in &r.stops {
                t += o.tt(at, s.node);
                at = s.node;
                assert_eq!(t, s.time);
                match s.kind {
                    StopKind::Pickup => {
                        let q = reqs.iter().find(|q| q.id == s.request).expect("pickup of a request");
                        assert!(t <= q.pickup_deadline);
                        load += 1;
                    }
                    StopKind::Dropoff => {
                        let (dl, ideal) = match v.onboard.iter().find(|p| p.request == s.request) {
                            Some(p) => (p.deadline, p.ideal_dropoff),
                            None => {
                                let q = reqs.iter().find(|q| q.id == s.request).expect("drop-off");
                                (q.dropoff_deadline, q.time + q.direct)
                            }
                        };
                        assert!(t <= dl);
                        cost += t - ideal;
                        load -= 1;
                    }
                }
                assert!(load <= v.capacity as i32 && load >= 0);
            }
            assert_eq!(cost, r.cost);
        }
    }
});
