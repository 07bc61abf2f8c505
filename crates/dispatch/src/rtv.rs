//! The RTV graph: per vehicle, the feasible trips of size 1..=capacity.
//!
//! Size 1 comes from the vehicle's RV edges; size 2 from pairs of them joined by an RR edge;
//! size k ≥ 3 from two size-(k−1) trips sharing their first k−2 requests (apriori join, so each
//! candidate is generated once) whose every (k−1)-subset is feasible. Every candidate is
//! checked by the route planner — unless the feasibility cache knows it to be infeasible
//! from the last epoch ([`crate::cache`]), or the planner's quick test of its own stops
//! without the passengers refutes it ([`Planner::may_serve`]; then it is infeasible, and
//! with a cache it is stored as such): skipping either changes nothing but the work. A
//! per-vehicle time budget makes the search anytime; without one it is exhaustive. Vehicles
//! are processed in parallel; results are in vehicle order.

use crate::cache::{self, FeasibilityCache, InfeasibleTrips};
use crate::config::DispatchConfig;
use crate::planner::Planner;
use crate::reuse::{self, OrderMemory};
use crate::route::Route;
use crate::rv::RvGraph;
use crate::snapshot::{PoolIdx, PoolRequest, Snapshot, VehicleId, VehicleState};
use rayon::prelude::*;
use ridepool_demand::RequestId;
use ridepool_network::Seconds;
use std::time::{Duration, Instant};

/// A feasible trip for one vehicle.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Trip {
    /// Its requests, sorted.
    pub requests: Vec<PoolIdx>,
    /// The cheapest route (passengers included).
    pub route: Route,
}

/// The trips of one vehicle.
#[derive(Clone, Debug, Default)]
pub struct VehicleTrips {
    /// Route serving only the passengers on board (the "no new trip" option).
    pub base: Route,
    /// Whether `base` met every deadline (it always should; otherwise it is a best effort).
    pub base_feasible: bool,
    /// Feasible trips, by size then generation order.
    pub trips: Vec<Trip>,
    /// Whether the time budget cut the search short.
    pub truncated: bool,
    /// Planner search nodes spent.
    pub search_nodes: u64,
    /// Candidates skipped because the feasibility cache knew them to be infeasible.
    pub known_infeasible: u64,
    /// Candidates not planned because the quick test refuted them ([`Planner::may_serve`]).
    pub refuted: u64,
    /// Candidates not planned because the last epoch's cheapest order provably still is
    /// the cheapest ([`crate::reuse`]).
    pub reused: u64,
}

/// The RTV graph.
#[derive(Clone, Debug, Default)]
pub struct RtvGraph {
    /// Per vehicle, in vehicle order.
    pub vehicles: Vec<VehicleTrips>,
}

impl RtvGraph {
    /// Number of trips of each size (index 0 = size 1).
    pub fn trips_by_size(&self) -> Vec<u64> {
        let mut out = Vec::new();
        for v in &self.vehicles {
            for t in &v.trips {
                let k = t.requests.len();
                if out.len() < k {
                    out.resize(k, 0);
                }
                out[k - 1] += 1;
            }
        }
        out
    }
    /// Planner search nodes over all vehicles.
    pub fn search_nodes(&self) -> u64 {
        self.vehicles.iter().map(|v| v.search_nodes).sum()
    }
    /// Candidates skipped as known infeasible, over all vehicles.
    pub fn known_infeasible(&self) -> u64 {
        self.vehicles.iter().map(|v| v.known_infeasible).sum()
    }
    /// Candidates refuted by the planner's quick test, over all vehicles.
    pub fn refuted(&self) -> u64 {
        self.vehicles.iter().map(|v| v.refuted).sum()
    }
    /// Candidates whose last epoch's order was reused, over all vehicles.
    pub fn reused(&self) -> u64 {
        self.vehicles.iter().map(|v| v.reused).sum()
    }
}

