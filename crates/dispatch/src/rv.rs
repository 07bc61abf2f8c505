//! The RV graph: request–vehicle edges (the vehicle can serve the request with its passengers)
//! and request–request edges (an empty virtual vehicle at either origin, now, can serve both).
//!
//! Candidate vehicles of a request are those that can reach its origin by its pickup deadline.
//! Optional caps keep only the `max_vehicles_per_request` vehicles that reach the origin
//! soonest (ties: lower vehicle id) and, per vehicle, the `max_requests_per_vehicle` requests
//! it reaches soonest; with caps the search is no longer exhaustive.

use crate::config::DispatchConfig;
use crate::planner::Planner;
use crate::route::Route;
use crate::snapshot::{Snapshot, VehicleState};
use rayon::prelude::*;
use ridepool_network::{Seconds, TravelTimeOracle};

/// Request–vehicle and request–request edges of one epoch. Requests are pool indices.
#[derive(Clone, Debug, Default)]
pub struct RvGraph {
    /// Per request: candidate vehicles that can reach its origin in time (sorted).
    pub candidates: Vec<Vec<u32>>,
    /// Per request: `(vehicle, single-request route)` for every feasible vehicle (sorted).
    pub rv: Vec<Vec<(u32, Route)>>,
    /// Per vehicle: requests with an RV edge (sorted).
    pub by_vehicle: Vec<Vec<u32>>,
    /// Per request: requests it can share with (sorted).
    pub rr: Vec<Vec<u32>>,
    /// Planner search nodes spent.
    pub search_nodes: u64,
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
    pub fn shareable(&self, a: u32, b: u32) -> bool {
        self.rr[a as usize].binary_search(&b).is_ok()
    }
}

/// Candidate vehicles for every request: reach the origin by the pickup deadline.
pub fn candidates(
    snap: &Snapshot,
    oracle: &dyn TravelTimeOracle,
    cfg: &DispatchConfig,
) -> Vec<Vec<u32>> {
    snap.requests
        .par_iter()
        .map(|r| {
            let mut c: Vec<(Seconds, u32)> = snap
                .vehicles
                .iter()
                .filter(|v| v.capacity > 0)
                .filter_map(|v| {
                    let t = v.time + oracle.tt(v.node, r.origin);
                    (t <= r.pickup_deadline).then_some((t, v.id.0))
                })
                .collect();
            if cfg.max_vehicles_per_request > 0 && c.len() > cfg.max_vehicles_per_request {
                c.sort_unstable();
                c.truncate(cfg.max_vehicles_per_request);
            }
            let mut ids: Vec<u32> = c.into_iter().map(|(_, v)| v).collect();
            ids.sort_unstable();
            ids
        })
        .collect()
}

/// RV edges of one request against the given candidate vehicles.
pub fn request_edges(
    planner: &Planner<'_>,
    snap: &Snapshot,
    req: u32,
    cands: &[u32],
    nodes: &mut u64,
) -> Vec<(u32, Route)> {
    let r = &snap.requests[req as usize];
    cands
        .iter()
        .filter_map(|&v| {
            planner
                .plan(&snap.vehicles[v as usize], &[r], nodes)
                .map(|rt| (v, rt))
        })
        .collect()
}

/// RR edges of request `a` with every later request.
fn rr_row(planner: &Planner<'_>, snap: &Snapshot, a: usize, cap: u8, nodes: &mut u64) -> Vec<u32> {
    let oracle = planner.oracle();
    let ra = &snap.requests[a];
    let mut out = Vec::new();
    for (b, rb) in snap.requests.iter().enumerate().skip(a + 1) {
        let ab = snap.now + oracle.tt(ra.origin, rb.origin) <= rb.pickup_deadline;
        let ba = snap.now + oracle.tt(rb.origin, ra.origin) <= ra.pickup_deadline;
        if !ab && !ba {
            continue;
        }
        let virt = |at| VehicleState {
            id: crate::snapshot::VehicleId(u32::MAX),
            node: at,
            time: snap.now,
            capacity: cap,
            onboard: Vec::new(),
            assigned: Vec::new(),
            rebalancing: false,
        };
        let ok = (ab && planner.plan(&virt(ra.origin), &[ra, rb], nodes).is_some())
            || (ba && planner.plan(&virt(rb.origin), &[ra, rb], nodes).is_some());
        if ok {
            out.push(b as u32);
        }
    }
    out
}

/// Assembles the graph from per-request RV edges, applying the per-vehicle cap, and computes
/// the RR edges.
pub fn assemble(
    planner: &Planner<'_>,
    snap: &Snapshot,
    cfg: &DispatchConfig,
    candidates: Vec<Vec<u32>>,
    mut rv: Vec<Vec<(u32, Route)>>,
    mut search_nodes: u64,
) -> RvGraph {
    let nv = snap.vehicles.len();
    let mut by_vehicle: Vec<Vec<(Seconds, u32)>> = vec![Vec::new(); nv];
    for (r, edges) in rv.iter().enumerate() {
        for (v, route) in edges {
            let pickup = route
                .stops
                .iter()
                .find(|s| s.request == snap.requests[r].id)
                .map_or(Seconds::INFINITY, |s| s.time);
            by_vehicle[*v as usize].push((pickup, r as u32));
        }
    }
    if cfg.max_requests_per_vehicle > 0 {
        let cap = cfg.max_requests_per_vehicle;
        for (v, list) in by_vehicle.iter_mut().enumerate() {
            if list.len() > cap {
                list.sort_unstable();
                for &(_, r) in &list[cap..] {
                    rv[r as usize].retain(|(w, _)| *w as usize != v);
                }
                list.truncate(cap);
            }
        }
    }
    let by_vehicle: Vec<Vec<u32>> = by_vehicle
        .into_iter()
        .map(|l| {
            let mut ids: Vec<u32> = l.into_iter().map(|(_, r)| r).collect();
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
    let half: Vec<(Vec<u32>, u64)> = (0..snap.requests.len())
        .into_par_iter()
        .map(|a| {
            let mut n = 0;
            let row = rr_row(planner, snap, a, cap, &mut n);
            (row, n)
        })
        .collect();
    let mut rr: Vec<Vec<u32>> = vec![Vec::new(); snap.requests.len()];
    for (a, (row, n)) in half.into_iter().enumerate() {
        search_nodes += n;
        for b in row {
            rr[a].push(b);
            rr[b as usize].push(a as u32);
        }
    }
    for row in &mut rr {
        row.sort_unstable();
    }
    RvGraph {
        candidates,
        rv,
        by_vehicle,
        rr,
        search_nodes,
    }
}

/// The whole RV graph, RV edges computed request by request in parallel.
pub fn build(
    planner: &Planner<'_>,
    snap: &Snapshot,
    cfg: &DispatchConfig,
    oracle: &dyn TravelTimeOracle,
) -> RvGraph {
    let cands = candidates(snap, oracle, cfg);
    let per: Vec<(Vec<(u32, Route)>, u64)> = (0..snap.requests.len() as u32)
        .into_par_iter()
        .map(|r| {
            let mut n = 0;
            let e = request_edges(planner, snap, r, &cands[r as usize], &mut n);
            (e, n)
        })
        .collect();
    let nodes = per.iter().map(|p| p.1).sum();
    let rv = per.into_iter().map(|p| p.0).collect();
    assemble(planner, snap, cfg, cands, rv, nodes)
}
