//! The RV graph: request–vehicle edges (the vehicle can serve the request with its passengers)
//! and request–request edges (an empty virtual vehicle at either origin, now, can serve both).
//!
//! Candidate vehicles of a request are those that can reach its origin by its pickup deadline
//! (asked of the lower metric with hourly times, so that no feasible vehicle is left out).
//! Optional caps keep only the `max_vehicles_per_request` vehicles that reach the origin
//! soonest (ties: lower vehicle id) and, per vehicle, the `max_requests_per_vehicle` requests
//! it reaches soonest; with caps the search is no longer exhaustive.

use crate::cache::{self, FeasibilityCache, TripCursor};
use crate::config::{DispatchConfig, Partition};
use crate::partition;
use crate::planner::Planner;
use crate::route::Route;
use crate::snapshot::{PoolIdx, PoolRequest, Snapshot, VehicleId, VehicleState};
use rayon::prelude::*;
use ridepool_demand::RequestId;
use ridepool_network::{NodeId, Seconds, Times};

/// Request–vehicle and request–request edges of one epoch. The outer vectors are indexed by
/// [`PoolIdx`] (per request) or [`VehicleId`] (per vehicle).
#[derive(Clone, Debug, Default)]
pub struct RvGraph {
    /// Per request: candidate vehicles that can reach its origin in time (sorted; with the
    /// cache's narrower scan, only those among its cached vehicles: [`candidates_among`]).
    pub candidates: Vec<Vec<VehicleId>>,
    /// Per request: `(vehicle, single-request route)` for every feasible vehicle (sorted).
    pub rv: Vec<Vec<(VehicleId, Route)>>,
    /// Per vehicle: requests with an RV edge (sorted).
    pub by_vehicle: Vec<Vec<PoolIdx>>,
    /// Per request: requests it can share with (sorted).
    pub rr: Vec<Vec<PoolIdx>>,
    /// Planner search nodes spent.
    pub search_nodes: u64,
    /// Request pairs not planned because the feasibility cache knew them to be unshareable.
    pub known_unshareable: u64,
}

impl RvGraph {
    /// Number of request–vehicle edges.
    pub fn rv_edges(&self) -> usize {
        self.rv.iter().map(Vec::len).sum()
    }
    /// Number of (undirected) request–request edges.
    pub fn rr_edges(&self) -> usize {
        self.rr.iter().map(Vec::len).sum::<usize>() / 2
    }
    /// Whether requests `a` and `b` share an RR edge.
    pub fn shareable(&self, a: PoolIdx, b: PoolIdx) -> bool {
        self.rr[a.idx()].binary_search(&b).is_ok()
    }

    /// The RV edge of request `r` and vehicle `v`, if any.
    pub fn edge(&self, r: PoolIdx, v: VehicleId) -> Option<&Route> {
        self.rv[r.idx()]
            .iter()
            .find(|(w, _)| *w == v)
            .map(|(_, route)| route)
    }
}

/// Each of `requests`' origins with its pickup deadline, in their order: the targets of one
/// bulk bounded scan ([`TravelTimeOracle::tt_many_within`]).
///
/// [`TravelTimeOracle::tt_many_within`]: ridepool_network::TravelTimeOracle::tt_many_within
fn origin_deadlines<'r>(requests: impl Iterator<Item = &'r PoolRequest>) -> Vec<(NodeId, Seconds)> {
    requests.map(|r| (r.origin, r.pickup_deadline)).collect()
}

/// Candidate vehicles for every request: reach the origin by the pickup deadline.
///
/// Asked of the whole fleet in one
/// [`tt_many_within`](ridepool_network::TravelTimeOracle::tt_many_within) call (vehicle by
/// vehicle, so the table reads one row per vehicle; the CCH skips far requests by cells),
/// then turned into per-request lists in vehicle order: the same lists as asking request by
/// request. On the full-day run's peak the request-by-request scan read 3,000 × 1,000 table
/// entries column-wise per epoch.
pub fn candidates(snap: &Snapshot, times: &Times<'_>, cfg: &DispatchConfig) -> Vec<Vec<VehicleId>> {
    let all: Vec<PoolIdx> = snap.pool_indices().collect();
    let per_request = scan(snap, times, &all);
    // Each list is in vehicle order; the cap keeps the earliest arrivals, in vehicle order.
    let cap = cfg.tuning.max_vehicles_per_request;
    per_request
        .into_par_iter()
        .map(|mut c| {
            let capped = cap > 0 && c.len() > cap;
            if capped {
                c.sort_unstable();
                c.truncate(cap);
            }
            let mut ids: Vec<VehicleId> = c.into_iter().map(|(_, v)| v).collect();
            if capped {
                ids.sort_unstable();
            }
            ids
        })
        .collect()
}

