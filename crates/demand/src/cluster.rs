//! k-means clustering of network nodes on their coordinates (`linfa-clustering`), for the
//! proactive-rebalancing demand model.
//!
//! Coordinates are projected to local metres first so that distances are isotropic. `k` can be
//! derived from a walking range α as `area / (2π α²)`, with `area` the convex hull of the nodes.

use crate::error::{DemandError, Result};
use geo::{Area, ConvexHull, MultiPoint, Point};
use linfa::prelude::*;
use linfa_clustering::KMeans;
use ndarray::Array2;
use rand_xoshiro::rand_core::SeedableRng as _;
use rand_xoshiro::Xoshiro256Plus;
use ridepool_network::{LatLon, NodeId, RoadNetwork};

const M_PER_DEG: f64 = 111_195.0;

fn project(net: &RoadNetwork) -> Vec<[f64; 2]> {
    let lat0 = net.coords().iter().map(|c| c.lat).sum::<f64>() / net.num_nodes() as f64;
    let cl = lat0.to_radians().cos();
    net.coords()
        .iter()
        .map(|c| [c.lon * cl * M_PER_DEG, c.lat * M_PER_DEG])
        .collect()
}

/// Largest `points × k` handed to `linfa-clustering`. Up to here it is fast (Manhattan's 4,091
/// nodes into 65 clusters: 1.7 s for 10 restarts) and every published result was computed with
/// it; beyond, [`lloyd`] does the same algorithm with at most 3 restarts (15k nodes into 327
/// clusters, 10 restarts: linfa 74 s, `lloyd` 2.7 s; with 3 restarts under 1 s, on 2 cores).
pub const LINFA_MAX_WORK: usize = 1_000_000;

/// k-means labels and centroids (k-means++ initialisation, best of `runs` restarts, seeded) of
/// 2-D points; `k` is clamped to the number of points. Deterministic for a given seed.
/// Small instances use `linfa-clustering`, large ones [`lloyd`] (see [`LINFA_MAX_WORK`]).
pub fn kmeans_points(
    points: &[[f64; 2]],
    k: usize,
    seed: u64,
    runs: usize,
) -> Result<(Vec<u32>, Vec<[f64; 2]>)> {
    if points.len().saturating_mul(k) > LINFA_MAX_WORK {
        // k-means++ seeding makes restarts matter little; three keep start-up in seconds.
        return Ok(lloyd(points, k.min(points.len()), seed, runs.min(3)));
    }
    kmeans_linfa(points, k, seed, runs)
}

