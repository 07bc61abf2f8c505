//! Partitioned parallel RV (Liu & Samaranayake, Section III-B).
//!
//! The RV edges of each request need the states of its candidate vehicles. Requests are split
//! among `k` workers, and each worker receives a self-contained [`WorkPackage`]: its requests,
//! the states of the union of their candidate vehicles, and their candidate lists. The data
//! shipped is the total number of vehicle states over all packages; a k-means split on request
//! origins (k = workers) keeps requests with similar candidate sets together and ships fewer
//! states than dealing requests out in turn. Packages own their data (no references into the
//! dispatcher), so a multi-process or multi-machine runner can serialise and ship them.

use crate::config::Partition;
use crate::planner::Planner;
use crate::route::Route;
use crate::snapshot::{PoolIdx, PoolRequest, Snapshot, VehicleId, VehicleState};
use rayon::prelude::*;
use ridepool_demand::cluster::{kmeans_points, project_m};
use ridepool_network::RoadNetwork;
use serde::{Deserialize, Serialize};

/// What one worker needs for its share of the RV step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkPackage {
    /// Pool indices of its requests (to put results back).
    pub pool_index: Vec<PoolIdx>,
    /// Its requests.
    pub requests: Vec<PoolRequest>,
    /// The states of the vehicles its requests may use (sorted by id).
    pub vehicles: Vec<VehicleState>,
    /// Per request, indices into `vehicles` to check.
    pub check: Vec<Vec<u32>>,
}

/// A worker's answer: per request, `(vehicle id, route)` for every feasible vehicle.
pub type WorkResult = Vec<Vec<(VehicleId, Route)>>;

/// Splits requests `0..n` into `k` groups.
pub fn split(
    kind: Partition,
    snap: &Snapshot,
    net: &RoadNetwork,
    k: usize,
    seed: u64,
) -> Vec<Vec<PoolIdx>> {
    let n = snap.requests.len();
    let k = k.max(1);
    let mut groups = vec![Vec::new(); k];
    match kind {
        Partition::Kmeans if n > k => {
            let coords: Vec<_> = snap.requests.iter().map(|r| net.coord(r.origin)).collect();
            let lat0 = coords.iter().map(|c| c.lat).sum::<f64>() / n as f64;
            match kmeans_points(&project_m(&coords, lat0), k, seed, 1) {
                Ok((labels, _)) => {
                    for (r, &l) in labels.iter().enumerate() {
                        groups[l as usize % k].push(PoolIdx(r as u32));
                    }
                }
                Err(_) => return split(Partition::RoundRobin, snap, net, k, seed),
            }
        }
        _ => {
            for r in 0..n {
                groups[r % k].push(PoolIdx(r as u32));
            }
        }
    }
    groups
}

/// Vehicle states shipped by a split: Σ over groups of |∪ check lists|.
pub fn shipped(groups: &[Vec<PoolIdx>], check: &[Vec<VehicleId>], n_vehicles: usize) -> usize {
    let mut mark = vec![usize::MAX; n_vehicles];
    let mut total = 0;
    for (g, reqs) in groups.iter().enumerate() {
        for &r in reqs {
            for &v in &check[r.idx()] {
                if mark[v.idx()] != g {
                    mark[v.idx()] = g;
                    total += 1;
                }
            }
        }
    }
    total
}

/// Builds the package of one group.
pub fn package(snap: &Snapshot, group: &[PoolIdx], check: &[Vec<VehicleId>]) -> WorkPackage {
    let mut vs: Vec<VehicleId> = group
        .iter()
        .flat_map(|&r| check[r.idx()].iter().copied())
        .collect();
    vs.sort_unstable();
    vs.dedup();
    let local = |v: VehicleId| vs.binary_search(&v).map_or(0, |i| i as u32);
    WorkPackage {
        pool_index: group.to_vec(),
        requests: group.iter().map(|&r| snap.request(r).clone()).collect(),
        vehicles: vs.iter().map(|&v| snap.vehicle(v).clone()).collect(),
        check: group
            .iter()
            .map(|&r| check[r.idx()].iter().map(|&v| local(v)).collect())
            .collect(),
    }
}

/// Runs one package, using the worker's own cores (here: the shared rayon pool);
/// `nodes` counts search nodes.
pub fn run(planner: &Planner<'_>, pkg: &WorkPackage, nodes: &mut u64) -> WorkResult {
    let per: Vec<(Vec<(VehicleId, Route)>, u64)> = pkg
        .requests
        .par_iter()
        .zip(&pkg.check)
        .map(|(r, check)| {
            let mut n = 0;
            let edges = check
                .iter()
                .filter_map(|&li| {
                    let v = &pkg.vehicles[li as usize];
                    planner.plan(v, &[r], &mut n).map(|route| (v.id, route))
                })
                .collect();
            (edges, n)
        })
        .collect();
    *nodes += per.iter().map(|p| p.1).sum::<u64>();
    per.into_iter().map(|p| p.0).collect()
}