/// For each request of `targets` (in that order), the vehicles that reach its origin by its
/// pickup deadline, with their arrival there, in vehicle order: every vehicle with seats,
/// leaving its next node when it gets there, in one bulk bounded call (`v.time + tt ≤
/// deadline`, exact either way).
fn scan(snap: &Snapshot, times: &Times<'_>, targets: &[PoolIdx]) -> Vec<Vec<(Seconds, VehicleId)>> {
    let mut per_target: Vec<Vec<(Seconds, VehicleId)>> = vec![Vec::new(); targets.len()];
    if targets.is_empty() {
        return per_target;
    }
    let fleet: Vec<&VehicleState> = snap.vehicles.iter().filter(|v| v.capacity > 0).collect();
    let from: Vec<(NodeId, Seconds)> = fleet.iter().map(|v| (v.node, v.time)).collect();
    let to = origin_deadlines(targets.iter().map(|&r| snap.request(r)));
    let reached = times.lower().tt_many_within(&from, &to);
    for (v, reachable) in fleet.iter().zip(reached) {
        for (k, tt) in reachable {
            per_target[k as usize].push((v.time + tt, v.id));
        }
    }
    per_target
}

/// Candidate vehicles of every request as [`candidates`] finds them without a cap, except
/// that a request with a list in `known` is asked only about the vehicles in it (sorted):
/// its entry is `candidates ∩ known`. The feasibility cache checks a request it knows only
/// against its cached vehicles, so with fixed times and no cap this gives every check the
/// full scan gives, without scanning the fleet for the requests seen before (most of the
/// pool). The requests not known are scanned vehicle by vehicle as in [`candidates`].
pub fn candidates_among(
    snap: &Snapshot,
    times: &Times<'_>,
    known: &[Option<&[VehicleId]>],
) -> Vec<Vec<VehicleId>> {
    let oracle = times.lower();
    let unknown: Vec<PoolIdx> = snap
        .pool_indices()
        .filter(|r| known[r.idx()].is_none())
        .collect();
    let mut scanned = scan(snap, times, &unknown).into_iter();
    let mut out: Vec<Vec<VehicleId>> = snap
        .requests
        .par_iter()
        .zip(known)
        .map(|(r, set)| {
            set.map_or_else(Vec::new, |set| {
                set.iter()
                    .copied()
                    .filter(|&v| {
                        let v = snap.vehicle(v);
                        v.capacity > 0
                            && oracle
                                .tt_within(v.node, r.origin, r.pickup_deadline - v.time)
                                .is_some()
                    })
                    .collect()
            })
        })
        .collect();
    for r in unknown {
        let found = scanned.next().unwrap_or_default();
        out[r.idx()] = found.into_iter().map(|(_, v)| v).collect();
    }
    out
}

/// The RV edges of every request against the vehicles it is to be checked against
/// (`check`, per request), planned vehicle by vehicle ([`Planner::plan_each`]: each vehicle's
/// passengers' drop-offs are ordered once for all its candidate requests) and returned per
/// request in the order of `check` (as each request checked its vehicles in turn before);
/// with the search nodes spent.
fn edges_by_vehicle(
    planner: &Planner<'_>,
    snap: &Snapshot,
    check: &[Vec<VehicleId>],
) -> (Vec<Vec<(VehicleId, Route)>>, u64) {
    // Per vehicle, its requests (in pool order) and its place in each one's list.
    let mut per_vehicle: Vec<Vec<(PoolIdx, u32)>> = vec![Vec::new(); snap.vehicles.len()];
    for (r, vehicles) in check.iter().enumerate() {
        for (k, v) in vehicles.iter().enumerate() {
            per_vehicle[v.idx()].push((PoolIdx(r as u32), k as u32));
        }
    }
    let planned: Vec<(Vec<Option<Route>>, u64)> = per_vehicle
        .par_iter()
        .enumerate()
        .map(|(v, list)| {
            let mut n = 0;
            let reqs: Vec<&PoolRequest> = list.iter().map(|&(r, _)| snap.request(r)).collect();
            let routes = planner.plan_each(snap.vehicle(VehicleId(v as u32)), &reqs, &mut n);
            (routes, n)
        })
        .collect();
    let mut slots: Vec<Vec<Option<(VehicleId, Route)>>> = check
        .iter()
        .map(|vehicles| vehicles.iter().map(|_| None).collect())
        .collect();
    let mut nodes = 0;
    for (v, (list, (routes, n))) in per_vehicle.iter().zip(planned).enumerate() {
        nodes += n;
        for (&(r, k), route) in list.iter().zip(routes) {
            slots[r.idx()][k as usize] = route.map(|route| (VehicleId(v as u32), route));
        }
    }
    let edges = slots
        .into_iter()
        .map(|s| s.into_iter().flatten().collect())
        .collect();
    (edges, nodes)
}