/// Lloyd's k-means with k-means++ seeding (ChaCha8 from `seed`), best of `runs` restarts by
/// inertia; each restart iterates until no point changes cluster (at most 300 times). The
/// assignment step runs in parallel and collects in point order, so the result does not depend
/// on the thread count. An emptied cluster keeps its centroid.
pub fn lloyd(points: &[[f64; 2]], k: usize, seed: u64, runs: usize) -> (Vec<u32>, Vec<[f64; 2]>) {
    use rand::{Rng, SeedableRng};
    use rayon::prelude::*;
    let d2 = |a: &[f64; 2], b: &[f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let nearest = |p: &[f64; 2], cents: &[[f64; 2]]| -> (u32, f64) {
        let mut best = (0u32, f64::INFINITY);
        for (i, c) in cents.iter().enumerate() {
            let d = d2(p, c);
            if d < best.1 {
                best = (i as u32, d);
            }
        }
        best
    };
    let mut best: Option<(f64, Vec<u32>, Vec<[f64; 2]>)> = None;
    if k == 0 || points.is_empty() {
        return (Vec::new(), Vec::new());
    }
    for run in 0..runs.max(1) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
            seed ^ (run as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
        );
        // k-means++: each next centre drawn with probability ∝ squared distance.
        let mut cents = vec![points[rng.random_range(0..points.len())]];
        let mut dist: Vec<f64> = points.iter().map(|p| d2(p, &cents[0])).collect();
        // Greedy k-means++ (as scikit-learn): 2 + ln k candidates per step, keep the one that
        // lowers the potential most.
        let trials = 2 + (k as f64).ln() as usize;
        while cents.len() < k {
            let total: f64 = dist.iter().sum();
            let mut pick = None::<(f64, Vec<f64>, [f64; 2])>;
            for _ in 0..trials {
                let next = if total > 0.0 {
                    let mut x = rng.random::<f64>() * total;
                    dist.iter()
                        .position(|&d| {
                            x -= d;
                            x <= 0.0
                        })
                        .unwrap_or(points.len() - 1)
                } else {
                    rng.random_range(0..points.len())
                };
                let c = points[next];
                let nd: Vec<f64> = dist
                    .par_iter()
                    .zip(points)
                    .map(|(&d, p)| d.min(d2(p, &c)))
                    .collect();
                let pot: f64 = nd.iter().sum();
                if pick.as_ref().is_none_or(|b| pot < b.0) {
                    pick = Some((pot, nd, c));
                }
            }
            if let Some((_, nd, c)) = pick {
                dist = nd;
                cents.push(c);
            }
        }
        let mut labels = vec![u32::MAX; points.len()];
        let mut converged = false;
        for _ in 0..300 {
            let assigned: Vec<(u32, f64)> = points.par_iter().map(|p| nearest(p, &cents)).collect();
            let changed = assigned.iter().zip(&labels).any(|(a, &l)| a.0 != l);
            labels = assigned.iter().map(|a| a.0).collect();
            if !changed {
                converged = true;
                break;
            }
            let mut sum = vec![[0.0f64; 3]; k];
            for (p, &l) in points.iter().zip(&labels) {
                let s = &mut sum[l as usize];
                s[0] += p[0];
                s[1] += p[1];
                s[2] += 1.0;
            }
            for (c, s) in cents.iter_mut().zip(&sum) {
                if s[2] > 0.0 {
                    *c = [s[0] / s[2], s[1] / s[2]];
                }
            }
        }
        if !converged {
            labels = points.par_iter().map(|p| nearest(p, &cents).0).collect();
        }
        let inertia: f64 = points
            .iter()
            .zip(&labels)
            .map(|(p, &l)| d2(p, &cents[l as usize]))
            .sum();
        if best.as_ref().is_none_or(|b| inertia < b.0) {
            best = Some((inertia, labels, cents));
        }
    }
    best.map(|b| (b.1, b.2)).unwrap_or_default()
}

fn kmeans_linfa(
    points: &[[f64; 2]],
    k: usize,
    seed: u64,
    runs: usize,
) -> Result<(Vec<u32>, Vec<[f64; 2]>)> {
    let k = k.min(points.len());
    if k == 0 {
        return Ok((Vec::new(), Vec::new()));
    }
    let mut data = Array2::<f64>::zeros((points.len(), 2));
    for (i, p) in points.iter().enumerate() {
        data[[i, 0]] = p[0];
        data[[i, 1]] = p[1];
    }
    let dataset = DatasetBase::from(data);
    let model = KMeans::params_with_rng(k, Xoshiro256Plus::seed_from_u64(seed))
        .n_runs(runs)
        .max_n_iterations(200)
        .tolerance(1e-3)
        .fit(&dataset)
        .map_err(|e| DemandError::option("clusters", format!("k-means failed: {e}")))?;
    let labels = model.predict(&dataset).iter().map(|&l| l as u32).collect();
    let c = model.centroids();
    let cents = (0..k).map(|i| [c[[i, 0]], c[[i, 1]]]).collect();
    Ok((labels, cents))
}

/// Projects coordinates to local metres (equirectangular around latitude `lat0`).
pub fn project_m(coords: &[LatLon], lat0: f64) -> Vec<[f64; 2]> {
    let cl = lat0.to_radians().cos();
    coords
        .iter()
        .map(|c| [c.lon * cl * M_PER_DEG, c.lat * M_PER_DEG])
        .collect()
}

/// Convex-hull area of the network's nodes, m².
pub fn network_area_m2(net: &RoadNetwork) -> f64 {
    let mp: MultiPoint<f64> = project(net)
        .into_iter()
        .map(|[x, y]| Point::new(x, y))
        .collect();
    mp.convex_hull().unsigned_area()
}

/// `k = round(area / (2π α²))`, at least 1 and at most the number of nodes.
pub fn k_for_walking_range(net: &RoadNetwork, alpha_m: f64) -> Result<usize> {
    if !(alpha_m > 0.0 && alpha_m.is_finite()) {
        return Err(DemandError::option(
            "alpha",
            format!("walking range {alpha_m} must be positive"),
        ));
    }
    let k = (network_area_m2(net) / (2.0 * std::f64::consts::PI * alpha_m * alpha_m)).round();
    Ok((k as usize).clamp(1, net.num_nodes()))
}