/// A route that delivers the passengers in deadline order, ignoring feasibility: the fallback
/// when even the passengers-only plan is infeasible (it never is with consistent travel times).
fn best_effort(planner: &Planner<'_>, v: &VehicleState) -> Route {
    let mut onboard = v.onboard.clone();
    onboard.sort_by_key(|p| (p.deadline, p.request));
    let relaxed = VehicleState {
        onboard: onboard
            .iter()
            .map(|p| crate::snapshot::Passenger {
                deadline: ridepool_network::Seconds::INFINITY,
                ..p.clone()
            })
            .collect(),
        ..v.clone()
    };
    let mut n = 0;
    planner.plan(&relaxed, &[], &mut n).unwrap_or_default()
}

/// What the last epoch knew of one vehicle ([`OrderMemory::vehicle`]) and, per single
/// request (in the order of the vehicle's trips of one request), its index in the last
/// epoch's pool and the shift of its pickup ([`reuse::Known`]), each worked out when a
/// candidate first asks; with the buffers of a lookup.
struct LazyPrior<'a> {
    known: Option<reuse::Known<'a>>,
    prior: Vec<Option<Option<PoolIdx>>>,
    shift: Vec<Option<Seconds>>,
    ids: Vec<PoolIdx>,
    at: Vec<usize>,
}

impl<'a> LazyPrior<'a> {
    fn new(known: Option<reuse::Known<'a>>, n_singles: usize) -> Self {
        LazyPrior {
            known,
            prior: vec![None; n_singles],
            shift: vec![None; n_singles],
            ids: Vec::new(),
            at: Vec::new(),
        }
    }

    /// The last epoch's route of `cand` (`batch` its requests) for `v`, where
    /// [`reuse::Known::route`] shows it still is the search's; `singles` are `v`'s trips of
    /// one request.
    fn route(
        &mut self,
        planner: &Planner<'_>,
        v: &VehicleState,
        singles: &[Trip],
        cand: &[PoolIdx],
        batch: &[&PoolRequest],
    ) -> Option<Route> {
        let known = self.known.as_ref()?;
        self.ids.clear();
        self.at.clear();
        for (j, r) in cand.iter().enumerate() {
            let i = singles.binary_search_by_key(r, |t| t.requests[0]).ok()?;
            let p = *self.prior[i].get_or_insert_with(|| known.prior_index(batch[j]));
            self.ids.push(p?);
            self.at.push(i);
        }
        let (shift, at) = (&mut self.shift, &self.at);
        known.route(planner, v, batch, &self.ids, |j| {
            *shift[at[j]].get_or_insert_with(|| known.pickup_shift(planner.times(), v, batch[j]))
        })
    }
}

