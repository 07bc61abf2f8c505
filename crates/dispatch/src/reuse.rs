//! The last epoch's cheapest orders, reused where they provably stay cheapest.
//!
//! From one epoch to the next most vehicles keep their passengers and drive on along the
//! path to their next stop, and most of the pool stays: the RTV step plans nearly the same
//! trips for nearly the same vehicles again. The cheapest order of such a trip is often the
//! one found an epoch before, and this is a test, cheaper than a search, that shows when it
//! is (ours; the paper's speed-ups are about deadlines, this is about costs).
//!
//! **The argument** (fixed times, one travel-time version). Take a vehicle whose passengers
//! (the same list, in the same order) and capacity did not change, and a trip `T` of pool
//! requests that were in the pool before with the same data. The planner numbers the stops
//! alike at both epochs (passengers' drop-offs, then each request's pickup and drop-off in
//! id order), so an order means the same thing at both. A route's first leg is the only one
//! that depends on the vehicle's state; every later leg has the same time at both epochs.
//! For each stop `s` that can come first (a passenger's drop-off or a pickup of `T`) let
//! `δ_s` = its arrival as first stop now − its arrival as first stop then. If every `δ_s ≥
//! 0`, an order `o` starting at `s` arrives at every stop exactly `δ_s` later than it did,
//! so:
//! - `o` feasible now ⇒ feasible then (deadlines only bind harder);
//! - `cost_now(o) = cost_then(o) + D · δ_s`, with `D` the drop-offs (passengers and `T`'s
//!   requests): with fixed times no drop-off beats its ideal time `t_r + t*_r` (the
//!   triangle inequality), so no delay is floored at 0 and each grows by exactly `δ_s`.
//!
//! Let `o*` be the order the exhaustive search returned then (the first cheapest in its
//! enumeration, `planner/exhaustive.rs`), with cost `C`, and let its first stop have the
//! least shift `δ_min` of all of `T`'s possible first stops. If `o*` is feasible now, every
//! feasible `o` costs `cost_then(o) + D · δ_s ≥ C + D · δ_min = cost_now(o*)`; equality needs
//! `cost_then(o) = C` with `o` feasible then, and so `o` after `o*` in the enumeration. So
//! `o*` is again the first cheapest: the search would return it, and it is not run. Its
//! route now is the old one with every stop `δ_min` later and the cost `C + D · δ_min`
//! (integer times: exactly what the planner's own timing of that order gives), kept where
//! every stop still meets its deadline. Where any condition fails, the trip is planned as
//! usual; the rule changes only the work, never a trip or a route.
//!
//! When does it apply? A vehicle driving on along its path to its first stop `s1` arrives
//! there as it would have (`δ_{s1} = 0`) and nowhere earlier than before (the triangle
//! inequality), so every trip whose cheapest order starts at `s1` is reused. An idle vehicle
//! standing still is shifted by the epoch's length at every stop, so every trip it could
//! still serve keeps its order. A pickup or drop-off between the epochs changes the
//! passengers, and the vehicle's trips are planned afresh. With hourly times a leg's time
//! depends on when it departs and the rule is not used.
//!
//! **Measured** (docs/results.md, "The last epoch's cheapest orders"): over 07:00–07:40 of
//! the paper grid's `original` 3,000 × 10 Ω 300 cell, 267 k candidates taken again, search
//! nodes 773.1 M → 700.3 M, RTV 0.940 of its time (four alternating pairs) and 0.934 of its
//! instructions over 07:00–07:15 (callgrind, one thread); at the full day's four seats
//! hardly any trip has the stops to pay for the lookup ([`MIN_STOPS`]). Keeping the last
//! graph costs memory: 36 MB more at the peak of the full day.

use crate::planner::{first_leg, Planner};
use crate::route::{Route, StopKind};
use crate::rtv::{RtvGraph, Trip};
use crate::snapshot::{PoolIdx, PoolRequest, Snapshot, VehicleId, VehicleState};
use ridepool_network::{Seconds, Times};

