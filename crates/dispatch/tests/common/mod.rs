//! Shared test helpers: a small network, random instances, and an independent brute-force
//! route evaluator (every stop order, no pruning).
#![allow(dead_code)]

use ridepool_demand::RequestId;
use ridepool_dispatch::{Passenger, PoolRequest, VehicleId, VehicleState};
use ridepool_network::oracle::{self, Backend, TravelTimeOracle};
use ridepool_network::{import, NodeId, Seconds, Times};
use std::sync::Arc;

/// A 6x6 synthetic grid with jittered times, as a table oracle.
pub fn grid_oracle() -> Arc<dyn TravelTimeOracle> {
    let (net, _) =
        import::load("grid:6x6,block=120,speed=6,seed=9", &Default::default()).expect("grid");
    oracle::build(Arc::new(net), Backend::Matrix)
}

/// [`grid_oracle`], built once per test binary.
pub fn grid_oracle_cached() -> &'static dyn TravelTimeOracle {
    use std::sync::OnceLock;
    static O: OnceLock<Arc<dyn TravelTimeOracle>> = OnceLock::new();
    O.get_or_init(grid_oracle).as_ref()
}

/// One stop for the brute force: (node, deadline, is_pickup, partner index, ideal).
#[derive(Clone, Copy, Debug)]
struct BStop {
    node: NodeId,
    deadline: Seconds,
    pickup: bool,
    /// For a drop-off of a new request, the index of its pickup.
    after: Option<usize>,
    ideal: Seconds,
    seats: i32,
}

/// Time of a leg under the leg rule, written out independently of the planner: the first leg
/// keeps the vehicle's heading when it goes where that path ends, every other leg takes the
/// times of the hour it departs in.
pub fn leg_rule(
    times: &Times<'_>,
    v: &VehicleState,
    first: bool,
    from: NodeId,
    to: NodeId,
    t: Seconds,
) -> Seconds {
    if first {
        if let Some(h) = v.heading.filter(|h| h.node == to) {
            return h.arrive - v.time;
        }
    }
    times.at(t).tt(from, to)
}

/// Minimum cost over every valid stop order (precedence respected), `None` if none is feasible.
/// A drop-off costs its delay, never less than 0.
pub fn brute_force(times: &Times<'_>, v: &VehicleState, reqs: &[&PoolRequest]) -> Option<Seconds> {
    let mut stops = Vec::new();
    for p in &v.onboard {
        stops.push(BStop {
            node: p.destination,
            deadline: p.deadline,
            pickup: false,
            after: None,
            ideal: p.ideal_dropoff,
            seats: p.seats.into(),
        });
    }
    for r in reqs {
        let pi = stops.len();
        stops.push(BStop {
            node: r.origin,
            deadline: r.pickup_deadline,
            pickup: true,
            after: None,
            ideal: Seconds::ZERO,
            seats: r.seats.into(),
        });
        stops.push(BStop {
            node: r.destination,
            deadline: r.dropoff_deadline,
            pickup: false,
            after: Some(pi),
            ideal: r.time + r.direct,
            seats: r.seats.into(),
        });
    }
    let mut perm: Vec<usize> = (0..stops.len()).collect();
    let mut best: Option<Seconds> = None;
    permute(&mut perm, 0, &mut |order| {
        // Precedence.
        let pos: Vec<usize> = {
            let mut p = vec![0; order.len()];
            for (k, &s) in order.iter().enumerate() {
                p[s] = k;
            }
            p
        };
        if stops
            .iter()
            .enumerate()
            .any(|(i, s)| s.after.is_some_and(|a| pos[a] > pos[i]))
        {
            return;
        }
        let (mut node, mut t, mut load, mut cost) =
            (v.node, v.time, v.load() as i32, Seconds::ZERO);
        for (k, &i) in order.iter().enumerate() {
            let s = stops[i];
            t += leg_rule(times, v, k == 0, node, s.node, t);
            node = s.node;
            if t > s.deadline {
                return;
            }
            if s.pickup {
                load += s.seats;
                if load > v.capacity as i32 {
                    return;
                }
            } else {
                load -= s.seats;
                cost += (t - s.ideal).max(Seconds::ZERO);
            }
        }
        if best.is_none_or(|b| cost < b) {
            best = Some(cost);
        }
    });
    best
}

fn permute(p: &mut Vec<usize>, k: usize, f: &mut dyn FnMut(&[usize])) {
    if k == p.len() {
        f(p);
        return;
    }
    for i in k..p.len() {
        p.swap(k, i);
        permute(p, k + 1, f);
        p.swap(k, i);
    }
}

