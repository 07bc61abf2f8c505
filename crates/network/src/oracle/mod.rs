//! Travel-time oracles: the seam between the network and everything that plans on it.
//!
//! [`TravelTimeOracle`] answers `tt(a, b)` and the shortest path. Backends:
//! * [`MatrixOracle`]: all-pairs table from parallel Dijkstra, O(1) queries; the default up to
//!   [`MATRIX_MAX_NODES`] nodes (the table takes `4 n²` bytes: 67 MB for Manhattan);
//! * [`ChOracle`]: contraction hierarchy (`fast_paths`) for larger networks;
//! * [`DijkstraOracle`]: no preprocessing, one search per query; the reference the others
//!   are tested against.

mod ch;
pub mod dijkstra;
mod matrix;

pub use ch::ChOracle;
pub use dijkstra::DijkstraOracle;
pub use matrix::MatrixOracle;

use crate::graph::RoadNetwork;
use crate::types::{NodeId, Seconds};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Largest network for which [`Backend::Auto`] picks the all-pairs table.
pub const MATRIX_MAX_NODES: usize = 20_000;

/// Shortest travel times and paths on a fixed network.
pub trait TravelTimeOracle: Send + Sync {
    /// Shortest travel time from `a` to `b` ([`Seconds::INFINITY`] if unreachable).
    fn tt(&self, a: NodeId, b: NodeId) -> Seconds;
    /// A shortest path from `a` to `b` as a node sequence starting with `a` and ending with
    /// `b` (just `[a]` when `a == b`; empty if unreachable). Deterministic.
    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId>;
    /// The network answered for.
    fn network(&self) -> &RoadNetwork;
    /// Short backend name, for reports.
    fn backend(&self) -> &'static str;
}

/// Which oracle to build.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// Table up to [`MATRIX_MAX_NODES`] nodes, contraction hierarchy beyond.
    #[default]
    Auto,
    /// All-pairs table.
    Matrix,
    /// Contraction hierarchy.
    Ch,
    /// Plain Dijkstra per query (slow; for checks).
    Dijkstra,
}

impl std::str::FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Backend::Auto),
            "matrix" => Ok(Backend::Matrix),
            "ch" => Ok(Backend::Ch),
            "dijkstra" => Ok(Backend::Dijkstra),
            _ => Err(format!(
                "unknown oracle backend `{s}` (auto, matrix, ch, dijkstra)"
            )),
        }
    }
}

/// Builds the oracle chosen by `backend` (using rayon's global pool where parallel).
pub fn build(net: Arc<RoadNetwork>, backend: Backend) -> Arc<dyn TravelTimeOracle> {
    let backend = match backend {
        Backend::Auto if net.num_nodes() <= MATRIX_MAX_NODES => Backend::Matrix,
        Backend::Auto => Backend::Ch,
        b => b,
    };
    match backend {
        Backend::Matrix => Arc::new(MatrixOracle::build(net)),
        Backend::Ch => Arc::new(ChOracle::build(net)),
        _ => Arc::new(DijkstraOracle::new(net)),
    }
}

/// Total travel time along a node path, summing edge times (`None` if a step is not an edge).
pub fn path_time(net: &RoadNetwork, path: &[NodeId]) -> Option<Seconds> {
    path.windows(2).map(|w| net.edge_time(w[0], w[1])).sum()
}
