//! The feasibility cache (Liu & Samaranayake, Claims 1–2).
//!
//! For every open request, the set of vehicles that were feasible for it as a single-request
//! trip in the last epoch. A vehicle infeasible for `{r}` stays infeasible later, provided
//! travel times never decrease: whatever the vehicle did since (driving its route, dropping or
//! picking up passengers), a route that now served its passengers and `r` would, prefixed by
//! what it drove, have served them from its earlier state too, with the extra stops removed
//! (triangle inequality). So later epochs re-check only the cached vehicles and a request whose
//! set is empty can be left out of the trip search. Exactness also needs the exhaustive
//! planner (a heuristic "infeasible" proves nothing) and no per-request candidate caps.
//!
//! **Invalidation rule**: the cache belongs to one travel-time version
//! ([`crate::Snapshot::travel_time_version`]); any change of version clears it (travel times
//! may have decreased). Requests that leave the pool are forgotten.
//!
//! **Hourly times** (the leg rule of `ridepool_network::oracle::timed`). The argument above
//! needs one metric: every leg it compares — the vehicle's drive between the two epochs (its
//! leg in progress included, timed by the hour that leg started in), the later route, and the
//! earlier route it is turned into — must be timed alike. With hours of different times it
//! fails both ways: a slower hour makes a leg in progress (still on the earlier, faster hour)
//! cheaper than any new leg, and a faster hour breaks FIFO. So a vehicle `v` found infeasible
//! for `{r}` at epoch `k` stays so at `k + 1` when one metric holds over the whole window the
//! claim's legs live in: from `min(now, the start of v's leg in progress)` to
//! `max(r's drop-off deadline, v's passengers' latest deadline)` — every leg of a feasible
//! route departs before its last arrival, which is before that deadline
//! ([`infeasibility_survives`]). Otherwise the vehicle is kept to be checked again; that is
//! exactly the pairs whose window reaches past an hour whose times differ. Vehicles that were
//! not even candidates (the lower metric says they cannot reach the origin in time) stay
//! out: the lower metric is one fixed metric no hour beats, so that bound only tightens.
//!
//! **Trips of two or more requests** (our extension; the paper caches single requests). The
//! argument above never used that the trip had one request: a vehicle that cannot serve its
//! passengers and a set `T` of pool requests at epoch `k` cannot at `k + 1` either, as long
//! as every request of `T` is still waiting (its stops are then still to be placed, with the
//! same deadlines) — a route at `k + 1`, prefixed by what the vehicle drove, with the stops of
//! the passengers it picked up meanwhile removed, would serve them from its state at `k`. So
//! the cache also keeps, per vehicle, the trips of size ≥ 2 its RTV search checked and found
//! infeasible ([`InfeasibleTrips`]); the next epoch's search skips those candidates without
//! planning them. The search only ever meets a trip as a candidate when all its
//! (size − 1)-subsets are feasible trips, so the list holds exactly the candidates met this
//! epoch that are infeasible — planned and found so, or skipped because they were known to
//! be — and requests that left the pool drop out with it. The same conditions hold: only a
//! proof counts — a "none" of the exhaustive planner or a refutation by its test without the
//! passengers (`planner/relaxed.rs`), not a "none" of the insertion heuristic — one
//! travel-time version, and with hourly times one metric over the trip's window
//! ([`trip_infeasibility_survives`], the latest drop-off deadline of its requests in place of
//! `r`'s). Skipping a trip the planner would reject changes no trip set and no route: the
//! RTV graph, and so every epoch's assignment, is the one the search without it builds
//! (checked by the exactness tests of `sim/tests/exactness.rs`, which compare the trip
//! digests of every epoch with `original`'s and require candidates to have been skipped).
//!
//! **Request pairs** (the RR edges; ours too). An empty virtual vehicle at `a`'s origin at
//! `now` that cannot serve `a` and `b` (nor one at `b`'s origin) cannot at a later `now`
//! either: any stop order started later arrives at every stop later by as much, when one
//! metric times all its legs, and the deadlines do not move. So the pairs the RR scan planned
//! and found unshareable are kept ([`FeasibilityCache::unshareable`]) and not planned again
//! while both requests wait: with fixed times, or with hourly times when one metric holds
//! from `now` to the later drop-off deadline of the two. They belong to one virtual-vehicle
//! capacity (the fleet's largest); another capacity starts afresh.

use crate::snapshot::{PoolRequest, Snapshot, VehicleId};
use ridepool_demand::RequestId;
use ridepool_network::{Seconds, Times};
use std::collections::HashMap;