/// The trips of vehicle `vi`. With `known` (the feasibility cache's infeasible trips of this
/// vehicle), candidates in it are not planned, and the infeasible candidates met this epoch
/// are returned for the next one; without, the second result is empty.
fn vehicle_trips(
    planner: &Planner<'_>,
    snap: &Snapshot,
    rv: &RvGraph,
    cfg: &DispatchConfig,
    vi: VehicleId,
    known: Option<&InfeasibleTrips>,
    memory: Option<&OrderMemory>,
) -> (VehicleTrips, InfeasibleTrips) {
    let v = snap.vehicle(vi);
    let times = planner.times();
    let mut infeasible = InfeasibleTrips::default();
    let mut out = VehicleTrips::default();
    let mut nodes = 0u64;
    match planner.plan(v, &[], &mut nodes) {
        Some(r) => {
            out.base = r;
            out.base_feasible = true;
        }
        None => out.base = best_effort(planner, v),
    }
    let start = Instant::now();
    let budget_ms = cfg.tuning.rtv_budget_ms;
    let budget = (budget_ms > 0).then(|| Duration::from_millis(budget_ms));
    let over = |out: &mut VehicleTrips| {
        if budget.is_some_and(|b| start.elapsed() > b) {
            out.truncated = true;
            true
        } else {
            false
        }
    };
    let max_k = match cfg.tuning.max_trip_size {
        0 => v.capacity as usize,
        m => m.min(v.capacity as usize),
    };
    let reqs =
        |ids: &[PoolIdx]| -> Vec<&PoolRequest> { ids.iter().map(|&i| snap.request(i)).collect() };
    // Size 1: the RV edges.
    let mut level: Vec<Vec<PoolIdx>> = Vec::new();
    for &r in &rv.by_vehicle[vi.idx()] {
        if let Some(route) = rv.edge(r, vi) {
            out.trips.push(Trip {
                requests: vec![r],
                route: route.clone(),
            });
            level.push(vec![r]);
        }
    }
    // For the planner's quick test (only with passengers on board): the requests of size 1
    // (sorted, as `level` is now) and the bound of the time to each one's pickup.
    let (singles, first_bounds): (Vec<PoolIdx>, Vec<Seconds>) = if v.onboard.is_empty() {
        (Vec::new(), Vec::new())
    } else {
        level
            .iter()
            .map(|t| (t[0], planner.first_bound(v, snap.request(t[0]))))
            .unzip()
    };
    // The last epoch's orders, looked up only for trips long enough to pay for it
    // ([`reuse::MIN_STOPS`]), and so only for vehicles that can have such trips.
    let long = |k: usize| v.onboard.len() + 2 * k >= reuse::MIN_STOPS;
    // The singles are the first trips, in `level`'s order.
    let n_singles = level.len();
    let looks_up = memory.is_some() && long(max_k.min(n_singles));
    let mut prior: Option<LazyPrior> = None;
    // One buffer each for the candidate, its subsets and its requests, reused (most
    // candidates are infeasible and need no copy).
    let mut cand: Vec<PoolIdx> = Vec::with_capacity(max_k);
    let mut sub: Vec<PoolIdx> = Vec::with_capacity(max_k);
    let mut batch: Vec<&PoolRequest> = Vec::with_capacity(max_k);
    let mut ids: Vec<RequestId> = Vec::with_capacity(max_k);
    let mut k = 2;
    while k <= max_k && level.len() >= 2 && !out.truncated {
        // Each level is sorted lexicographically (level 1 is, and joining in this order keeps
        // it so), so a subset is found by binary search.
        debug_assert!(level.windows(2).all(|w| w[0] < w[1]));
        let mut next: Vec<Vec<PoolIdx>> = Vec::new();
        // Candidates come in lexicographic order (of pool index, and so of request id).
        let mut cursor = known.map(|t| t.cursor(k));
        // Whether the planner's "none" for a trip of this size proves it infeasible.
        let proves = known.is_some() && planner.proves_infeasible(v, k);
        // Whether an infeasibility found now holds at the next epoch too.
        let lasts = |trip: &[PoolIdx]| {
            times.is_fixed() || {
                let latest = trip.iter().map(|&r| snap.request(r).dropoff_deadline).max();
                cache::trip_infeasibility_survives(times, snap, latest.unwrap_or(Seconds::ZERO), vi)
            }
        };
        'outer: for i in 0..level.len() {
            for j in i + 1..level.len() {
                let (a, b) = (&level[i], &level[j]);
                if a[..k - 2] != b[..k - 2] {
                    // Sorted lexicographically: no later j shares the prefix either.
                    break;
                }
                let (x, y) = (a[k - 2], b[k - 2]);
                if k == 2 && !rv.shareable(x, y) {
                    continue;
                }
                cand.clear();
                cand.extend_from_slice(a);
                cand.push(y);
                if k > 2 {
                    // Every (k-1)-subset must be a feasible trip of this vehicle.
                    let all = (0..k).all(|skip| {
                        sub.clear();
                        sub.extend(
                            cand.iter()
                                .enumerate()
                                .filter(|(p, _)| *p != skip)
                                .map(|(_, r)| *r),
                        );
                        level.binary_search(&sub).is_ok()
                    });
                    if !all {
                        continue;
                    }
                }
                if known.is_some() {
                    ids.clear();
                    ids.extend(cand.iter().map(|&r| snap.request(r).id));
                }
                let skip = cursor.as_mut().is_some_and(|c| c.contains(&ids));
                let mut refuted = false;
                let route = if skip {
                    out.known_infeasible += 1;
                    None
                } else {
                    if over(&mut out) {
                        break 'outer;
                    }
                    batch.clear();
                    batch.extend(cand.iter().map(|&r| snap.request(r)));
                    let reused = if looks_up && long(k) {
                        prior
                            .get_or_insert_with(|| {
                                let known = memory.and_then(|m| m.vehicle(snap, times, vi));
                                LazyPrior::new(known, n_singles)
                            })
                            .route(planner, v, &out.trips[..n_singles], &cand, &batch)
                    } else {
                        None
                    };
                    // Every request of a candidate is one of the singles (0 would be a
                    // valid bound anyway).
                    let first = |j: usize| {
                        singles
                            .binary_search(&cand[j])
                            .map_or(Seconds::ZERO, |i| first_bounds[i])
                    };
                    if reused.is_some() {
                        out.reused += 1;
                        reused
                    } else if planner.may_serve(v, &batch, first) {
                        planner.plan(v, &batch, &mut nodes)
                    } else {
                        // Refuted: the plan would be `None` (and that is a proof).
                        out.refuted += 1;
                        refuted = true;
                        None
                    }
                };
                match route {
                    Some(route) => {
                        out.trips.push(Trip {
                            requests: cand.clone(),
                            route,
                        });
                        next.push(cand.clone());
                    }
                    // Known, proved by the planner, or refuted: infeasible for certain.
                    None if known.is_some() && (skip || proves || refuted) && lasts(&cand) => {
                        infeasible.push(&ids)
                    }
                    None => {}
                }
            }
        }
        level = next;
        k += 1;
    }
    // The requests assigned to this vehicle earlier must remain servable by it.
    let mut prev: Vec<PoolIdx> = v
        .assigned
        .iter()
        .filter_map(|id| {
            snap.requests
                .binary_search_by_key(id, |r| r.id)
                .ok()
                .map(|i| PoolIdx(i as u32))
        })
        .collect();
    prev.sort_unstable();
    if !prev.is_empty() && !out.trips.iter().any(|t| t.requests == prev) {
        if let Some(route) = planner.plan(v, &reqs(&prev), &mut nodes) {
            out.trips.push(Trip {
                requests: prev,
                route,
            });
        }
    }
    out.search_nodes = nodes;
    (out, infeasible)
}