/// Per request `a`, the requests `b` whose origin an empty vehicle starting from `a`'s origin
/// now reaches by `b`'s pickup deadline (one bit each), in one bulk call asked origin by origin
/// (so that the table reads one row per request; the CCH skips far origins by cells): the
/// request–request scan needs both directions of every pair, and asking the second one pair
/// by pair read the table column-wise.
fn reach(planner: &Planner<'_>, snap: &Snapshot, live: &[bool]) -> Vec<Vec<u64>> {
    let words = snap.requests.len().div_ceil(64);
    let mut bits = vec![vec![0u64; words]; snap.requests.len()];
    // Every virtual vehicle leaves now, from a live request's origin.
    let sources: Vec<usize> = (0..snap.requests.len()).filter(|&a| live[a]).collect();
    let from: Vec<(NodeId, Seconds)> = sources
        .iter()
        .map(|&a| (snap.requests[a].origin, snap.now))
        .collect();
    let to = origin_deadlines(snap.requests.iter());
    let reached = planner.times().lower().tt_many_within(&from, &to);
    for (&a, reachable) in sources.iter().zip(reached) {
        for (b, _) in reachable {
            bits[a][b as usize / 64] |= 1 << (b % 64);
        }
    }
    bits
}

/// RR edges of request `a` with every later request. With `known` (the cache's unshareable
/// partners of `a`, sorted), those are not planned, and every partner unshareable this epoch
/// whose unshareability lasts to the next ([`crate::cache`]) is pushed to `found`.
#[allow(clippy::too_many_arguments)]
fn rr_row(
    planner: &Planner<'_>,
    snap: &Snapshot,
    a: usize,
    cap: u8,
    live: &[bool],
    reach: &[Vec<u64>],
    known: Option<&[RequestId]>,
    found: &mut Vec<RequestId>,
    skipped: &mut u64,
    nodes: &mut u64,
) -> Vec<PoolIdx> {
    let ra = &snap.requests[a];
    let times = planner.times();
    let reaches = |x: usize, y: usize| reach[x][y / 64] >> (y % 64) & 1 == 1;
    let virt = |at| VehicleState {
        id: crate::snapshot::VehicleId(u32::MAX),
        node: at,
        time: snap.now,
        capacity: cap,
        onboard: Vec::new(),
        assigned: Vec::new(),
        rebalancing: false,
        rebalance_target: None,
        heading: None,
        planned: Vec::new(),
    };
    // Ids ascend with b, as the list does: one merge walk.
    let mut cursor = known.map(|k| TripCursor::over(k, 1));
    // Whether the planner's "none" for an empty vehicle and two requests proves it.
    let proves = known.is_some() && planner.proves_infeasible(&virt(ra.origin), 2);
    let mut out = Vec::new();
    for (b, rb) in snap.requests.iter().enumerate().skip(a + 1) {
        if !live[b] {
            continue;
        }
        let ab = reaches(a, b);
        let ba = reaches(b, a);
        if !ab && !ba {
            continue;
        }
        let lasts = || {
            times.is_fixed()
                || times.constant_between(snap.now, ra.dropoff_deadline.max(rb.dropoff_deadline))
        };
        if cursor.as_mut().is_some_and(|c| c.contains(&[rb.id])) {
            *skipped += 1;
            if lasts() {
                found.push(rb.id);
            }
            continue;
        }
        let ok = (ab && planner.feasible(&virt(ra.origin), &[ra, rb], nodes))
            || (ba && planner.feasible(&virt(rb.origin), &[ra, rb], nodes));
        if ok {
            out.push(PoolIdx(b as u32));
        } else if proves && lasts() {
            found.push(rb.id);
        }
    }
    out
}