/// Whether vehicle `v`, infeasible for the single-request trip `{r}` at `snap`, is certainly
/// infeasible at the next epoch too (see the module docs): one metric from the earliest
/// instant whose times its state depends on to the latest deadline the trip must keep.
pub fn infeasibility_survives(
    times: &Times<'_>,
    snap: &Snapshot,
    r: &PoolRequest,
    v: VehicleId,
) -> bool {
    trip_infeasibility_survives(times, snap, r.dropoff_deadline, v)
}

/// Whether vehicle `v`, infeasible at `snap` for a trip whose requests' latest drop-off
/// deadline is `latest_dropoff`, is certainly infeasible for it at the next epoch too: as
/// [`infeasibility_survives`], with the trip's latest deadline in place of one request's.
pub fn trip_infeasibility_survives(
    times: &Times<'_>,
    snap: &Snapshot,
    latest_dropoff: Seconds,
    v: VehicleId,
) -> bool {
    let veh = snap.vehicle(v);
    let from = veh.heading.map_or(snap.now, |h| h.since.min(snap.now));
    let to = latest_dropoff.max(veh.latest_deadline());
    times.constant_between(from, to)
}

/// The trips of two or more pool requests one vehicle was found unable to serve, by size:
/// size `k`'s trips as `k` request ids each (sorted within the trip), one after the other in
/// lexicographic order — the order the RTV search meets its candidates in, so that a
/// [`TripCursor`] answers membership in one merge walk.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct InfeasibleTrips {
    /// Index `k - 2`: the trips of size `k`, flattened.
    by_size: Vec<Vec<RequestId>>,
}

impl InfeasibleTrips {
    /// Appends a trip (its ids sorted; after every trip of its size already held).
    pub fn push(&mut self, trip: &[RequestId]) {
        let k = trip.len();
        debug_assert!(k >= 2 && trip.windows(2).all(|w| w[0] < w[1]));
        if self.by_size.len() < k - 1 {
            self.by_size.resize(k - 1, Vec::new());
        }
        let flat = &mut self.by_size[k - 2];
        debug_assert!(flat.len() < k || flat[flat.len() - k..] < *trip);
        flat.extend_from_slice(trip);
    }

    /// A cursor over the trips of size `k`.
    pub fn cursor(&self, k: usize) -> TripCursor<'_> {
        let flat: &[RequestId] = self
            .by_size
            .get(k.wrapping_sub(2))
            .map_or(&[], Vec::as_slice);
        TripCursor::over(flat, k)
    }

    /// Number of trips held.
    pub fn len(&self) -> usize {
        self.by_size
            .iter()
            .enumerate()
            .map(|(i, flat)| flat.len() / (i + 2))
            .sum()
    }

    /// Whether none is held.
    pub fn is_empty(&self) -> bool {
        self.by_size.iter().all(Vec::is_empty)
    }
}

/// Membership in a sorted run of trips of one size (`k` request ids each, one after the
/// other: the trips of one size of an [`InfeasibleTrips`], or with `k = 1` a sorted list of
/// requests), asked in increasing order.
pub struct TripCursor<'a> {
    flat: &'a [RequestId],
    k: usize,
    at: usize,
}

impl<'a> TripCursor<'a> {
    /// A cursor over `flat`, trips of `k` ids each in lexicographic order.
    pub fn over(flat: &'a [RequestId], k: usize) -> Self {
        debug_assert_eq!(flat.len() % k.max(1), 0);
        TripCursor { flat, k, at: 0 }
    }

    /// Whether `trip` is held. Each call must ask a trip greater than the last one asked.
    pub fn contains(&mut self, trip: &[RequestId]) -> bool {
        debug_assert_eq!(trip.len(), self.k);
        while self.at < self.flat.len() && self.flat[self.at..self.at + self.k] < *trip {
            self.at += self.k;
        }
        self.at < self.flat.len() && self.flat[self.at..self.at + self.k] == *trip
    }
}

/// Per-request vehicle sets to check again: the feasible ones, and with hourly times the
/// infeasible ones whose infeasibility may not last (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct FeasibilityCache {
    version: Option<u64>,
    sets: HashMap<RequestId, Vec<VehicleId>>,
    /// Per vehicle (index = [`VehicleId`]): the trips of two or more requests it cannot serve.
    trips: Vec<InfeasibleTrips>,
    /// Per request: the requests of larger id it cannot share an empty vehicle with (sorted),
    /// for a virtual vehicle of `pairs_capacity` seats.
    pairs: HashMap<RequestId, Vec<RequestId>>,
    pairs_capacity: u8,
    /// Times the cache was cleared by a version change.
    pub invalidations: u64,
}

