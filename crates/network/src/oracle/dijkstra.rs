//! Hand-written Dijkstra over the CSR arrays (binary heap of packed `u64` keys), used to
//! build the all-pairs table and as the reference oracle.

use super::TravelTimeOracle;
use crate::graph::RoadNetwork;
use crate::types::{NodeId, Seconds};
use std::cell::RefCell;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Arc;
use thread_local::ThreadLocal;

/// "Unreachable" in a `u32` millisecond distance array.
pub const UNREACHED: u32 = u32::MAX;

/// Reusable search state (distance and parent arrays, heap) for repeated searches. A
/// point-to-point search resets only the nodes it reached.
pub struct Search {
    dist: Vec<u32>,
    parent: Vec<u32>,
    touched: Vec<u32>,
    heap: BinaryHeap<Reverse<u64>>,
}

impl Search {
    /// State for a network of `n` nodes.
    pub fn new(n: usize) -> Self {
        Search {
            dist: vec![UNREACHED; n],
            parent: vec![u32::MAX; n],
            touched: Vec::new(),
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
        let d = self.within(net, s, t, u32::MAX)?;
        let mut path = vec![t];
        let mut cur = t;
        while cur != s {
            cur = self.parent[cur as usize];
            path.push(cur);
        }
        path.reverse();
        Some((d, path))
    }

    /// Settles every node within `limit_ms` of `s` (no target); their times are then read
    /// with [`Search::reached`].
    pub fn ball(&mut self, net: &RoadNetwork, s: u32, limit_ms: u32) {
        self.within(net, s, u32::MAX, limit_ms);
    }

    /// After [`Search::ball`] with limit `L`: the time to `v` in ms if it is at most `L`.
    pub fn reached(&self, v: u32, limit_ms: u32) -> Option<u32> {
        let d = self.dist[v as usize];
        (d != UNREACHED && d <= limit_ms).then_some(d)
    }

    /// The time from `s` to `t` in ms if it is at most `limit_ms`: Dijkstra until `t` is
    /// settled or every node left in the heap is farther than the limit. Leaves `parent` set
    /// along the way to `t`; the next search resets the nodes this one touched.
    pub fn within(&mut self, net: &RoadNetwork, s: u32, t: u32, limit_ms: u32) -> Option<u32> {
        for x in self.touched.drain(..) {
            self.dist[x as usize] = UNREACHED;
            self.parent[x as usize] = u32::MAX;
        }
        let (fo, head, w) = net.csr();
        self.dist[s as usize] = 0;
        self.touched.push(s);
        self.heap.clear();
        self.heap.push(Reverse(s as u64));
        while let Some(Reverse(key)) = self.heap.pop() {
            let d = (key >> 32) as u32;
            let u = (key & 0xffff_ffff) as u32;
            if d > limit_ms {
                break;
            }
            if d > self.dist[u as usize] {
                continue;
            }
            if u == t {
                return Some(d);
            }
            for i in fo[u as usize] as usize..fo[u as usize + 1] as usize {
                let v = head[i] as usize;
                let nd = d.saturating_add(w[i]);
                if nd < self.dist[v] {
                    if self.dist[v] == UNREACHED {
                        self.touched.push(v as u32);
                    }
                    self.dist[v] = nd;
                    self.parent[v] = u;
                    self.heap.push(Reverse(((nd as u64) << 32) | v as u64));
                }
            }
        }
        None
    }
}

/// A bounded query's limit in ms: `None` (nothing admitted) if negative, `u32::MAX`
/// (everything reachable) from there on.
fn limit_ms(limit: Seconds) -> Option<u32> {
    (limit >= Seconds::ZERO).then(|| u32::try_from(limit.millis()).unwrap_or(u32::MAX))
}

/// An oracle with no preprocessing: every query runs Dijkstra (each thread reuses its own
/// search state; a bounded query stops at its limit). The reference for the other backends,
/// and usable on small networks.
pub struct DijkstraOracle {
    net: Arc<RoadNetwork>,
    searches: ThreadLocal<RefCell<Search>>,
}

impl DijkstraOracle {
    /// Wraps a network.
    pub fn new(net: Arc<RoadNetwork>) -> Self {
        DijkstraOracle {
            net,
            searches: ThreadLocal::new(),
        }
    }

    /// Runs `f` with this thread's search state.
    fn with_search<R>(&self, f: impl FnOnce(&mut Search) -> R) -> R {
        let cell = self
            .searches
            .get_or(|| RefCell::new(Search::new(self.net.num_nodes())));
        f(&mut cell.borrow_mut())
    }
}

impl TravelTimeOracle for DijkstraOracle {
    fn tt(&self, a: NodeId, b: NodeId) -> Seconds {
        match self.with_search(|s| s.within(&self.net, a.0, b.0, u32::MAX)) {
            Some(d) => Seconds::from_millis(d as i64),
            None => Seconds::INFINITY,
        }
    }
    fn tt_within(&self, a: NodeId, b: NodeId, limit: Seconds) -> Option<Seconds> {
        let limit_ms = limit_ms(limit)?;
        self.with_search(|s| s.within(&self.net, a.0, b.0, limit_ms))
            .map(|d| Seconds::from_millis(d as i64))
    }
    /// One search from `a`, bounded by the largest limit, answers every target.
    fn tt_from_within(&self, a: NodeId, to: &[(NodeId, Seconds)], out: &mut Vec<Option<Seconds>>) {
        out.clear();
        let Some(widest) = to.iter().filter_map(|&(_, l)| limit_ms(l)).max() else {
            out.extend(to.iter().map(|_| None));
            return;
        };
        self.with_search(|s| {
            s.ball(&self.net, a.0, widest);
            out.extend(to.iter().map(|&(b, limit)| {
                limit_ms(limit)
                    .and_then(|l| s.reached(b.0, l))
                    .map(|d| Seconds::from_millis(d as i64))
            }));
        });
    }
    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        self.with_search(|s| s.point_to_point(&self.net, a.0, b.0))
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