/// Figures of the RV step.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RvStats {
    /// Candidate vehicles found over all requests (see [`candidates_among`] for the cache's
    /// narrower scan).
    pub candidates: usize,
    /// Single-request checks actually made.
    pub checks: usize,
    /// Vehicle states shipped by the k-means split (partitioned mode only).
    pub shipped_kmeans: usize,
    /// Vehicle states shipped by the round-robin split (partitioned mode only).
    pub shipped_round_robin: usize,
    /// Requests left out of the trip search (no feasible vehicle).
    pub unserviceable: usize,
}

/// Assembles the graph from per-request RV edges, applying the per-vehicle cap, and computes
/// the RR edges (skipping requests without RV edges when `skip_unserviceable`; with a
/// cache, not planning the pairs it knows to be unshareable, and storing this epoch's).
#[allow(clippy::too_many_arguments)]
pub fn assemble(
    planner: &Planner<'_>,
    snap: &Snapshot,
    cfg: &DispatchConfig,
    candidates: Vec<Vec<VehicleId>>,
    mut rv: Vec<Vec<(VehicleId, Route)>>,
    mut search_nodes: u64,
    skip_unserviceable: bool,
    cache: Option<&mut FeasibilityCache>,
) -> RvGraph {
    let nv = snap.vehicles.len();
    let mut by_vehicle: Vec<Vec<(Seconds, PoolIdx)>> = vec![Vec::new(); nv];
    for (r, edges) in rv.iter().enumerate() {
        for (v, route) in edges {
            let pickup = route
                .stops
                .iter()
                .find(|s| s.request == snap.requests[r].id)
                .map_or(Seconds::INFINITY, |s| s.time);
            by_vehicle[v.idx()].push((pickup, PoolIdx(r as u32)));
        }
    }
    let cap = cfg.tuning.max_requests_per_vehicle;
    if cap > 0 {
        for (v, list) in by_vehicle.iter_mut().enumerate() {
            if list.len() > cap {
                list.sort_unstable();
                for &(_, r) in &list[cap..] {
                    rv[r.idx()].retain(|(w, _)| w.idx() != v);
                }
                list.truncate(cap);
            }
        }
    }
    let by_vehicle: Vec<Vec<PoolIdx>> = by_vehicle
        .into_iter()
        .map(|l| {
            let mut ids: Vec<PoolIdx> = l.into_iter().map(|(_, r)| r).collect();
            ids.sort_unstable();
            ids
        })
        .collect();
    let cap = snap
        .vehicles
        .iter()
        .map(|v| v.capacity)
        .max()
        .unwrap_or(0)
        .max(2);
    let live: Vec<bool> = rv
        .iter()
        .map(|e| !skip_unserviceable || !e.is_empty())
        .collect();
    let reach = reach(planner, snap, &live);
    let known = cache.as_deref();
    let half: Vec<(Vec<PoolIdx>, Vec<RequestId>, u64, u64)> = (0..snap.requests.len())
        .into_par_iter()
        .map(|a| {
            let (mut n, mut skipped) = (0, 0);
            let mut found = Vec::new();
            if !live[a] {
                return (Vec::new(), found, 0, 0);
            }
            let unshareable = known.map(|c| c.unshareable(snap.requests[a].id, cap));
            let mut row = rr_row(
                planner,
                snap,
                a,
                cap,
                &live,
                &reach,
                unshareable,
                &mut found,
                &mut skipped,
                &mut n,
            );
            row.retain(|&b| live[b.idx()]);
            (row, found, skipped, n)
        })
        .collect();
    let mut rr: Vec<Vec<PoolIdx>> = vec![Vec::new(); snap.requests.len()];
    let mut unshareable = std::collections::HashMap::new();
    let mut known_unshareable = 0;
    for (a, (row, found, skipped, n)) in half.into_iter().enumerate() {
        known_unshareable += skipped;
        if !found.is_empty() {
            unshareable.insert(snap.requests[a].id, found);
        }
        search_nodes += n;
        for b in row {
            rr[a].push(b);
            rr[b.idx()].push(PoolIdx(a as u32));
        }
    }
    for row in &mut rr {
        row.sort_unstable();
    }
    if let Some(c) = cache {
        c.store_unshareable(cap, unshareable);
    }
    RvGraph {
        candidates,
        rv,
        by_vehicle,
        rr,
        search_nodes,
        known_unshareable,
    }
}

