//! Customizable contraction hierarchy with elimination-tree labels: the backend for networks
//! too large for a table.
//!
//! **Structure** (the `cch` crate, a Rust port of RoutingKit validated bit-for-bit against
//! it): a nested-dissection order from the node coordinates (inertial flow), the chordal
//! supergraph it induces, and one customization of the millisecond edge times. Nested
//! dissection is what makes this work on grids, where greedy contraction (`fast_paths`) has
//! search spaces of thousands of nodes.
//!
//! **Queries.** In a CCH the upward search space of a node is exactly its chain of ancestors
//! in the elimination tree, and the chain of any two nodes agree from the root down to their
//! lowest common ancestor. So each node `v` gets a *label*: its ancestors indexed by depth
//! (root first), with the upward distance from `v` to each (`fwd`) and from each down to `v`
//! (`bwd`), found by one sweep up the chain relaxing upward arcs — no heap, no `n`-sized
//! scratch. Then
//!
//! ```text
//! tt(s, t) = min over depths k ≤ depth(lca(s, t)) of fwd_s[k] + bwd_t[k]
//! ```
//!
//! a branch-free scan over two aligned arrays (the LCA's depth is a binary search on the
//! ancestor arrays). This is exact: a shortest path has an up-down form in the hierarchy whose
//! top is a common ancestor of both ends. Labels depend only on their node, so they are kept
//! in a cache shared by all threads (sharded by node, bounded in bytes; a full shard is
//! cleared), which changes only speed, never an answer. An epoch touches a few thousand
//! nodes — vehicles' positions and stops, the pool's origins and destinations — so its cost
//! follows its work, not `n²`.
//!
//! **Paths** come from the same sweeps with predecessors: the up-down chain of hierarchy arcs
//! is unpacked recursively, each arc into the original edge of equal weight or the lower
//! triangle whose two arcs sum to it (the crate's customization takes the minimum over exactly
//! these), so a path is a real edge sequence whose time equals the query.

use super::bound::ChordBound;
use super::TravelTimeOracle;
use crate::graph::RoadNetwork;
use crate::types::{NodeId, Seconds};
use cch::{Cch, Metric, INF_WEIGHT};
use std::collections::HashMap;
use std::sync::{Arc, RwLock};

/// `elimination_tree_parent` of a root.
const NO_PARENT: u32 = u32::MAX;

/// Number of label-cache shards (a power of two).
const SHARDS: usize = 64;

/// Default bytes of cached labels (all shards together).
pub const DEFAULT_LABEL_CACHE_BYTES: usize = 512 << 20;

/// One node's elimination-tree label, indexed by depth (root at 0, the node itself last).
struct Label {
    /// Ancestor (CCH rank) at each depth.
    anc: Vec<u32>,
    /// Upward distance from the node to the ancestor, ms ([`INF_WEIGHT`] if none).
    fwd: Vec<u32>,
    /// Upward distance in the reverse graph: from the ancestor down to the node, ms.
    bwd: Vec<u32>,
}

impl Label {
    fn bytes(&self) -> usize {
        12 * self.anc.len() + std::mem::size_of::<Label>()
    }
}

#[derive(Default)]
struct Shard {
    map: HashMap<u32, Arc<Label>>,
    bytes: usize,
}

/// The hierarchy, its customized metric and the label cache.
pub struct CchOracle {
    net: Arc<RoadNetwork>,
    bound: ChordBound,
    cch: Cch,
    metric: Metric,
    /// Depth of each rank in the elimination tree (roots at 0).
    depth: Vec<u32>,
    /// Node of each rank (inverse of `cch.rank`).
    node_of: Vec<u32>,
    shards: Vec<RwLock<Shard>>,
    shard_budget: usize,
}

/// Which way an upward hierarchy arc `(lo, hi)` is travelled.
#[derive(Clone, Copy)]
enum Dir {
    /// `lo → hi`, weight `forward[arc]`.
    Up,
    /// `hi → lo`, weight `backward[arc]`.
    Down,
}

impl CchOracle {
    /// Orders, contracts and customizes (the order and contraction single-threaded, the
    /// customization on rayon's pool).
    pub fn build(net: Arc<RoadNetwork>) -> Self {
        Self::build_with_cache(net, DEFAULT_LABEL_CACHE_BYTES)
    }

