//! All-pairs travel-time table built by one Dijkstra per source, in parallel with rayon.
//! Paths are reconstructed from the table itself: from `u`, step to the first out-neighbour
//! `v` (CSR order) with `w(u,v) + tt(v,b) = tt(u,b)`. Edge times are positive (see
//! [`crate::clean`]), so every step gets strictly closer and reconstruction terminates.
//!
//! **Layout.** Rows and columns are in the Z-order of the nodes' coordinates, not in node
//! order, so that nodes near each other sit near each other in a row. The dispatcher asks the
//! times among a trip's stops, which are close to one another: in this order they share cache
//! lines (16 entries each) far more often than in the input's numbering, where a table this
//! size (67 MB for Manhattan) costs a cache miss per lookup. The node → position map is 4
//! bytes a node and stays in cache. The layout changes no answer.
//!
//! **Bulk scans.** [`TravelTimeOracle::tt_many_within`] (the candidate scan: every vehicle
//! against the pool's origins, and the request–request reach) sorts the targets by column
//! once and walks each origin's row front to back, instead of at the targets' scattered
//! columns with a position lookup each. Same answers (the oracle cross-check compares them
//! pair by pair); paired whole runs (medians) took 0.924 of the wall time on
//! 08:00–08:20 of the paper grid's `original` 3,000 × 10 Ω 300 cell (six pairs) and 0.938 on
//! the full day's 17:30–18:00 (five pairs), with the same `requests.csv`.

use super::dijkstra::{Search, UNREACHED};
use super::TravelTimeOracle;
use crate::graph::RoadNetwork;
use crate::types::{LatLon, NodeId, Seconds};
use rayon::prelude::*;
use std::sync::Arc;

/// Dense `n × n` table of shortest travel times in milliseconds (row = source), rows and
/// columns in the Z-order of the nodes (see the module docs).
pub struct MatrixOracle {
    net: Arc<RoadNetwork>,
    n: usize,
    /// Each node's row and column in `table`.
    pos: Vec<u32>,
    table: Vec<u32>,
}

/// The nodes in the Z-order (Morton order) of their coordinates, ties by id: each coordinate
/// scaled to 16 bits over the bounding box and their bits interleaved.
fn z_order(coords: &[LatLon]) -> Vec<u32> {
    let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
    for c in coords
        .iter()
        .filter(|c| c.lat.is_finite() && c.lon.is_finite())
    {
        lo = (lo.0.min(c.lon), lo.1.min(c.lat));
        hi = (hi.0.max(c.lon), hi.1.max(c.lat));
    }
    let scale = |v: f64, lo: f64, hi: f64| -> u32 {
        if !(v.is_finite() && hi > lo) {
            return 0;
        }
        (((v - lo) / (hi - lo)) * 65535.0)
            .round()
            .clamp(0.0, 65535.0) as u32
    };
    let spread = |mut x: u32| -> u32 {
        x &= 0xffff;
        x = (x | (x << 8)) & 0x00ff_00ff;
        x = (x | (x << 4)) & 0x0f0f_0f0f;
        x = (x | (x << 2)) & 0x3333_3333;
        (x | (x << 1)) & 0x5555_5555
    };
    let key = |c: &LatLon| spread(scale(c.lon, lo.0, hi.0)) | spread(scale(c.lat, lo.1, hi.1)) << 1;
    let mut order: Vec<u32> = (0..coords.len() as u32).collect();
    order.sort_by_key(|&v| (key(&coords[v as usize]), v));
    order
}

impl MatrixOracle {
    /// Builds the table (parallel over sources on the current rayon pool).
    pub fn build(net: Arc<RoadNetwork>) -> Self {
        let n = net.num_nodes();
        let order = z_order(net.coords());
        let mut pos = vec![0u32; n];
        for (i, &v) in order.iter().enumerate() {
            pos[v as usize] = i as u32;
        }
        let mut table = vec![0u32; n * n];
        let csr = net.csr();
        table.par_chunks_mut(n.max(1)).enumerate().for_each_init(
            || (Search::new(n), vec![0u32; n]),
            |(search, by_node), (i, row)| {
                search.one_to_all(csr, order[i], by_node);
                for (&p, &d) in pos.iter().zip(by_node.iter()) {
                    row[p as usize] = d;
                }
            },
        );
        MatrixOracle { net, n, pos, table }
    }