/// Trips of fewer stops (passengers' drop-offs and the trip's pickups and drop-offs) are
/// searched as usual: their searches are about as cheap as looking the order up. RTV's
/// instructions (callgrind, one thread) against the code without the rule, from 4 / 6 / 8
/// stops: 1.016 / 1.002 / 1.001 over 17:30–17:33 of the full day (4 seats, `speedup`);
/// 0.936 / 0.936 over 07:00–07:15 of the paper grid's `original` 3,000 × 10 Ω 300 cell
/// (from 8 stops, with a lookup that asked more travel times, 0.957), all with each route
/// timed anew (shifted instead, from 6 stops: 0.934).
pub const MIN_STOPS: usize = 6;

/// The last epoch's RTV graph with the state it was built on.
#[derive(Debug, Default)]
pub struct OrderMemory {
    prior: Option<Prior>,
}

#[derive(Debug)]
struct Prior {
    now: Seconds,
    version: u64,
    requests: Vec<PoolRequest>,
    vehicles: Vec<VehicleState>,
    graph: RtvGraph,
}

impl OrderMemory {
    /// Keeps `graph`, built on `snap`, for later epochs; returns the graph it held before
    /// (for the caller to free).
    pub fn remember(&mut self, snap: &Snapshot, graph: RtvGraph) -> Option<RtvGraph> {
        let prior = Prior {
            now: snap.now,
            version: snap.travel_time_version,
            requests: snap.requests.clone(),
            vehicles: snap.vehicles.clone(),
            graph,
        };
        self.prior.replace(prior).map(|p| p.graph)
    }

    /// Forgets everything (returns the graph held, for the caller to free).
    pub fn forget(&mut self) -> Option<RtvGraph> {
        self.prior.take().map(|p| p.graph)
    }

    /// What the memory knows of vehicle `vi` of `snap`: only where the argument of the
    /// module docs can hold (fixed times of the same version, an earlier epoch, the same
    /// passengers and capacity, and no passenger's drop-off reached earlier than before).
    pub fn vehicle<'a>(
        &'a self,
        snap: &Snapshot,
        times: &Times<'_>,
        vi: VehicleId,
    ) -> Option<Known<'a>> {
        let p = self.prior.as_ref()?;
        if !times.is_fixed() || p.version != snap.travel_time_version || p.now >= snap.now {
            return None;
        }
        let before = p.vehicles.get(vi.idx())?;
        let now = snap.vehicle(vi);
        if before.id != now.id || before.capacity != now.capacity || before.onboard != now.onboard {
            return None;
        }
        let mut trips: &[Trip] = &p.graph.vehicles.get(vi.idx())?.trips;
        // The trips come by size and then in the search's (lexicographic) order, except
        // perhaps a last one added for the vehicle's assigned requests: left out where it
        // breaks the order, so that the rest can be searched by bisection.
        if let [.., a, b] = trips {
            if key(b) < key(a) {
                trips = &trips[..trips.len() - 1];
            }
        }
        debug_assert!(trips.windows(2).all(|w| key(&w[0]) < key(&w[1])));
        Some(Known {
            before,
            requests: &p.requests,
            trips,
            onboard: std::cell::OnceCell::new(),
        })
    }
}

/// The order trips are kept in: size, then requests.
fn key(t: &Trip) -> (usize, &[PoolIdx]) {
    (t.requests.len(), &t.requests)
}

/// `δ` of the module docs: how much later `now` reaches `node` as its first stop than
/// `before` did.
fn shift(
    times: &Times<'_>,
    before: &VehicleState,
    now: &VehicleState,
    node: ridepool_network::NodeId,
) -> Seconds {
    (now.time + first_leg(times, now, node)) - (before.time + first_leg(times, before, node))
}

/// What is known of one vehicle from the last epoch ([`OrderMemory::vehicle`]). The travel
/// times it needs are asked only for trips it holds.
pub struct Known<'a> {
    before: &'a VehicleState,
    /// The last epoch's pool.
    requests: &'a [PoolRequest],
    /// The vehicle's feasible trips then, sorted by [`key`].
    trips: &'a [Trip],
    /// Per passenger, the shift of its drop-off as first stop, and the least of them (worked
    /// out when first needed).
    onboard: std::cell::OnceCell<(Vec<Seconds>, Seconds)>,
}