/// Builds the RTV graph for every vehicle (in parallel), planning every candidate.
pub fn build(
    planner: &Planner<'_>,
    snap: &Snapshot,
    rv: &RvGraph,
    cfg: &DispatchConfig,
    memory: Option<&OrderMemory>,
) -> RtvGraph {
    let vehicles = (0..snap.vehicles.len())
        .into_par_iter()
        .map(|vi| vehicle_trips(planner, snap, rv, cfg, VehicleId(vi as u32), None, memory).0)
        .collect();
    RtvGraph { vehicles }
}

/// Builds the RTV graph as [`build`] does, skipping the candidates the feasibility cache
/// knows to be infeasible, and stores this epoch's infeasible candidates in the cache (whose
/// [`FeasibilityCache::begin_epoch`] the RV step has called for this snapshot).
pub fn build_cached(
    planner: &Planner<'_>,
    snap: &Snapshot,
    rv: &RvGraph,
    cfg: &DispatchConfig,
    cache: &mut FeasibilityCache,
    memory: Option<&OrderMemory>,
) -> RtvGraph {
    let known: &FeasibilityCache = cache;
    let (vehicles, infeasible): (Vec<VehicleTrips>, Vec<InfeasibleTrips>) =
        (0..snap.vehicles.len())
            .into_par_iter()
            .map(|vi| {
                let vi = VehicleId(vi as u32);
                let known = Some(known.infeasible_trips(vi));
                vehicle_trips(planner, snap, rv, cfg, vi, known, memory)
            })
            .unzip();
    cache.store_trips(infeasible);
    RtvGraph { vehicles }
}
