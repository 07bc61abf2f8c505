//! Travel-time oracles: the seam between the network and everything that plans on it.
//!
//! [`TravelTimeOracle`] answers `tt(a, b)` and the shortest path. Backends:
//! * [`MatrixOracle`]: all-pairs table from parallel Dijkstra, O(1) queries; the default up to
//!   [`MATRIX_MAX_NODES`] nodes (the table takes `4 n²` bytes: 67 MB for Manhattan);
//! * [`CchOracle`]: customizable contraction hierarchy (the `cch` crate, nested dissection)
//!   queried through elimination-tree labels; the default above the table's reach;
//! * [`ChOracle`]: contraction hierarchy (`fast_paths`), point queries; kept for comparison;
//! * [`DijkstraOracle`]: no preprocessing, one search per query; the reference the others
//!   are tested against.

pub mod bound;
mod cch;
mod cells;
mod ch;
pub mod dijkstra;
mod landmarks;
mod matrix;
pub mod timed;

pub use cch::{CchOracle, LabelWork, DEFAULT_LABEL_CACHE_BYTES};
pub use ch::ChOracle;
pub use dijkstra::DijkstraOracle;
pub use matrix::MatrixOracle;
pub use timed::{hour_of, Times, TimesStats, TravelTimes};

use crate::error::NetworkError;
use crate::graph::RoadNetwork;
use crate::types::{NodeId, Seconds};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Largest network for which [`Backend::Auto`] picks the all-pairs table.
pub const MATRIX_MAX_NODES: usize = 20_000;

/// Shortest travel times and paths on a fixed network.
pub trait TravelTimeOracle: Send + Sync {
    /// Shortest travel time from `a` to `b` ([`Seconds::INFINITY`] if unreachable).
    fn tt(&self, a: NodeId, b: NodeId) -> Seconds;
    /// A shortest path from `a` to `b` as a node sequence starting with `a` and ending with
    /// `b` (just `[a]` when `a == b`; empty if unreachable). Deterministic. The table and the
    /// CCH return the *canonical* one — from each node, the first out-edge in CSR order that
    /// starts a shortest path — so that ties between equal-time paths (common with whole-second
    /// link times) break alike and a run is byte-identical with either; `ch` and `dijkstra`
    /// return some shortest path.
    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId>;
    /// The network answered for.
    fn network(&self) -> &RoadNetwork;
    /// Short backend name, for reports.
    fn backend(&self) -> &'static str;
    /// Memory held by the oracle's own structures, bytes (the network itself excluded).
    fn memory_bytes(&self) -> u64;
    /// `tt(a, b)` when it is at most `limit`, else `None`: exact either way. The candidate
    /// and request–request scans ask only this, so a backend with costly point queries can
    /// answer far pairs from a lower bound ([`bound::ChordBound`]) without a query.
    fn tt_within(&self, a: NodeId, b: NodeId, limit: Seconds) -> Option<Seconds> {
        let t = self.tt(a, b);
        (t <= limit).then_some(t)
    }
    /// [`Self::tt_within`] from one origin `a` to each `(b, limit)` of `to`, in order, into
    /// `out` (cleared first). Exact like it; one call per origin lets the table read one row
    /// while it stays in cache (the candidate scan asks every vehicle against every pool
    /// request, and asking request by request read the table column-wise).
    fn tt_from_within(&self, a: NodeId, to: &[(NodeId, Seconds)], out: &mut Vec<Option<Seconds>>) {
        out.clear();
        out.extend(to.iter().map(|&(b, limit)| self.tt_within(a, b, limit)));
    }
    /// Every pair of `from` (origins, each leaving at its start time) and `to` (targets, each
    /// with a deadline) asked as [`Self::tt_within`] with limit `deadline − start`: per origin,
    /// in `from`'s order, the targets it reaches by their deadline with the time, ascending by
    /// target index. Exact like it; origins in parallel (rayon). The candidate scan asks every
    /// vehicle about every new request's origin in one call, so that a backend whose queries
    /// are not lookups can skip far pairs in bulk (the CCH does, by cells of the plane).
    fn tt_many_within(
        &self,
        from: &[(NodeId, Seconds)],
        to: &[(NodeId, Seconds)],
    ) -> Vec<Vec<(u32, Seconds)>> {
        from.par_iter()
            .map_init(
                || (Vec::new(), Vec::new()),
                |(limits, out), &(a, start)| {
                    limits.clear();
                    limits.extend(to.iter().map(|&(b, deadline)| (b, deadline - start)));
                    self.tt_from_within(a, limits, out);
                    reached(out.iter().enumerate().map(|(k, t)| (k as u32, *t)))
                },
            )
            .collect()
    }
}

/// The reached targets of one origin's answers, `(target index, time)`.
fn reached(answers: impl Iterator<Item = (u32, Option<Seconds>)>) -> Vec<(u32, Seconds)> {
    answers.filter_map(|(k, t)| t.map(|t| (k, t))).collect()
}

/// Default memory budget of an oracle, bytes (4 GB): the table is chosen by `auto` only when
/// it fits, and asking for a table that does not fit is an error rather than an OOM kill.
pub const DEFAULT_MEMORY_BUDGET: u64 = 4_000_000_000;

/// Bytes of an all-pairs table over `n` nodes (`4 n²`).
pub fn matrix_bytes(n: usize) -> u64 {
    4 * (n as u64) * (n as u64)
}

