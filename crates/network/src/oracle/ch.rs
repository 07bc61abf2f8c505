//! Contraction-hierarchy oracle (the `fast_paths` crate) for networks too large for a table.
//! Query calculators are pooled so that queries from many threads do not contend.

use super::bound::ChordBound;
use super::TravelTimeOracle;
use crate::graph::RoadNetwork;
use crate::types::{NodeId, Seconds};
use fast_paths::{FastGraph, InputGraph, PathCalculator};
use std::sync::{Arc, Mutex};

/// A contraction hierarchy over the network's millisecond edge times.
pub struct ChOracle {
    net: Arc<RoadNetwork>,
    bound: ChordBound,
    graph: FastGraph,
    pool: Mutex<Vec<PathCalculator>>,
}

impl ChOracle {
    /// Prepares the hierarchy (single-threaded; seconds for city-size networks).
    pub fn build(net: Arc<RoadNetwork>) -> Self {
        let mut input = InputGraph::new();
        for (a, b, t, _) in net.edges() {
            input.add_edge(a.idx(), b.idx(), t.millis() as usize);
        }
        input.freeze();
        let graph = fast_paths::prepare(&input);
        ChOracle {
            bound: ChordBound::new(&net),
            net,
            graph,
            pool: Mutex::new(Vec::new()),
        }
    }

    fn with_calc<R>(&self, f: impl FnOnce(&mut PathCalculator, &FastGraph) -> R) -> R {
        let calc = self.pool.lock().ok().and_then(|mut p| p.pop());
        let mut calc = calc.unwrap_or_else(|| fast_paths::create_calculator(&self.graph));
        let r = f(&mut calc, &self.graph);
        if let Ok(mut p) = self.pool.lock() {
            p.push(calc);
        }
        r
    }
}

impl TravelTimeOracle for ChOracle {
    fn tt(&self, a: NodeId, b: NodeId) -> Seconds {
        if a == b {
            return Seconds::ZERO;
        }
        self.with_calc(|c, g| c.calc_path(g, a.idx(), b.idx()))
            .map_or(Seconds::INFINITY, |p| {
                Seconds::from_millis(p.get_weight() as i64)
            })
    }
    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        if a == b {
            return vec![a];
        }
        self.with_calc(|c, g| c.calc_path(g, a.idx(), b.idx()))
            .map(|p| p.get_nodes().iter().map(|&n| NodeId(n as u32)).collect())
            .unwrap_or_default()
    }
    fn network(&self) -> &RoadNetwork {
        &self.net
    }
    fn backend(&self) -> &'static str {
        "ch"
    }
    fn tt_within(&self, a: NodeId, b: NodeId, limit: Seconds) -> Option<Seconds> {
        self.bound.tt_within(a, b, limit, || self.tt(a, b))
    }
    fn memory_bytes(&self) -> u64 {
        // fast_paths keeps ranks and two first-edge arrays (8 bytes per node each) and
        // 40-byte edges (base, adjacent, weight, two replaced-edge ids) both ways.
        let g = &self.graph;
        (24 * g.get_num_nodes() + 40 * (g.get_num_out_edges() + g.get_num_in_edges())) as u64
    }
}
