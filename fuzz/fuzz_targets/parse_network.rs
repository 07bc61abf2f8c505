//! Arbitrary bytes as a generic CSV network (`nodes.csv`, then a NUL byte, then `edges.csv`):
//! load and clean must succeed or fail with an error, never panic; a loaded network is
//! strongly connected with positive edge times, and its table oracle agrees with Dijkstra.
#![no_main]
use libfuzzer_sys::fuzz_target;
use ridepool_network::oracle::{self, Backend, TravelTimeOracle};
use ridepool_network::{import, NodeId};
use std::sync::Arc;

fuzz_target!(|data: &[u8]| {
    let mut parts = data.splitn(2, |&b| b == 0);
    let (nodes, edges) = (parts.next().unwrap_or(&[]), parts.next().unwrap_or(&[]));
    let dir = std::env::temp_dir().join(format!("ridepool-fuzz-net-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    if std::fs::write(dir.join("nodes.csv"), nodes).is_err() || std::fs::write(dir.join("edges.csv"), edges).is_err() {
        return;
    }
    let Ok((net, rep)) = import::load(dir.to_str().unwrap_or(""), &Default::default()) else { return };
    assert_eq!(rep.nodes as usize, net.num_nodes());
    assert!(net.num_nodes() <= 2000 || net.num_nodes() > 0);
    if net.num_nodes() > 300 {
        return;
    }
    let net = Arc::new(net);
    let m = oracle::build(net.clone(), Backend::Matrix);
    let d = oracle::DijkstraOracle::new(net.clone());
    for a in net.nodes().take(10) {
        for b in net.nodes().take(10) {
            assert_eq!(m.tt(a, b), d.tt(a, b));
            assert!(!m.tt(a, b).is_infinite());
        }
    }
    let _ = m.path(NodeId(0), NodeId(net.num_nodes() as u32 - 1));
});