impl<'a> Known<'a> {
    /// `r`'s index in the last epoch's pool, if it was there with the same data.
    pub fn prior_index(&self, r: &PoolRequest) -> Option<PoolIdx> {
        let i = self.requests.binary_search_by_key(&r.id, |q| q.id).ok()?;
        let q = &self.requests[i];
        let same = q.origin == r.origin
            && q.destination == r.destination
            && q.time == r.time
            && q.direct == r.direct
            && q.pickup_deadline == r.pickup_deadline
            && q.dropoff_deadline == r.dropoff_deadline
            && q.seats == r.seats;
        same.then_some(PoolIdx(i as u32))
    }

    /// The shift of `r`'s pickup as first stop (`δ` of the module docs).
    pub fn pickup_shift(&self, times: &Times<'_>, now: &VehicleState, r: &PoolRequest) -> Seconds {
        shift(times, self.before, now, r.origin)
    }

    /// The route of the trip of `batch` (the requests in id order, `prior[j]` being
    /// `batch[j]`'s index in the last epoch's pool, `shift(j)` its [`Known::pickup_shift`]),
    /// if the argument of the module docs shows that the search would return the order it
    /// had: that route with every stop shifted to `now`'s times ([`shifted`]).
    pub fn route(
        &self,
        planner: &Planner<'_>,
        now: &VehicleState,
        batch: &[&PoolRequest],
        prior: &[PoolIdx],
        mut shift_of: impl FnMut(usize) -> Seconds,
    ) -> Option<Route> {
        debug_assert_eq!(batch.len(), prior.len());
        if !planner.proves_infeasible(now, batch.len()) {
            // Not the exhaustive search: its answer is not the first cheapest order.
            return None;
        }
        let k = prior.len();
        let at = self
            .trips
            .binary_search_by(|t| key(t).cmp(&(k, prior)))
            .ok()?;
        let before = &self.trips[at].route;
        let (onboard, least_onboard) = self.onboard.get_or_init(|| {
            let each: Vec<Seconds> = now
                .onboard
                .iter()
                .map(|p| shift(planner.times(), self.before, now, p.destination))
                .collect();
            let least = each.iter().copied().min().unwrap_or(Seconds::INFINITY);
            (each, least)
        });
        let mut least = *least_onboard;
        let mut first_shift = None;
        let first = before.stops.first()?;
        for (j, r) in batch.iter().enumerate() {
            let s = shift_of(j);
            least = least.min(s);
            if first.kind == StopKind::Pickup && r.id == first.request {
                first_shift = Some(s);
            }
        }
        if first.kind == StopKind::Dropoff {
            first_shift = now
                .onboard
                .iter()
                .position(|p| p.request == first.request)
                .map(|j| onboard[j]);
        }
        if least < Seconds::ZERO || first_shift? != least {
            return None;
        }
        shifted(now, batch, before, least)
    }
}

/// `before` with every stop `by` later, if each still meets its deadline: the route the
/// planner builds from that order for `now` when the order's first stop is reached `by`
/// later than before (every later leg takes the same time; the seats are as before, with
/// the same passengers and requests). Its cost grows by `by` per drop-off (no delay is
/// floored, module docs).
fn shifted(
    now: &VehicleState,
    batch: &[&PoolRequest],
    before: &Route,
    by: Seconds,
) -> Option<Route> {
    let deadline = |s: &crate::route::Stop| match s.kind {
        StopKind::Pickup => batch
            .iter()
            .find(|r| r.id == s.request)
            .map(|r| r.pickup_deadline),
        StopKind::Dropoff => now
            .onboard
            .iter()
            .find(|p| p.request == s.request)
            .map(|p| p.deadline)
            .or_else(|| {
                batch
                    .iter()
                    .find(|r| r.id == s.request)
                    .map(|r| r.dropoff_deadline)
            }),
    };
    let mut stops = before.stops.clone();
    let mut dropoffs = 0;
    for s in &mut stops {
        s.time += by;
        if s.time > deadline(s)? {
            return None;
        }
        dropoffs += i64::from(s.kind == StopKind::Dropoff);
    }
    Some(Route {
        stops,
        cost: before.cost + Seconds::from_millis(dropoffs * by.millis()),
    })
}
