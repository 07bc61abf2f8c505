//! The road network: a directed graph in compressed sparse row (CSR) arrays.
//!
//! Edge travel times are stored as integer milliseconds (`u32`), see [`crate::Seconds`].
//! Forward and reverse adjacency are both kept: forward for shortest paths, reverse for
//! backward searches and connectivity.

use crate::types::{LatLon, NodeId, Seconds};

/// A directed road network in CSR form. Built only by [`crate::clean::build`], so every
/// instance is strongly connected, has no self-loops, no parallel edges, and only
/// positive edge times.
#[derive(Clone, Debug)]
pub struct RoadNetwork {
    pub(crate) name: String,
    pub(crate) coords: Vec<LatLon>,
    pub(crate) ext_ids: Vec<i64>,
    pub(crate) first_out: Vec<u32>,
    pub(crate) head: Vec<u32>,
    pub(crate) time_ms: Vec<u32>,
    pub(crate) length_m: Option<Vec<f32>>,
    pub(crate) first_in: Vec<u32>,
    pub(crate) tail: Vec<u32>,
    pub(crate) in_time_ms: Vec<u32>,
    /// (external id, dense index), sorted by external id.
    pub(crate) by_ext: Vec<(i64, u32)>,
}

/// One directed edge as seen from its tail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// Head node.
    pub to: NodeId,
    /// Travel time.
    pub time: Seconds,
}

impl RoadNetwork {
    /// Human-readable source (path or spec).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of nodes.
    pub fn num_nodes(&self) -> usize {
        self.coords.len()
    }
    /// Number of directed edges.
    pub fn num_edges(&self) -> usize {
        self.head.len()
    }
    /// Coordinate of a node.
    pub fn coord(&self, n: NodeId) -> LatLon {
        self.coords[n.idx()]
    }
    /// All coordinates, indexed by node.
    pub fn coords(&self) -> &[LatLon] {
        &self.coords
    }
    /// The id the input used for this node.
    pub fn external_id(&self, n: NodeId) -> i64 {
        self.ext_ids[n.idx()]
    }
    /// The dense node for an input id, if it survived cleaning.
    pub fn node_by_external(&self, ext: i64) -> Option<NodeId> {
        self.by_ext
            .binary_search_by_key(&ext, |&(e, _)| e)
            .ok()
            .map(|i| NodeId(self.by_ext[i].1))
    }
    /// Iterator over all node ids.
    pub fn nodes(&self) -> impl ExactSizeIterator<Item = NodeId> {
        (0..self.num_nodes() as u32).map(NodeId)
    }
    /// Outgoing edges of `n`.
    #[inline]
    pub fn out_edges(&self, n: NodeId) -> impl ExactSizeIterator<Item = Edge> + '_ {
        let (a, b) = (
            self.first_out[n.idx()] as usize,
            self.first_out[n.idx() + 1] as usize,
        );
        self.head[a..b]
            .iter()
            .zip(&self.time_ms[a..b])
            .map(|(&h, &t)| Edge {
                to: NodeId(h),
                time: Seconds::from_millis(t as i64),
            })
    }
    /// Incoming edges of `n`; `to` holds the *tail* of each edge.
    #[inline]
    pub fn in_edges(&self, n: NodeId) -> impl ExactSizeIterator<Item = Edge> + '_ {
        let (a, b) = (
            self.first_in[n.idx()] as usize,
            self.first_in[n.idx() + 1] as usize,
        );
        self.tail[a..b]
            .iter()
            .zip(&self.in_time_ms[a..b])
            .map(|(&t, &w)| Edge {
                to: NodeId(t),
                time: Seconds::from_millis(w as i64),
            })
    }
    /// The travel time of edge `a → b`, if that edge exists.
    pub fn edge_time(&self, a: NodeId, b: NodeId) -> Option<Seconds> {
        self.out_edges(a).find(|e| e.to == b).map(|e| e.time)
    }
    /// Length in metres of edge `a → b`: the input's length when it gave one, else the
    /// great-circle distance between the end points.
    pub fn edge_length_m(&self, a: NodeId, b: NodeId) -> Option<f64> {
        let (s, e) = (
            self.first_out[a.idx()] as usize,
            self.first_out[a.idx() + 1] as usize,
        );
        let i = (s..e).find(|&i| self.head[i] == b.0)?;
        Some(match &self.length_m {
            Some(l) => l[i] as f64,
            None => self.coord(a).haversine_m(self.coord(b)),
        })
    }
    /// Whether the input supplied edge lengths (otherwise they are great-circle estimates).
    pub fn has_lengths(&self) -> bool {
        self.length_m.is_some()
    }
    /// Raw CSR view for hand-written hot loops: `(first_out, head, time_ms)`.
    #[inline]
    pub fn csr(&self) -> (&[u32], &[u32], &[u32]) {
        (&self.first_out, &self.head, &self.time_ms)
    }
    /// Raw reverse CSR view: `(first_in, tail, time_ms)`.
    #[inline]
    pub fn reverse_csr(&self) -> (&[u32], &[u32], &[u32]) {
        (&self.first_in, &self.tail, &self.in_time_ms)
    }
    /// Edge travel times in ms, in CSR order (the order of [`RoadNetwork::edges`]).
    pub fn edge_times_ms(&self) -> &[u32] {
        &self.time_ms
    }
    /// Whether `other` has the same nodes (external ids) and the same edges in the same CSR
    /// order, whatever their times: the condition for two networks to be hours of one profile.
    pub fn same_topology(&self, other: &RoadNetwork) -> bool {
        self.ext_ids == other.ext_ids
            && self.first_out == other.first_out
            && self.head == other.head
    }
    /// This network with other edge times (ms, CSR order, each ≥ 1), as used for the hours of
    /// a time-of-day profile; `None` if the count differs or a time is 0.
    pub fn with_edge_times(&self, time_ms: Vec<u32>) -> Option<RoadNetwork> {
        if time_ms.len() != self.time_ms.len() || time_ms.contains(&0) {
            return None;
        }
        let mut in_time_ms = vec![0u32; self.in_time_ms.len()];
        for a in 0..self.num_nodes() {
            let out = self.first_out[a] as usize..self.first_out[a + 1] as usize;
            for (&b, &t) in self.head[out.clone()].iter().zip(&time_ms[out]) {
                let b = b as usize;
                let (s, e) = (self.first_in[b] as usize, self.first_in[b + 1] as usize);
                let j = (s..e).find(|&j| self.tail[j] == a as u32)?;
                in_time_ms[j] = t;
            }
        }
        Some(RoadNetwork {
            time_ms,
            in_time_ms,
            ..self.clone()
        })
    }
    /// Every edge as `(from, to, time, length_m)`, in CSR order.
    pub fn edges(&self) -> impl Iterator<Item = (NodeId, NodeId, Seconds, f64)> + '_ {
        self.nodes().flat_map(move |a| {
            self.out_edges(a).map(move |e| {
                let len = self.edge_length_m(a, e.to).unwrap_or(f64::NAN);
                (a, e.to, e.time, len)
            })
        })
    }
}
