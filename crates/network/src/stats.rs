//! Summary statistics of a network, for `ridepool network info`.

use crate::graph::RoadNetwork;
use crate::scc::tarjan;
use crate::types::{LatLon, Seconds};
use serde::Serialize;

/// What `network info` prints.
#[derive(Clone, Debug, Serialize)]
pub struct NetworkStats {
    /// Nodes.
    pub nodes: usize,
    /// Directed edges.
    pub edges: usize,
    /// Strongly connected components (recomputed, so 1 after cleaning).
    pub components: u32,
    /// South-west corner of the bounding box.
    pub bbox_min: LatLon,
    /// North-east corner.
    pub bbox_max: LatLon,
    /// Shortest edge time.
    pub edge_time_min: Seconds,
    /// Median edge time.
    pub edge_time_median: Seconds,
    /// Longest edge time.
    pub edge_time_max: Seconds,
    /// Median edge speed, m/s (edge length / time).
    pub median_speed_mps: f64,
    /// Whether lengths came from the input (else great-circle estimates).
    pub lengths_from_input: bool,
}

/// South-west and north-east corners of the nodes' bounding box.
pub fn bbox(net: &RoadNetwork) -> (LatLon, LatLon) {
    let mut lo = LatLon {
        lat: f64::INFINITY,
        lon: f64::INFINITY,
    };
    let mut hi = LatLon {
        lat: f64::NEG_INFINITY,
        lon: f64::NEG_INFINITY,
    };
    for c in net.coords() {
        lo.lat = lo.lat.min(c.lat);
        lo.lon = lo.lon.min(c.lon);
        hi.lat = hi.lat.max(c.lat);
        hi.lon = hi.lon.max(c.lon);
    }
    (lo, hi)
}

/// Every edge's speed (length / time, m/s; lengths from the input or great-circle), finite
/// ones only, ascending.
pub fn sorted_speeds(net: &RoadNetwork) -> Vec<f64> {
    let mut speeds: Vec<f64> = net
        .edges()
        .map(|(_, _, t, len)| len / t.as_secs_f64())
        .filter(|s| s.is_finite())
        .collect();
    speeds.sort_by(f64::total_cmp);
    speeds
}

/// Computes the statistics.
pub fn stats(net: &RoadNetwork) -> NetworkStats {
    let (fo, head, w) = net.csr();
    let (_, components) = tarjan(fo, head);
    let (lo, hi) = bbox(net);
    let mut times: Vec<u32> = w.to_vec();
    times.sort_unstable();
    let speeds = sorted_speeds(net);
    let ms = |x: u32| Seconds::from_millis(x as i64);
    NetworkStats {
        nodes: net.num_nodes(),
        edges: net.num_edges(),
        components,
        bbox_min: lo,
        bbox_max: hi,
        edge_time_min: ms(times.first().copied().unwrap_or(0)),
        edge_time_median: ms(times.get(times.len() / 2).copied().unwrap_or(0)),
        edge_time_max: ms(times.last().copied().unwrap_or(0)),
        median_speed_mps: speeds.get(speeds.len() / 2).copied().unwrap_or(f64::NAN),
        lengths_from_input: net.has_lengths(),
    }
}