    /// [`CchOracle::build`] with a label cache of at most `cache_bytes` (0 keeps none).
    pub fn build_with_cache(net: Arc<RoadNetwork>, cache_bytes: usize) -> Self {
        let n = net.num_nodes();
        let (first_out, head, time_ms) = net.csr();
        let tail: Vec<u32> = (0..n as u32)
            .flat_map(|u| {
                let deg = first_out[u as usize + 1] - first_out[u as usize];
                std::iter::repeat_n(u, deg as usize)
            })
            .collect();
        let lat: Vec<f32> = net.coords().iter().map(|c| c.lat as f32).collect();
        let lon: Vec<f32> = net.coords().iter().map(|c| c.lon as f32).collect();
        let order = cch::inertial_order(n as u32, &tail, head, &lat, &lon);
        let graph = cch::graph::Graph {
            first_out: first_out.to_vec(),
            head: head.to_vec(),
            weight: time_ms.to_vec(),
        };
        let cch = Cch::build(&graph, &order);
        let metric = cch.customize(&graph.weight);
        let view = cch.view();
        let mut depth = vec![0u32; n];
        for x in (0..n).rev() {
            let p = view.elimination_tree_parent[x];
            if p != NO_PARENT {
                depth[x] = depth[p as usize] + 1;
            }
        }
        let mut node_of = vec![0u32; n];
        for (v, &r) in view.rank.iter().enumerate() {
            node_of[r as usize] = v as u32;
        }
        CchOracle {
            bound: ChordBound::new(&net),
            net,
            cch,
            metric,
            depth,
            node_of,
            shards: (0..SHARDS).map(|_| RwLock::new(Shard::default())).collect(),
            shard_budget: cache_bytes / SHARDS,
        }
    }

    /// Depth of the elimination tree (longest ancestor chain), for reports.
    pub fn tree_depth(&self) -> usize {
        self.depth.iter().max().map_or(0, |&d| d as usize + 1)
    }

    /// Arcs of the chordal supergraph, for reports.
    pub fn arc_count(&self) -> usize {
        self.cch.cch_arc_count()
    }

    fn rank(&self, v: NodeId) -> u32 {
        self.cch.view().rank[v.idx()]
    }

    /// The ancestor chain of rank `r`, root first.
    fn chain(&self, r: u32) -> Vec<u32> {
        let view = self.cch.view();
        let len = self.depth[r as usize] as usize + 1;
        let mut anc = vec![0u32; len];
        let mut x = r;
        for k in (0..len).rev() {
            anc[k] = x;
            x = view.elimination_tree_parent[x as usize];
        }
        anc
    }

    /// Upward distances from the bottom of `anc` to every ancestor along `weights`
    /// (`forward` for the label's `fwd`, `backward` for `bwd`), with, when `pred` is given,
    /// the depth and arc each was reached from.
    fn sweep(
        &self,
        anc: &[u32],
        weights: &[u32],
        mut pred: Option<&mut Vec<(usize, usize)>>,
    ) -> Vec<u32> {
        let view = self.cch.view();
        let mut dist = vec![INF_WEIGHT; anc.len()];
        if let Some(p) = pred.as_deref_mut() {
            *p = vec![(usize::MAX, usize::MAX); anc.len()];
        }
        let Some(last) = dist.last_mut() else {
            return dist;
        };
        *last = 0;
        for k in (0..anc.len()).rev() {
            let dx = dist[k];
            if dx >= INF_WEIGHT {
                continue;
            }
            let x = anc[k] as usize;
            let (from, to) = (view.up_first_out[x] as usize, view.up_first_out[x + 1] as usize);
            for a in from..to {
                let y = view.up_head[a] as usize;
                let d = self.depth[y] as usize;
                let cand = dx.saturating_add(weights[a]);
                if cand < dist[d] {
                    dist[d] = cand;
                    if let Some(p) = pred.as_deref_mut() {
                        p[d] = (k, a);
                    }
                }
            }
        }
        dist
    }

    fn label(&self, r: u32) -> Label {
        let anc = self.chain(r);
        Label {
            fwd: self.sweep(&anc, &self.metric.forward, None),
            bwd: self.sweep(&anc, &self.metric.backward, None),
            anc,
        }
    }

    fn shard(&self, r: u32) -> &RwLock<Shard> {
        &self.shards[r as usize % SHARDS]
    }

    /// The label of rank `r`, from the cache or computed (and cached if there is room; a
    /// full shard is cleared first). No lock is held while computing or after returning.
    fn label_of(&self, r: u32) -> Arc<Label> {
        if let Some(l) = self.shard(r).read().ok().and_then(|s| s.map.get(&r).cloned()) {
            return l;
        }
        let label = Arc::new(self.label(r));
        if self.shard_budget > 0 {
            if let Ok(mut s) = self.shard(r).write() {
                if s.bytes + label.bytes() > self.shard_budget {
                    s.map.clear();
                    s.bytes = 0;
                }
                if s.map.insert(r, label.clone()).is_none() {
                    s.bytes += label.bytes();
                }
            }
        }
        label
    }