    /// The row of node `a`, indexed by table position.
    #[inline]
    fn row(&self, a: NodeId) -> &[u32] {
        let start = self.pos[a.idx()] as usize * self.n;
        &self.table[start..start + self.n]
    }

    /// Node `a`'s position in a row.
    #[inline]
    fn pos(&self, a: usize) -> usize {
        self.pos[a] as usize
    }

    #[inline]
    fn raw(&self, a: usize, b: usize) -> u32 {
        self.table[self.pos(a) * self.n + self.pos(b)]
    }
}

/// A table entry as a time (unreached: infinite).
#[inline]
fn seconds(d: u32) -> Seconds {
    match d {
        UNREACHED => Seconds::INFINITY,
        d => Seconds::from_millis(d as i64),
    }
}

impl TravelTimeOracle for MatrixOracle {
    fn tt_from_within(&self, a: NodeId, to: &[(NodeId, Seconds)], out: &mut Vec<Option<Seconds>>) {
        let row = self.row(a);
        out.clear();
        out.extend(to.iter().map(|&(b, limit)| {
            let t = seconds(row[self.pos(b.idx())]);
            (t <= limit).then_some(t)
        }));
    }

    /// Row by row as the default does, but each row read in column order: the targets are
    /// sorted once by their column, so a row is walked front to back (whole cache lines,
    /// which the hardware prefetches) instead of at the targets' scattered columns, and no
    /// target's column is looked up again per origin. The answers are the same, in target
    /// order.
    fn tt_many_within(
        &self,
        from: &[(NodeId, Seconds)],
        to: &[(NodeId, Seconds)],
    ) -> Vec<Vec<(u32, Seconds)>> {
        let mut by_column: Vec<(u32, u32, Seconds)> = to
            .iter()
            .enumerate()
            .map(|(k, &(b, deadline))| (self.pos[b.idx()], k as u32, deadline))
            .collect();
        by_column.sort_unstable_by_key(|&(p, k, _)| (p, k));
        from.par_iter()
            .map(|&(a, start)| {
                let row = self.row(a);
                let mut found: Vec<(u32, Seconds)> = by_column
                    .iter()
                    .filter_map(|&(p, k, deadline)| {
                        let t = seconds(row[p as usize]);
                        (t <= deadline - start).then_some((k, t))
                    })
                    .collect();
                found.sort_unstable_by_key(|&(k, _)| k);
                found
            })
            .collect()
    }

    #[inline]
    fn tt(&self, a: NodeId, b: NodeId) -> Seconds {
        seconds(self.raw(a.idx(), b.idx()))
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
        4 * (self.table.len() + self.pos.len()) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_order_is_a_permutation_that_keeps_neighbours_together() {
        // A 4 × 4 grid of points, numbered row by row: Z-order visits it in 2 × 2 blocks.
        let coords: Vec<LatLon> = (0..16)
            .map(|i| LatLon {
                lat: 40.0 + (i / 4) as f64 * 1e-3,
                lon: -74.0 + (i % 4) as f64 * 1e-3,
            })
            .collect();
        let order = z_order(&coords);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..16).collect::<Vec<u32>>());
        assert_eq!(&order[..4], &[0, 1, 4, 5]);
        assert_eq!(&order[4..8], &[2, 3, 6, 7]);
        // Without usable coordinates the order is the nodes' own.
        let flat = vec![LatLon { lat: 0.0, lon: 0.0 }; 5];
        assert_eq!(z_order(&flat), vec![0, 1, 2, 3, 4]);
    }
}
