//! Costs of the CCH backend's parts on one network: build, tree depth and arcs, label
//! computation (and what a label pruned at 300, 900 and 1,800 s costs, in work and, at 300 s,
//! in time), cached queries
//! and paths, from 2,000 fixed pseudo-random nodes (`CCH_PROBE_WORK_ONLY=1`: stop after the
//! label work).
//!
//! `cargo run --release -p ridepool-network --example cch_probe -- NETWORK`
//! (figures quoted in docs/results.md).

use ridepool_network::oracle::{CchOracle, TravelTimeOracle};
use ridepool_network::{import, NodeId};
use std::sync::Arc;
use std::time::Instant;
fn main() {
    let spec = std::env::args().nth(1).expect("usage: cch_probe NETWORK");
    let t0 = Instant::now();
    let (net, _) = import::load(&spec, &Default::default()).expect("network");
    let n = net.num_nodes();
    println!("nodes {n} import {:.2}s", t0.elapsed().as_secs_f64());
    let t0 = Instant::now();
    let o = CchOracle::build(Arc::new(net));
    println!(
        "build {:.2}s depth {} arcs {} mem {} MB (all labels {} MB)",
        t0.elapsed().as_secs_f64(),
        o.tree_depth(),
        o.arc_count(),
        o.memory_bytes() >> 20,
        o.all_labels_bytes() >> 20
    );
    let mut x = 1u64;
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        NodeId(((x >> 33) % n as u64) as u32)
    };
    let nodes: Vec<NodeId> = (0..2000).map(|_| next()).collect();
    for bound_s in [300u32, 900, 1800] {
        let mut sum = ridepool_network::oracle::LabelWork::default();
        for &v in &nodes {
            let w = o.label_work(v, bound_s * 1000);
            sum.arcs += w.arcs;
            sum.entries += w.entries;
            sum.pruned_arcs += w.pruned_arcs;
            sum.pruned_entries += w.pruned_entries;
        }
        let per = |x: usize| x as f64 / nodes.len() as f64;
        println!(
            "label work per node: full {:.0} arcs, {:.0} entries; pruned at {bound_s} s {:.0} arcs, {:.0} entries",
            per(sum.arcs),
            per(sum.entries),
            per(sum.pruned_arcs),
            per(sum.pruned_entries)
        );
    }
    if std::env::var_os("CCH_PROBE_WORK_ONLY").is_some() {
        return;
    }
    // Labels pruned at 300 s: bounded queries between 1,000 fresh nodes and their next node
    // (a grid neighbour), so that neither lower bound rules them out.
    let near: Vec<NodeId> = (0..1000).map(|_| next()).collect();
    let limit = ridepool_network::Seconds::new(300);
    let t0 = Instant::now();
    let mut found = 0;
    for &a in &near {
        let b = NodeId((a.0 + 1) % n as u32);
        found += usize::from(o.tt_within(a, b, limit).is_some());
    }
    println!(
        "1000 bounded queries to a neighbour at 300 s (2000 pruned labels, {found} within): {:.1} us each label",
        t0.elapsed().as_secs_f64() * 1e6 / 2000.0
    );
    let t0 = Instant::now();
    let mut s = 0i64;
    for w in nodes.chunks(2) {
        s += o.tt(w[0], w[1]).millis();
    }
    println!(
        "1000 first queries (2000 labels): {:.1} us each label",
        t0.elapsed().as_secs_f64() * 1e6 / 2000.0
    );
    let t0 = Instant::now();
    for &a in &nodes[..300] {
        for &b in &nodes[..300] {
            s += o.tt(a, b).millis();
        }
    }
    println!(
        "90000 cached queries: {:.1} ns each",
        t0.elapsed().as_secs_f64() * 1e9 / 90000.0
    );
    // Nearby pairs on pruned labels, as the planner's legs are: 300 nodes of a 21 × 21 id
    // window (a square of the grid), every pair asked within 300 s once to fill the
    // labels, then timed.
    let side = (n as f64).sqrt() as u32;
    let centre = n as u32 / 2 + side / 2;
    let local: Vec<NodeId> = (0..300)
        .map(|_| {
            let d = next().0;
            let (dr, dc) = ((d % 21) as i64 - 10, ((d / 21) % 21) as i64 - 10);
            NodeId((i64::from(centre) + dr * i64::from(side) + dc).rem_euclid(n as i64) as u32)
        })
        .collect();
    let mut within = 0;
    for round in 0..2 {
        let t0 = Instant::now();
        for &a in &local {
            for &b in &local {
                within += usize::from(o.tt_within(a, b, limit).is_some());
            }
        }
        if round == 1 {
            println!(
                "90000 nearby bounded queries on cached pruned labels: {:.1} ns each ({within} within)",
                t0.elapsed().as_secs_f64() * 1e9 / 90000.0
            );
        }
    }
    let t0 = Instant::now();
    let mut len = 0;
    for w in nodes.chunks(2) {
        len += o.path(w[0], w[1]).len();
    }
    println!(
        "1000 paths (cached labels): {:.1} us each, mean {} nodes, {s}",
        t0.elapsed().as_secs_f64() * 1e6 / 1000.0,
        len / 1000
    );
}