/// The backend `backend` stands for on a network of `n` nodes under `budget` bytes: `auto` is
/// the table up to [`MATRIX_MAX_NODES`] nodes when it fits the budget, the CCH otherwise.
/// Measured on this project's 2-core machines (docs/results.md): at 19,881 nodes the table
/// takes 10.6 s and 1.5 GB to build and its epochs are 1.36–1.47× faster than the CCH's
/// (2.2 s and ~120 MB with every label precomputed), so the table pays off only from about
/// 1,700 epochs (14 simulated hours) on; on smaller networks it builds in well under a second
/// and its epochs are 1.4–1.7× faster. Above 20,000 nodes its build time and memory grow as
/// `n²` and the CCH wins outright. An
/// explicit `matrix` that does not fit is [`NetworkError::OracleMemory`].
pub fn resolve(n: usize, backend: Backend, budget: u64) -> Result<Backend, NetworkError> {
    match backend {
        Backend::Auto => Ok(auto_backend(n, budget)),
        Backend::Matrix if matrix_bytes(n) > budget => Err(NetworkError::OracleMemory {
            nodes: n,
            needed_bytes: matrix_bytes(n),
            budget_bytes: budget,
        }),
        b => Ok(b),
    }
}

/// What `auto` picks for `n` nodes under `budget` bytes (see [`resolve`]).
fn auto_backend(n: usize, budget: u64) -> Backend {
    if n <= MATRIX_MAX_NODES && matrix_bytes(n) <= budget {
        Backend::Matrix
    } else {
        Backend::Cch
    }
}

/// [`build`] after [`resolve`]: the oracle `backend` stands for, within `budget` bytes.
pub fn build_within(
    net: Arc<RoadNetwork>,
    backend: Backend,
    budget: u64,
) -> Result<Arc<dyn TravelTimeOracle>, NetworkError> {
    let b = resolve(net.num_nodes(), backend, budget)?;
    Ok(build(net, b))
}

/// Which oracle to build.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// Table up to [`MATRIX_MAX_NODES`] nodes within the memory budget, CCH beyond.
    #[default]
    Auto,
    /// All-pairs table.
    Matrix,
    /// Contraction hierarchy (`fast_paths`), point queries.
    Ch,
    /// Customizable contraction hierarchy with elimination-tree labels (see [`CchOracle`]).
    Cch,
    /// Plain Dijkstra per query (slow; for checks).
    Dijkstra,
}

impl Backend {
    /// Every backend, in the order `--help` and errors list them.
    pub const ALL: [Backend; 5] = [
        Backend::Auto,
        Backend::Matrix,
        Backend::Cch,
        Backend::Ch,
        Backend::Dijkstra,
    ];
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Backend::Auto => "auto",
            Backend::Matrix => "matrix",
            Backend::Ch => "ch",
            Backend::Cch => "cch",
            Backend::Dijkstra => "dijkstra",
        })
    }
}

impl std::str::FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Backend::ALL
            .into_iter()
            .find(|b| b.to_string() == s)
            .ok_or_else(|| {
                let names: Vec<String> = Backend::ALL.iter().map(Backend::to_string).collect();
                format!("unknown oracle backend `{s}` ({})", names.join(", "))
            })
    }
}

/// Builds the oracle chosen by `backend` (using rayon's global pool where parallel); `auto`
/// follows [`resolve`]'s rule under [`DEFAULT_MEMORY_BUDGET`], and an explicit choice is
/// built as asked.
pub fn build(net: Arc<RoadNetwork>, backend: Backend) -> Arc<dyn TravelTimeOracle> {
    let backend = match backend {
        Backend::Auto => auto_backend(net.num_nodes(), DEFAULT_MEMORY_BUDGET),
        b => b,
    };
    match backend {
        Backend::Matrix => Arc::new(MatrixOracle::build(net)),
        Backend::Ch => Arc::new(ChOracle::build(net)),
        Backend::Cch => Arc::new(CchOracle::build(net)),
        _ => Arc::new(DijkstraOracle::new(net)),
    }
}

/// Total travel time along a node path, summing edge times (`None` if a step is not an edge).
pub fn path_time(net: &RoadNetwork, path: &[NodeId]) -> Option<Seconds> {
    path.windows(2).map(|w| net.edge_time(w[0], w[1])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_picks_the_table_only_when_small_and_within_budget() {
        let gb = 1_000_000_000;
        assert_eq!(
            resolve(4_091, Backend::Auto, 4 * gb).ok(),
            Some(Backend::Matrix)
        );
        assert_eq!(
            resolve(20_164, Backend::Auto, 4 * gb).ok(),
            Some(Backend::Cch)
        );
        assert_eq!(
            resolve(15_000, Backend::Auto, gb / 2).ok(),
            Some(Backend::Cch)
        );
        assert_eq!(
            resolve(20_164, Backend::Matrix, 4 * gb).ok(),
            Some(Backend::Matrix)
        );
        assert!(matches!(
            resolve(20_164, Backend::Matrix, gb),
            Err(NetworkError::OracleMemory { nodes: 20_164, .. })
        ));
        assert_eq!(resolve(10, Backend::Ch, 0).ok(), Some(Backend::Ch));
        assert_eq!(matrix_bytes(4_091), 66_945_124);
    }
}
