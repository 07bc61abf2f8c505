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

/// k-means labels and centroids (k-means++ initialisation, best of `runs` restarts, seeded) of
/// 2-D points; `k` is clamped to the number of points. Deterministic for a given seed.
pub fn kmeans_points(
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
