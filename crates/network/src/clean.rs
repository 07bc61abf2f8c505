//! Turning raw imported nodes and edges into a clean [`RoadNetwork`], with a report of
//! everything dropped or changed and why.
//!
//! Rules, applied in this order:
//! 1. edges with a non-finite or negative travel time are dropped;
//! 2. self-loops are dropped;
//! 3. of parallel edges `a → b`, the fastest is kept;
//! 4. zero travel times are raised to 1 ms (so that every edge has positive time: the
//!    Manhattan data has links whose 24 hourly times are all 0 s, and they must stay);
//! 5. only the largest strongly connected component is kept (ties: the one holding the
//!    lowest-numbered node).

use crate::error::{NetworkError, Result};
use crate::graph::RoadNetwork;
use crate::scc::tarjan;
use crate::types::LatLon;
use serde::Serialize;
use std::fmt;

/// A node as imported.
#[derive(Clone, Copy, Debug)]
pub struct RawNode {
    /// The id used by the input.
    pub ext_id: i64,
    /// Its coordinate.
    pub coord: LatLon,
}

/// An edge as imported, between indices into the raw node list.
#[derive(Clone, Copy, Debug)]
pub struct RawEdge {
    /// Tail (index into the node list).
    pub from: u32,
    /// Head (index into the node list).
    pub to: u32,
    /// Travel time in seconds, as read.
    pub time_s: f64,
    /// Length in metres, when the input gives one.
    pub length_m: Option<f64>,
}

/// A network as imported, before cleaning.
#[derive(Clone, Debug, Default)]
pub struct RawNetwork {
    /// Nodes.
    pub nodes: Vec<RawNode>,
    /// Edges.
    pub edges: Vec<RawEdge>,
    /// Importer-specific counts to pass on to the report (e.g. OSM ways skipped).
    pub notes: Vec<(String, u64)>,
}

/// What cleaning did. Every input node and edge is accounted for.
#[derive(Clone, Debug, Default, Serialize, PartialEq, Eq)]
pub struct CleanReport {
    /// Nodes read.
    pub input_nodes: u64,
    /// Edges read.
    pub input_edges: u64,
    /// Edges dropped for a negative or non-finite time.
    pub dropped_bad_time: u64,
    /// Self-loops dropped.
    pub dropped_self_loops: u64,
    /// Parallel duplicates dropped (the fastest was kept).
    pub dropped_duplicates: u64,
    /// Zero-time edges kept with time raised to 1 ms.
    pub zero_time_raised: u64,
    /// Strongly connected components before keeping the largest.
    pub components: u64,
    /// Nodes outside the largest component, dropped.
    pub dropped_unreachable_nodes: u64,
    /// Edges touching those nodes, dropped.
    pub dropped_unreachable_edges: u64,
    /// Nodes kept.
    pub nodes: u64,
    /// Edges kept.
    pub edges: u64,
    /// Importer-specific counts.
    pub notes: Vec<(String, u64)>,
}

impl fmt::Display for CleanReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "read {} nodes, {} edges",
            self.input_nodes, self.input_edges
        )?;
        for (what, n) in &self.notes {
            writeln!(f, "  {what}: {n}")?;
        }
        writeln!(
            f,
            "  edges dropped, negative or non-finite time: {}",
            self.dropped_bad_time
        )?;
        writeln!(
            f,
            "  edges dropped, self-loops: {}",
            self.dropped_self_loops
        )?;
        writeln!(
            f,
            "  edges dropped, parallel duplicates: {}",
            self.dropped_duplicates
        )?;
        writeln!(
            f,
            "  edges kept with 0 s time raised to 1 ms: {}",
            self.zero_time_raised
        )?;
        writeln!(
            f,
            "  strongly connected components: {} (kept the largest; dropped {} nodes, {} edges)",
            self.components, self.dropped_unreachable_nodes, self.dropped_unreachable_edges
        )?;
        write!(f, "kept {} nodes, {} edges", self.nodes, self.edges)
    }
}