impl FeasibilityCache {
    /// Aligns the cache with a new snapshot: clears it on a travel-time version change and
    /// forgets requests no longer in the pool.
    pub fn begin_epoch(&mut self, snap: &Snapshot) {
        if self.version != Some(snap.travel_time_version) {
            if self.version.is_some() {
                self.invalidations += 1;
            }
            self.sets.clear();
            self.trips.clear();
            self.pairs.clear();
            self.version = Some(snap.travel_time_version);
        }
        if self.trips.len() != snap.vehicles.len() {
            // A fleet of another size is another fleet: nothing known about it carries over.
            self.trips = vec![InfeasibleTrips::default(); snap.vehicles.len()];
        }
        let open: std::collections::HashSet<RequestId> =
            snap.requests.iter().map(|r| r.id).collect();
        self.sets.retain(|id, _| open.contains(id));
    }

    /// The vehicles to check for `r`: the cached set intersected with `candidates` (both
    /// sorted), or all candidates for a request not seen before.
    pub fn filter(&self, r: RequestId, candidates: &[VehicleId]) -> Vec<VehicleId> {
        match self.sets.get(&r) {
            None => candidates.to_vec(),
            Some(set) => candidates
                .iter()
                .copied()
                .filter(|v| set.binary_search(v).is_ok())
                .collect(),
        }
    }

    /// The vehicles cached for `r` (sorted), if it was seen before.
    pub fn cached(&self, r: RequestId) -> Option<&[VehicleId]> {
        self.sets.get(&r).map(Vec::as_slice)
    }

    /// Records the feasible vehicles found for `r` this epoch (sorted).
    pub fn store(&mut self, r: RequestId, feasible: Vec<VehicleId>) {
        self.sets.insert(r, feasible);
    }

    /// The trips of two or more requests vehicle `v` was found unable to serve, valid for the
    /// snapshot of the last [`FeasibilityCache::begin_epoch`].
    pub fn infeasible_trips(&self, v: VehicleId) -> &InfeasibleTrips {
        &self.trips[v.idx()]
    }

    /// Replaces every vehicle's infeasible trips with this epoch's (index = [`VehicleId`]).
    pub fn store_trips(&mut self, trips: Vec<InfeasibleTrips>) {
        debug_assert_eq!(trips.len(), self.trips.len());
        self.trips = trips;
    }

    /// The requests of larger id than `r` that cannot share an empty vehicle of `capacity`
    /// seats with it (sorted; empty if none are known).
    pub fn unshareable(&self, r: RequestId, capacity: u8) -> &[RequestId] {
        match self.pairs.get(&r) {
            Some(list) if capacity == self.pairs_capacity => list,
            _ => &[],
        }
    }

    /// Replaces the unshareable pairs with this epoch's, found for `capacity` seats.
    pub fn store_unshareable(&mut self, capacity: u8, pairs: HashMap<RequestId, Vec<RequestId>>) {
        self.pairs_capacity = capacity;
        self.pairs = pairs;
    }

    /// Number of requests cached.
    pub fn len(&self) -> usize {
        self.sets.len()
    }

    /// Whether nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.sets.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids(v: &[u32]) -> Vec<RequestId> {
        v.iter().map(|&i| RequestId(i)).collect()
    }

    #[test]
    fn the_cursor_finds_exactly_the_trips_held() {
        let mut t = InfeasibleTrips::default();
        let held = [vec![1, 4], vec![1, 7], vec![3, 4], vec![9, 10]];
        for h in &held {
            t.push(&ids(h));
        }
        t.push(&ids(&[1, 4, 7]));
        assert_eq!(t.len(), 5);
        // Every pair of 0..12 in lexicographic order, as the RTV search asks them.
        let mut c = t.cursor(2);
        let mut found = Vec::new();
        for a in 0..12u32 {
            for b in a + 1..12 {
                if c.contains(&ids(&[a, b])) {
                    found.push(vec![a, b]);
                }
            }
        }
        assert_eq!(found, held);
        let mut c3 = t.cursor(3);
        assert!(!c3.contains(&ids(&[1, 2, 3])));
        assert!(c3.contains(&ids(&[1, 4, 7])));
        assert!(!c3.contains(&ids(&[2, 4, 7])));
        assert!(!t.cursor(4).contains(&ids(&[1, 2, 3, 4])));
        assert!(InfeasibleTrips::default().is_empty());
    }
}
