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

use crate::snapshot::{PoolRequest, Snapshot, VehicleId};
use ridepool_demand::RequestId;
use ridepool_network::Times;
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
    let veh = snap.vehicle(v);
    let from = veh.heading.map_or(snap.now, |h| h.since.min(snap.now));
    let to = r.dropoff_deadline.max(veh.latest_deadline());
    times.constant_between(from, to)
}

/// Per-request vehicle sets to check again: the feasible ones, and with hourly times the
/// infeasible ones whose infeasibility may not last (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct FeasibilityCache {
    version: Option<u64>,
    sets: HashMap<RequestId, Vec<VehicleId>>,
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
            self.version = Some(snap.travel_time_version);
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

    /// Records the feasible vehicles found for `r` this epoch (sorted).
    pub fn store(&mut self, r: RequestId, feasible: Vec<VehicleId>) {
        self.sets.insert(r, feasible);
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
