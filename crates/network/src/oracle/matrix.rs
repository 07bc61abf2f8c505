//! All-pairs travel-time table built by one Dijkstra per source, in parallel with rayon.
//! Paths are reconstructed from the table itself: from `u`, step to the first out-neighbour
//! `v` (CSR order) with `w(u,v) + tt(v,b) = tt(u,b)`. Edge times are positive (see
//! [`crate::clean`]), so every step gets strictly closer and reconstruction terminates.

use super::dijkstra::{Search, UNREACHED};
use super::TravelTimeOracle;
use crate::graph::RoadNetwork;
use crate::types::{NodeId, Seconds};
use rayon::prelude::*;
use std::sync::Arc;

/// Dense `n × n` table of shortest travel times in milliseconds (row = source).
pub struct MatrixOracle {
    net: Arc<RoadNetwork>,
    n: usize,
    table: Vec<u32>,
}

impl MatrixOracle {
    /// Builds the table (parallel over sources on the current rayon pool).
    pub fn build(net: Arc<RoadNetwork>) -> Self {
        let n = net.num_nodes();
        let mut table = vec![0u32; n * n];
        let csr = net.csr();
        table.par_chunks_mut(n.max(1)).enumerate().for_each_init(
            || Search::new(n),
            |search, (src, row)| search.one_to_all(csr, src as u32, row),
        );
        MatrixOracle { net, n, table }
    }

    /// The raw row of travel times (ms) from `a`.
    pub fn row(&self, a: NodeId) -> &[u32] {
        &self.table[a.idx() * self.n..(a.idx() + 1) * self.n]
    }

    #[inline]
    fn raw(&self, a: usize, b: usize) -> u32 {
        self.table[a * self.n + b]
    }
}

impl TravelTimeOracle for MatrixOracle {
    fn tt_from_within(&self, a: NodeId, to: &[(NodeId, Seconds)], out: &mut Vec<Option<Seconds>>) {
        let row = self.row(a);
        out.clear();
        out.extend(to.iter().map(|&(b, limit)| {
            let t = match row[b.idx()] {
                UNREACHED => Seconds::INFINITY,
                d => Seconds::from_millis(d as i64),
            };
            (t <= limit).then_some(t)
        }));
    }

    #[inline]
    fn tt(&self, a: NodeId, b: NodeId) -> Seconds {
        match self.raw(a.idx(), b.idx()) {
            UNREACHED => Seconds::INFINITY,
            d => Seconds::from_millis(d as i64),
        }
    }

    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        if self.raw(a.idx(), b.idx()) == UNREACHED {
            return Vec::new();
        }
        let (fo, head, w) = self.net.csr();
        let mut path = vec![a];
        let mut u = a.idx();
        let t = b.idx();
        while u != t {
            let target = self.raw(u, t);
            let next = (fo[u] as usize..fo[u + 1] as usize)
                .find(|&i| {
                    let r = self.raw(head[i] as usize, t);
                    r != UNREACHED && w[i] as u64 + r as u64 == target as u64
                })
                .map(|i| head[i] as usize);
            match next {
                Some(v) => {
                    u = v;
                    path.push(NodeId(v as u32));
                }
                // Unreachable with a consistent table; never loop.
                None => return Vec::new(),
            }
        }
        path
    }

    fn network(&self) -> &RoadNetwork {
        &self.net
    }
    fn backend(&self) -> &'static str {
        "matrix"
    }
    fn memory_bytes(&self) -> u64 {
        4 * self.table.len() as u64
    }
}