/// Cleans `raw` (see the module docs) and builds the CSR network.
pub fn build(raw: RawNetwork, name: &str) -> Result<(RoadNetwork, CleanReport)> {
    let n = raw.nodes.len();
    let mut rep = CleanReport {
        input_nodes: n as u64,
        input_edges: raw.edges.len() as u64,
        notes: raw.notes,
        ..Default::default()
    };
    // (from, to, time_ms, length)
    let mut edges: Vec<(u32, u32, u32, f32)> = Vec::with_capacity(raw.edges.len());
    for e in &raw.edges {
        if !e.time_s.is_finite() || e.time_s < 0.0 {
            rep.dropped_bad_time += 1;
            continue;
        }
        if e.from == e.to {
            rep.dropped_self_loops += 1;
            continue;
        }
        let ms = (e.time_s * 1000.0).round().min(u32::MAX as f64 / 4.0) as u32;
        let len = e
            .length_m
            .filter(|l| l.is_finite() && *l >= 0.0)
            .map_or(f32::NAN, |l| l as f32);
        edges.push((e.from, e.to, ms, len));
    }
    edges.sort_unstable_by_key(|&(a, b, t, _)| (a, b, t));
    let before = edges.len();
    edges.dedup_by_key(|e| (e.0, e.1));
    rep.dropped_duplicates = (before - edges.len()) as u64;
    for e in &mut edges {
        if e.2 == 0 {
            e.2 = 1;
            rep.zero_time_raised += 1;
        }
    }

    // Connectivity on the full node set.
    let (fo, head) = csr_of(n, &edges);
    let (comp, count) = if n == 0 {
        (Vec::new(), 0)
    } else {
        tarjan(&fo, &head)
    };
    rep.components = count as u64;
    let mut sizes = vec![0u64; count as usize];
    for &c in &comp {
        sizes[c as usize] += 1;
    }
    // Largest; ties broken by the component of the lowest node index.
    let mut best: Option<u32> = None;
    for &c in &comp {
        match best {
            None => best = Some(c),
            Some(b) if sizes[c as usize] > sizes[b as usize] => best = Some(c),
            _ => {}
        }
    }
    let Some(best) = best else {
        return Err(NetworkError::Degenerate {
            source_name: name.to_string(),
            problem: "no nodes".into(),
        });
    };
    let mut remap = vec![u32::MAX; n];
    let mut coords = Vec::new();
    let mut ext_ids = Vec::new();
    for (i, node) in raw.nodes.iter().enumerate() {
        if comp[i] == best {
            remap[i] = coords.len() as u32;
            coords.push(node.coord);
            ext_ids.push(node.ext_id);
        }
    }
    rep.dropped_unreachable_nodes = (n - coords.len()) as u64;
    let kept: Vec<(u32, u32, u32, f32)> = edges
        .iter()
        .filter(|e| remap[e.0 as usize] != u32::MAX && remap[e.1 as usize] != u32::MAX)
        .map(|&(a, b, t, l)| (remap[a as usize], remap[b as usize], t, l))
        .collect();
    rep.dropped_unreachable_edges = (edges.len() - kept.len()) as u64;
    if kept.is_empty() {
        return Err(NetworkError::Degenerate {
            source_name: name.to_string(),
            problem: "no edges left after cleaning (need at least one strongly connected pair; edges are directed: a two-way street needs one row per direction)"
                .into(),
        });
    }
    rep.nodes = coords.len() as u64;
    rep.edges = kept.len() as u64;
    Ok((assemble(name, coords, ext_ids, kept), rep))
}

fn csr_of(n: usize, edges: &[(u32, u32, u32, f32)]) -> (Vec<u32>, Vec<u32>) {
    let mut fo = vec![0u32; n + 1];
    for e in edges {
        fo[e.0 as usize + 1] += 1;
    }
    for i in 0..n {
        fo[i + 1] += fo[i];
    }
    // Edges are sorted by tail, so heads are already in CSR order.
    (fo, edges.iter().map(|e| e.1).collect())
}