/// The whole RV graph. With a cache, each request is checked only against its cached
/// vehicles (new requests against all candidates) and the cache is updated. With a partition,
/// the checks run as one self-contained work package per worker; both splits' shipped
/// vehicle-state counts are reported.
pub fn build(
    planner: &Planner<'_>,
    snap: &Snapshot,
    cfg: &DispatchConfig,
    mut cache: Option<&mut FeasibilityCache>,
) -> (RvGraph, RvStats) {
    let times = planner.times();
    if let Some(c) = cache.as_deref_mut() {
        c.begin_epoch(snap);
    }
    let (cands, check): (Vec<Vec<VehicleId>>, Vec<Vec<VehicleId>>) = match cache.as_deref() {
        // With hourly times the cache's update below also needs every candidate it does not
        // hold (their infeasibility may not last), and a cap ranks all of them. Otherwise a
        // known request's candidates are found among its cached vehicles only, which is
        // already what it is checked against.
        Some(c) if times.is_fixed() && cfg.tuning.max_vehicles_per_request == 0 => {
            let known: Vec<Option<&[VehicleId]>> =
                snap.requests.iter().map(|r| c.cached(r.id)).collect();
            let cands = candidates_among(snap, times, &known);
            (cands.clone(), cands)
        }
        Some(c) => {
            let cands = candidates(snap, times, cfg);
            let check = snap
                .requests
                .iter()
                .zip(&cands)
                .map(|(r, cv)| c.filter(r.id, cv))
                .collect();
            (cands, check)
        }
        None => {
            let cands = candidates(snap, times, cfg);
            (cands.clone(), cands)
        }
    };
    let mut stats = RvStats {
        candidates: cands.iter().map(Vec::len).sum(),
        checks: check.iter().map(Vec::len).sum(),
        ..Default::default()
    };
    let (rv, nodes): (Vec<Vec<(VehicleId, Route)>>, u64) = match cfg.techniques.partition {
        Partition::None => edges_by_vehicle(planner, snap, &check),
        kind => {
            let k = if cfg.tuning.workers > 0 {
                cfg.tuning.workers
            } else {
                rayon::current_num_threads()
            };
            let nv = snap.vehicles.len();
            let net = times.network();
            let km = partition::split(Partition::Kmeans, snap, net, k, cfg.seed);
            let rr = partition::split(Partition::RoundRobin, snap, net, k, cfg.seed);
            stats.shipped_kmeans = partition::shipped(&km, &check, nv);
            stats.shipped_round_robin = partition::shipped(&rr, &check, nv);
            let groups = if kind == Partition::Kmeans { km } else { rr };
            let packages: Vec<partition::WorkPackage> = groups
                .iter()
                .map(|g| partition::package(snap, g, &check))
                .collect();
            let results: Vec<(partition::WorkResult, u64)> = packages
                .par_iter()
                .map(|p| {
                    let mut n = 0;
                    let r = partition::run(planner, p, &mut n);
                    (r, n)
                })
                .collect();
            let mut rv: Vec<Vec<(VehicleId, Route)>> = vec![Vec::new(); snap.requests.len()];
            let mut nodes = 0;
            for (pkg, (res, n)) in packages.iter().zip(results) {
                nodes += n;
                for (&pi, edges) in pkg.pool_index.iter().zip(res) {
                    rv[pi.idx()] = edges;
                }
            }
            (rv, nodes)
        }
    };
    if let Some(c) = cache.as_deref_mut() {
        for ((r, edges), cv) in snap.requests.iter().zip(&rv).zip(&cands) {
            let mut recheck: Vec<VehicleId> = edges.iter().map(|e| e.0).collect();
            if !times.is_fixed() {
                recheck.extend(
                    cv.iter()
                        .copied()
                        .filter(|&v| !cache::infeasibility_survives(times, snap, r, v)),
                );
                recheck.sort_unstable();
                recheck.dedup();
            }
            c.store(r.id, recheck);
        }
    }
    stats.unserviceable = rv.iter().filter(|e| e.is_empty()).count();
    let g = assemble(
        planner,
        snap,
        cfg,
        cands,
        rv,
        nodes,
        cfg.techniques.cache,
        cache,
    );
    (g, stats)
}
