//! Hand-written Dijkstra over the CSR arrays (binary heap of packed `u64` keys), used to
//! build the all-pairs table and as the reference oracle.

use super::TravelTimeOracle;
use crate::graph::RoadNetwork;
use crate::types::{NodeId, Seconds};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Arc;

/// "Unreachable" in a `u32` millisecond distance array.
pub const UNREACHED: u32 = u32::MAX;

/// Reusable search state (distance array and heap) for repeated one-to-all searches.
pub struct Search {
    dist: Vec<u32>,
    parent: Vec<u32>,
    heap: BinaryHeap<Reverse<u64>>,
}

impl Search {
    /// State for a network of `n` nodes.
    pub fn new(n: usize) -> Self {
        Search {
            dist: vec![UNREACHED; n],
            parent: vec![u32::MAX; n],
            heap: BinaryHeap::new(),
        }
    }

    /// One-to-all search from `src` over `(first_out, head, time_ms)`; the result is written
    /// into `out` (milliseconds, [`UNREACHED`] if unreachable).
    pub fn one_to_all(&mut self, csr: (&[u32], &[u32], &[u32]), src: u32, out: &mut [u32]) {
        let (fo, head, w) = csr;
        out.fill(UNREACHED);
        out[src as usize] = 0;
        self.heap.clear();
        self.heap.push(Reverse((src as u64) & 0xffff_ffff));
        while let Some(Reverse(key)) = self.heap.pop() {
            let d = (key >> 32) as u32;
            let u = (key & 0xffff_ffff) as usize;
            if d > out[u] {
                continue;
            }
            let (a, b) = (fo[u] as usize, fo[u + 1] as usize);
            for i in a..b {
                let v = head[i] as usize;
                let nd = d.saturating_add(w[i]);
                if nd < out[v] {
                    out[v] = nd;
                    self.heap.push(Reverse(((nd as u64) << 32) | v as u64));
                }
            }
        }
    }

    /// Point-to-point search with parent pointers; returns `(time_ms, path)`.
    /// Ties are broken by CSR order, so the path is deterministic.
    pub fn point_to_point(&mut self, net: &RoadNetwork, s: u32, t: u32) -> Option<(u32, Vec<u32>)> {
        let (fo, head, w) = net.csr();
        self.dist.fill(UNREACHED);
        self.parent.fill(u32::MAX);
        self.dist[s as usize] = 0;
        self.heap.clear();
        self.heap.push(Reverse(s as u64));
        while let Some(Reverse(key)) = self.heap.pop() {
            let d = (key >> 32) as u32;
            let u = (key & 0xffff_ffff) as u32;
            if d > self.dist[u as usize] {
                continue;
            }
            if u == t {
                break;
            }
            for i in fo[u as usize] as usize..fo[u as usize + 1] as usize {
                let v = head[i] as usize;
                let nd = d.saturating_add(w[i]);
                if nd < self.dist[v] {
                    self.dist[v] = nd;
                    self.parent[v] = u;
                    self.heap.push(Reverse(((nd as u64) << 32) | v as u64));
                }
            }
        }
        let d = self.dist[t as usize];
        if d == UNREACHED {
            return None;
        }
        let mut path = vec![t];
        let mut cur = t;
        while cur != s {
            cur = self.parent[cur as usize];
            path.push(cur);
        }
        path.reverse();
        Some((d, path))
    }
}

/// An oracle with no preprocessing: every query runs Dijkstra. For tests and tiny networks.
pub struct DijkstraOracle {
    net: Arc<RoadNetwork>,
}

impl DijkstraOracle {
    /// Wraps a network.
    pub fn new(net: Arc<RoadNetwork>) -> Self {
        DijkstraOracle { net }
    }
}

impl TravelTimeOracle for DijkstraOracle {
    fn tt(&self, a: NodeId, b: NodeId) -> Seconds {
        let mut s = Search::new(self.net.num_nodes());
        match s.point_to_point(&self.net, a.0, b.0) {
            Some((d, _)) => Seconds::from_millis(d as i64),
            None => Seconds::INFINITY,
        }
    }
    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        let mut s = Search::new(self.net.num_nodes());
        s.point_to_point(&self.net, a.0, b.0)
            .map(|(_, p)| p.into_iter().map(NodeId).collect())
            .unwrap_or_default()
    }
    fn network(&self) -> &RoadNetwork {
        &self.net
    }
    fn backend(&self) -> &'static str {
        "dijkstra"
    }
    fn memory_bytes(&self) -> u64 {
        0
    }
}