/// Builds the CSR arrays from edges sorted by (from, to).
fn assemble(
    name: &str,
    coords: Vec<LatLon>,
    ext_ids: Vec<i64>,
    edges: Vec<(u32, u32, u32, f32)>,
) -> RoadNetwork {
    let n = coords.len();
    let (first_out, head) = csr_of(n, &edges);
    let time_ms: Vec<u32> = edges.iter().map(|e| e.2).collect();
    let has_len = edges.iter().all(|e| !e.3.is_nan());
    let length_m = has_len.then(|| edges.iter().map(|e| e.3).collect());
    let mut first_in = vec![0u32; n + 1];
    for e in &edges {
        first_in[e.1 as usize + 1] += 1;
    }
    for i in 0..n {
        first_in[i + 1] += first_in[i];
    }
    let mut pos = first_in.clone();
    let mut tail = vec![0u32; edges.len()];
    let mut in_time_ms = vec![0u32; edges.len()];
    for e in &edges {
        let p = &mut pos[e.1 as usize];
        tail[*p as usize] = e.0;
        in_time_ms[*p as usize] = e.2;
        *p += 1;
    }
    let mut by_ext: Vec<(i64, u32)> = ext_ids
        .iter()
        .enumerate()
        .map(|(i, &e)| (e, i as u32))
        .collect();
    by_ext.sort_unstable();
    RoadNetwork {
        name: name.to_string(),
        coords,
        ext_ids,
        first_out,
        head,
        time_ms,
        length_m,
        first_in,
        tail,
        in_time_ms,
        by_ext,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(i: i64) -> RawNode {
        RawNode {
            ext_id: i,
            coord: LatLon {
                lat: 40.0 + i as f64 * 0.001,
                lon: -74.0,
            },
        }
    }
    fn edge(a: u32, b: u32, t: f64) -> RawEdge {
        RawEdge {
            from: a,
            to: b,
            time_s: t,
            length_m: None,
        }
    }

    #[test]
    fn every_drop_is_counted() {
        let raw = RawNetwork {
            nodes: (0..5).map(node).collect(),
            edges: vec![
                edge(0, 1, 10.0),
                edge(1, 0, 12.0),
                edge(0, 1, 8.0),      // duplicate, faster: kept
                edge(1, 1, 3.0),      // self-loop
                edge(1, 2, f64::NAN), // bad
                edge(2, 0, -1.0),     // bad
                edge(1, 2, 0.0),      // zero: raised
                edge(2, 1, 5.0),
                edge(3, 0, 5.0), // 3 reaches the SCC but is not reachable from it
            ],
            notes: vec![],
        };
        let (net, rep) = build(raw, "t").expect("builds");
        assert_eq!(rep.dropped_bad_time, 2);
        assert_eq!(rep.dropped_self_loops, 1);
        assert_eq!(rep.dropped_duplicates, 1);
        assert_eq!(rep.zero_time_raised, 1);
        assert_eq!(rep.components, 3);
        assert_eq!(rep.dropped_unreachable_nodes, 2);
        assert_eq!(rep.dropped_unreachable_edges, 1);
        assert_eq!((rep.nodes, rep.edges), (3, 4));
        assert_eq!(net.num_nodes(), 3);
        let a = net.node_by_external(0).expect("kept");
        let b = net.node_by_external(1).expect("kept");
        assert_eq!(net.edge_time(a, b).map(|s| s.millis()), Some(8000));
        assert!(net.node_by_external(3).is_none());
        // Reverse CSR mirrors forward.
        let mut fwd: Vec<_> = net.edges().map(|(a, b, t, _)| (a, b, t)).collect();
        let mut rev: Vec<_> = net
            .nodes()
            .flat_map(|h| net.in_edges(h).map(move |e| (e.to, h, e.time)))
            .collect();
        fwd.sort();
        rev.sort();
        assert_eq!(fwd, rev);
    }

    #[test]
    fn nothing_connected_is_an_error() {
        let raw = RawNetwork {
            nodes: (0..2).map(node).collect(),
            edges: vec![edge(0, 1, 1.0)],
            notes: vec![],
        };
        assert!(build(raw, "t").is_err());
    }
}