    /// Number of depths shared by the chains `a` and `b` (both root first).
    fn common_depths(a: &[u32], b: &[u32]) -> usize {
        let (mut lo, mut hi) = (0, a.len().min(b.len()));
        // Invariant: a[..lo] == b[..lo]; a[hi] != b[hi] or hi is the shorter length.
        while lo < hi {
            let mid = (lo + hi) / 2;
            if a[mid] == b[mid] {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Shortest time between ranks, ms ([`INF_WEIGHT`] or more if unreachable).
    fn raw(&self, rs: u32, rt: u32) -> u32 {
        let (ls, lt) = (self.label_of(rs), self.label_of(rt));
        let m = Self::common_depths(&ls.anc, &lt.anc);
        // INF_WEIGHT = 2³¹ − 1, so two of them still fit in a u32.
        ls.fwd[..m]
            .iter()
            .zip(&lt.bwd[..m])
            .map(|(a, b)| a + b)
            .min()
            .unwrap_or(u32::MAX)
    }

    /// Appends the nodes after `lo`/`hi` along hierarchy arc `arc = (lo, hi)` travelled
    /// `dir`, unpacked into original edges.
    fn unpack(&self, lo: u32, hi: u32, arc: usize, dir: Dir, out: &mut Vec<NodeId>) {
        let view = self.cch.view();
        let (f, b) = (&self.metric.forward, &self.metric.backward);
        let (from, to, w) = match dir {
            Dir::Up => (lo, hi, f[arc]),
            Dir::Down => (hi, lo, b[arc]),
        };
        let (nf, nt) = (
            NodeId(self.node_of[from as usize]),
            NodeId(self.node_of[to as usize]),
        );
        if self.net.edge_time(nf, nt).map(|t| t.millis()) == Some(i64::from(w)) {
            out.push(nt);
            return;
        }
        // A lower triangle (m, lo, hi) with m below both whose two arcs sum to w.
        for d in view.down_first_out[lo as usize] as usize..view.down_first_out[lo as usize + 1] as usize
        {
            let m = view.down_head[d];
            let a_lo = view.down_to_up[d] as usize; // arc (m, lo)
            let (mf, mt) = (
                view.up_first_out[m as usize] as usize,
                view.up_first_out[m as usize + 1] as usize,
            );
            let Some(a_hi) = (mf..mt).find(|&a| view.up_head[a] == hi) else {
                continue;
            };
            match dir {
                // lo → m → hi
                Dir::Up if b[a_lo].saturating_add(f[a_hi]) == w => {
                    self.unpack(m, lo, a_lo, Dir::Down, out);
                    self.unpack(m, hi, a_hi, Dir::Up, out);
                    return;
                }
                // hi → m → lo
                Dir::Down if b[a_hi].saturating_add(f[a_lo]) == w => {
                    self.unpack(m, hi, a_hi, Dir::Down, out);
                    self.unpack(m, lo, a_lo, Dir::Up, out);
                    return;
                }
                _ => {}
            }
        }
        unreachable!("hierarchy arc ({lo}, {hi}) has neither an edge nor a triangle of its weight");
    }
}

impl TravelTimeOracle for CchOracle {
    fn tt(&self, a: NodeId, b: NodeId) -> Seconds {
        if a == b {
            return Seconds::ZERO;
        }
        let d = self.raw(self.rank(a), self.rank(b));
        if d >= INF_WEIGHT {
            Seconds::INFINITY
        } else {
            Seconds::from_millis(i64::from(d))
        }
    }

    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        if a == b {
            return vec![a];
        }
        let (rs, rt) = (self.rank(a), self.rank(b));
        let (sa, ta) = (self.chain(rs), self.chain(rt));
        let (mut sp, mut tp) = (Vec::new(), Vec::new());
        let fwd = self.sweep(&sa, &self.metric.forward, Some(&mut sp));
        let bwd = self.sweep(&ta, &self.metric.backward, Some(&mut tp));
        let m = Self::common_depths(&sa, &ta);
        let Some((top, best)) = (0..m).map(|k| (k, fwd[k].saturating_add(bwd[k]))).min_by_key(|&(_, d)| d)
        else {
            return Vec::new();
        };
        if best >= INF_WEIGHT {
            return Vec::new();
        }
        // Arcs from the source up to the top (collected top first), then from the top down
        // to the target; `pred[k]` is the depth below `k` and the arc it was reached by.
        let mut up = Vec::new();
        let mut k = top;
        while k + 1 < sa.len() {
            let (j, arc) = sp[k];
            up.push((j, k, arc));
            k = j;
        }
        let mut out = vec![a];
        for &(j, k, arc) in up.iter().rev() {
            self.unpack(sa[j], sa[k], arc, Dir::Up, &mut out);
        }
        let mut k = top;
        while k + 1 < ta.len() {
            let (j, arc) = tp[k];
            self.unpack(ta[j], ta[k], arc, Dir::Down, &mut out);
            k = j;
        }
        out
    }

    fn network(&self) -> &RoadNetwork {
        &self.net
    }

    fn backend(&self) -> &'static str {
        "cch"
    }

    fn tt_within(&self, a: NodeId, b: NodeId, limit: Seconds) -> Option<Seconds> {
        if self.bound.lower(a, b) > limit {
            return None;
        }
        let t = self.tt(a, b);
        (t <= limit).then_some(t)
    }

    fn memory_bytes(&self) -> u64 {
        let v = self.cch.view();
        let structure = 4 * (v.rank.len() * 3 + v.up_first_out.len() * 2)
            + 4 * (v.up_head.len() + v.down_head.len() + v.down_to_up.len());
        let metric = 4 * (self.metric.forward.len() + self.metric.backward.len());
        let own = 4 * (self.depth.len() + self.node_of.len());
        let labels: usize = self
            .shards
            .iter()
            .filter_map(|s| s.read().ok().map(|s| s.bytes))
            .sum();
        (structure + metric + own + labels) as u64
    }
}