/// A clustering of the network's nodes.
#[derive(Clone, Debug)]
pub struct NodeClusters {
    /// Cluster of each node.
    pub of_node: Vec<u32>,
    /// Centroid of each cluster.
    pub centroids: Vec<LatLon>,
    /// Network node nearest to each centroid.
    pub representative: Vec<NodeId>,
}

impl NodeClusters {
    /// Number of clusters.
    pub fn k(&self) -> usize {
        self.centroids.len()
    }
    /// Cluster of a node.
    pub fn cluster_of(&self, n: NodeId) -> usize {
        self.of_node[n.idx()] as usize
    }

    /// k-means (k-means++ initialisation, seeded) on projected node coordinates.
    pub fn kmeans(net: &RoadNetwork, k: usize, seed: u64) -> Result<Self> {
        if k == 0 || k > net.num_nodes() {
            return Err(DemandError::option(
                "clusters",
                format!("k = {k} must be in 1..={}", net.num_nodes()),
            ));
        }
        let pts = project(net);
        let (of_node, cents) = kmeans_points(&pts, k, seed, 10)?;
        let lat0 = net.coords().iter().map(|c| c.lat).sum::<f64>() / net.num_nodes() as f64;
        let cl = lat0.to_radians().cos();
        let mut centroids = Vec::with_capacity(k);
        let mut representative = Vec::with_capacity(k);
        for &[x, y] in &cents {
            centroids.push(LatLon {
                lat: y / M_PER_DEG,
                lon: x / (cl * M_PER_DEG),
            });
            let best = pts
                .iter()
                .enumerate()
                .map(|(i, p)| ((p[0] - x).powi(2) + (p[1] - y).powi(2), i))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                .map_or(0, |(_, i)| i);
            representative.push(NodeId(best as u32));
        }
        Ok(NodeClusters {
            of_node,
            centroids,
            representative,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn inertia(points: &[[f64; 2]], labels: &[u32], cents: &[[f64; 2]]) -> f64 {
        points
            .iter()
            .zip(labels)
            .map(|(p, &l)| {
                let c = cents[l as usize];
                (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)
            })
            .sum()
    }

    #[test]
    fn lloyd_matches_linfa_in_quality_and_is_a_fixed_point() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        // Clustered points: 40 blobs of 60 points in a 20 km square.
        let mut pts = Vec::new();
        for _ in 0..40 {
            let (cx, cy) = (
                rng.random::<f64>() * 20_000.0,
                rng.random::<f64>() * 20_000.0,
            );
            for _ in 0..60 {
                pts.push([
                    cx + rng.random::<f64>() * 400.0,
                    cy + rng.random::<f64>() * 400.0,
                ]);
            }
        }
        let (la, ca) = kmeans_linfa(&pts, 40, 1, 10).expect("linfa");
        let (lb, cb) = lloyd(&pts, 40, 1, 10);
        let (ia, ib) = (inertia(&pts, &la, &ca), inertia(&pts, &lb, &cb));
        assert!(ib <= ia * 1.05, "lloyd {ib} vs linfa {ia}");
        // Every point is at its nearest centroid, and every centroid is its points' mean.
        for (p, &l) in pts.iter().zip(&lb) {
            let d = |c: &[f64; 2]| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2);
            assert!(cb.iter().all(|c| d(&cb[l as usize]) <= d(c)));
        }
        for (i, c) in cb.iter().enumerate() {
            let mine: Vec<&[f64; 2]> = pts
                .iter()
                .zip(&lb)
                .filter(|(_, &l)| l as usize == i)
                .map(|(p, _)| p)
                .collect();
            if !mine.is_empty() {
                let mx = mine.iter().map(|p| p[0]).sum::<f64>() / mine.len() as f64;
                assert!((mx - c[0]).abs() < 1e-6);
            }
        }
        assert_eq!(lloyd(&pts, 40, 1, 10), lloyd(&pts, 40, 1, 10));
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        assert_eq!(one.install(|| lloyd(&pts, 40, 1, 3)), lloyd(&pts, 40, 1, 3));
    }
}