/// Deterministic pseudo-random numbers for building instances.
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
}

/// A random request at time ≤ now with Ω, Δ.
pub fn request(
    o: &dyn TravelTimeOracle,
    rng: &mut Lcg,
    id: u32,
    now: Seconds,
    omega: i64,
    delta: i64,
) -> PoolRequest {
    let n = o.network().num_nodes() as u64;
    let origin = NodeId(rng.below(n) as u32);
    let mut destination = NodeId(rng.below(n) as u32);
    if destination == origin {
        destination = NodeId((origin.0 + 1) % n as u32);
    }
    let time = now - Seconds::new(rng.below(omega as u64 / 2) as i64);
    let direct = o.tt(origin, destination);
    PoolRequest {
        id: RequestId(id),
        origin,
        destination,
        time,
        direct,
        pickup_deadline: time + Seconds::new(omega),
        dropoff_deadline: time + direct + Seconds::new(delta),
        seats: 1,
        assigned_to: None,
    }
}

/// Gives the vehicle's passengers and the requests random party sizes: each request 1..=cap
/// seats, the passengers together at most `cap`.
pub fn seat_parties(rng: &mut Lcg, v: &mut VehicleState, reqs: &mut [PoolRequest]) {
    let cap = u64::from(v.capacity);
    let k = v.onboard.len() as u64;
    let mut free = cap;
    for (j, p) in v.onboard.iter_mut().enumerate() {
        // Leave one seat for each passenger still to come.
        let most = free - (k - 1 - j as u64);
        p.seats = (1 + rng.below(most)) as u8;
        free -= u64::from(p.seats);
    }
    for r in reqs {
        r.seats = (1 + rng.below(cap)) as u8;
    }
}

/// A random vehicle with up to `max_onboard` passengers whose deadlines are reachable directly.
pub fn vehicle(
    o: &dyn TravelTimeOracle,
    rng: &mut Lcg,
    id: u32,
    now: Seconds,
    cap: u8,
    max_onboard: usize,
) -> VehicleState {
    let n = o.network().num_nodes() as u64;
    let node = NodeId(rng.below(n) as u32);
    let time = now + Seconds::new(rng.below(20) as i64);
    let k = (rng.below(max_onboard as u64 + 1) as usize).min(cap as usize);
    let onboard = (0..k)
        .map(|j| {
            let d = NodeId(rng.below(n) as u32);
            let direct = o.tt(node, d);
            let ideal = time + direct - Seconds::new(rng.below(60) as i64);
            Passenger {
                request: RequestId(1000 + id * 10 + j as u32),
                destination: d,
                deadline: time + direct + Seconds::new(rng.below(400) as i64),
                ideal_dropoff: ideal,
                seats: 1,
            }
        })
        .collect();
    VehicleState {
        id: VehicleId(id),
        node,
        time,
        capacity: cap,
        onboard,
        assigned: vec![],
        rebalancing: false,
        rebalance_target: None,
        heading: None,
        planned: Vec::new(),
    }
}

/// Every valid selection of an assignment problem with its objective (each vehicle takes one
/// of its columns or none), by plain enumeration.
pub fn valid_selections(
    p: &ridepool_dispatch::assign::AssignmentProblem,
) -> Vec<(ridepool_dispatch::assign::Selection, f64)> {
    use ridepool_dispatch::assign::{AssignmentProblem, Selection};
    let mut by_v: Vec<Vec<usize>> = vec![Vec::new(); p.n_vehicles];
    for (i, c) in p.columns.iter().enumerate() {
        by_v[c.vehicle as usize].push(i);
    }
    fn go(
        v: usize,
        by_v: &[Vec<usize>],
        p: &AssignmentProblem,
        sel: &mut Vec<usize>,
        out: &mut Vec<(Selection, f64)>,
    ) {
        if v == by_v.len() {
            let mut s = sel.clone();
            s.sort_unstable();
            let s = Selection { columns: s };
            if let Some(o) = p.evaluate(&s) {
                out.push((s, o));
            }
            return;
        }
        go(v + 1, by_v, p, sel, out);
        for &c in &by_v[v] {
            sel.push(c);
            go(v + 1, by_v, p, sel, out);
            sel.pop();
        }
    }
    let mut out = Vec::new();
    go(0, &by_v, p, &mut Vec::new(), &mut out);
    out
}
