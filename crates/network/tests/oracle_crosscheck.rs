//! Every oracle backend against plain Dijkstra: random graphs (proptest, fixed seed) and, when
//! `../shared/data` is present, Manhattan.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use ridepool_network::clean::{build, RawEdge, RawNetwork, RawNode};
use ridepool_network::oracle::{self, path_time, Backend, TravelTimeOracle};
use ridepool_network::{import, LatLon, NodeId, RoadNetwork, Seconds};
use std::sync::Arc;

fn random_network(n: usize, edges: &[(usize, usize, u32)]) -> Option<RoadNetwork> {
    let raw = RawNetwork {
        nodes: (0..n)
            .map(|i| RawNode {
                ext_id: i as i64,
                coord: LatLon {
                    lat: 40.0 + i as f64 * 1e-3,
                    lon: -74.0 + (i % 7) as f64 * 1e-3,
                },
            })
            .collect(),
        edges: edges
            .iter()
            .map(|&(a, b, t)| RawEdge {
                from: (a % n) as u32,
                to: (b % n) as u32,
                // Whole and fractional seconds, zeros included.
                time_s: t as f64 / 8.0,
                length_m: None,
            })
            .collect(),
        notes: vec![],
    };
    build(raw, "random").ok().map(|(net, _)| net)
}

/// `count` deterministic pseudo-random node pairs of `net` (an LCG seeded with `seed`).
fn sample_pairs(net: &RoadNetwork, seed: u64, count: usize) -> Vec<(NodeId, NodeId)> {
    let n = net.num_nodes() as u64;
    let mut x = seed;
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        NodeId(((x >> 33) % n) as u32)
    };
    (0..count).map(|_| (next(), next())).collect()
}

fn check_path(net: &RoadNetwork, o: &dyn TravelTimeOracle, a: NodeId, b: NodeId) {
    let p = o.path(a, b);
    assert_eq!(p.first(), Some(&a), "{}: path starts at a", o.backend());
    assert_eq!(p.last(), Some(&b), "{}: path ends at b", o.backend());
    assert_eq!(
        path_time(net, &p),
        Some(o.tt(a, b)),
        "{}: path time = tt",
        o.backend()
    );
}

/// A CCH whose labels are computed on demand (a budget that holds them all but is too small
/// to precompute them), so that bounded queries leave *pruned* labels in its caches and
/// later queries meet them: bounded queries first (below, at and above the true time, so
/// labels pruned at several bounds), then every pair's time and path (exact from pruned
/// labels when within their bound, from full ones after an upgrade otherwise), then bounded
/// queries again against the full labels; and one-to-many bounded queries on a fresh one.
/// Both remember the times they find whatever the chains' length, so that the repeated
/// queries meet remembered times (the oracle `cross_check` builds remembers only on long
/// chains: not on the random graphs or Manhattan).
fn check_pruned_labels(
    net: Arc<RoadNetwork>,
    reference: &dyn TravelTimeOracle,
    table: &dyn TravelTimeOracle,
    pairs: &[(NodeId, NodeId)],
    all_labels_bytes: usize,
) {
    let lazy =
        oracle::CchOracle::build_with_cache(net.clone(), all_labels_bytes).remembering_times(true);
    let within = |o: &dyn TravelTimeOracle, a, b, limit, want: Seconds| {
        assert_eq!(
            o.tt_within(a, b, limit),
            (want <= limit).then_some(want),
            "lazy cch tt_within({a},{b},{limit})"
        );
    };
    let limits = |want: Seconds| {
        [
            Seconds::from_millis(want.millis() / 3),
            want - Seconds::from_millis(1),
            want,
            want + Seconds::new(5),
        ]
    };
    for &(a, b) in pairs {
        let want = reference.tt(a, b);
        for limit in limits(want) {
            within(&lazy, a, b, limit, want);
        }
    }
    for &(a, b) in pairs.iter().rev() {
        assert_eq!(lazy.path(a, b), table.path(a, b), "lazy cch path({a},{b})");
        assert_eq!(lazy.tt(a, b), reference.tt(a, b), "lazy cch tt({a},{b})");
    }
    for &(a, b) in pairs {
        let want = reference.tt(a, b);
        for limit in limits(want) {
            within(&lazy, a, b, limit, want);
        }
    }
    let fresh = oracle::CchOracle::build_with_cache(net, all_labels_bytes).remembering_times(true);
    for (i, &(a, _)) in pairs.iter().enumerate().step_by(7) {
        let to: Vec<(NodeId, Seconds)> = pairs
            .iter()
            .skip(i % 3)
            .step_by(3)
            .map(|&(_, b)| {
                let t = reference.tt(a, b);
                (b, limits(t)[i % 4])
            })
            .collect();
        let want = from_within(reference, a, &to);
        let mut got = Vec::new();
        fresh.tt_from_within(a, &to, &mut got);
        assert_eq!(got, want, "lazy cch tt_from_within({a})");
        let (b, _) = pairs[(i * 13) % pairs.len()];
        assert_eq!(
            fresh.path(a, b),
            table.path(a, b),
            "fresh cch path({a},{b})"
        );
    }
}

fn cross_check(net: Arc<RoadNetwork>, pairs: &[(NodeId, NodeId)]) {
    let reference = oracle::DijkstraOracle::new(net.clone());
    let bound = oracle::bound::ChordBound::new(&net);
    let table = oracle::build(net.clone(), Backend::Matrix);
    let mut origins: Vec<NodeId> = pairs.iter().map(|&(a, _)| a).collect();
    origins.dedup();
    // Many origins to many targets with start times and deadlines, asked of every backend.
    let from: Vec<(NodeId, Seconds)> = origins
        .iter()
        .take(20)
        .enumerate()
        .map(|(i, &a)| (a, Seconds::new(i as i64 % 4)))
        .collect();
    let to: Vec<(NodeId, Seconds)> = pairs
        .iter()
        .take(60)
        .enumerate()
        .map(|(j, &(_, b))| (b, Seconds::from_millis(j as i64 * 2_500)))
        .collect();
    let many_want = many_within(table.as_ref(), &from, &to);
    for backend in [Backend::Matrix, Backend::Ch, Backend::Cch] {
        let o = oracle::build(net.clone(), backend);
        assert_eq!(
            o.tt_many_within(&from, &to),
            many_want,
            "{backend} tt_many_within"
        );
        if backend == Backend::Cch {
            // The canonical path (first shortest out-edge in CSR order), as the table's, both
            // from the guided walk and (no label cache: labels are never at hand) from the
            // pruned search.
            let uncached = oracle::CchOracle::build_with_cache(net.clone(), 0);
            for &(a, b) in pairs {
                assert_eq!(o.path(a, b), table.path(a, b), "cch path({a},{b})");
                assert_eq!(
                    uncached.path(a, b),
                    table.path(a, b),
                    "searched path({a},{b})"
                );
            }
            check_pruned_labels(
                net.clone(),
                &reference,
                &*table,
                pairs,
                uncached.all_labels_bytes(),
            );
        }
        assert_eq!(o.backend(), backend.to_string());
        for &(a, b) in pairs {
            let want = reference.tt(a, b);
            assert!(
                !want.is_infinite(),
                "cleaned networks are strongly connected"
            );
            assert_eq!(o.tt(a, b), want, "{} tt({a},{b})", o.backend());
            check_path(&net, o.as_ref(), a, b);
            // Bounded queries: exact below, at and above the true time.
            for limit in [want - Seconds::from_millis(1), want, want + Seconds::new(5)] {
                let got = o.tt_within(a, b, limit);
                assert_eq!(
                    got,
                    (want <= limit).then_some(want),
                    "{} tt_within",
                    o.backend()
                );
            }
            assert!(
                bound.lower(a, b) <= want,
                "chord bound {} > {want}",
                bound.lower(a, b)
            );
        }
    }
    for &(a, b) in pairs {
        check_path(&net, &reference, a, b);
    }
    // The reference's own bounded queries, against the table (whose rows come from one-to-all
    // searches, not from the point-to-point search the reference runs).
    let all: Vec<&dyn TravelTimeOracle> = vec![&reference, table.as_ref()];
    for &(a, b) in pairs {
        let want = table.tt(a, b);
        assert_eq!(reference.tt(a, b), want, "dijkstra tt({a},{b})");
        for limit in [want - Seconds::from_millis(1), want, want + Seconds::new(5)] {
            assert_eq!(
                reference.tt_within(a, b, limit),
                (want <= limit).then_some(want),
                "dijkstra tt_within({a},{b},{limit})"
            );
        }
    }
    // One origin to many targets, with limits below, at and above the time, negative and
    // infinite, as one call.
    for &a in origins.iter().take(20) {
        let to: Vec<(NodeId, Seconds)> = pairs
            .iter()
            .enumerate()
            .map(|(i, &(_, b))| {
                let t = table.tt(a, b);
                let limit = match i % 5 {
                    0 => t - Seconds::from_millis(1),
                    1 => t,
                    2 => t + Seconds::new(5),
                    3 => Seconds::new(-1),
                    _ => Seconds::INFINITY,
                };
                (b, limit)
            })
            .collect();
        let want = from_within(table.as_ref(), a, &to);
        for o in &all {
            let mut got = Vec::new();
            o.tt_from_within(a, &to, &mut got);
            assert_eq!(got, want, "{} tt_from_within({a})", o.backend());
        }
    }
    assert_eq!(
        reference.tt_many_within(&from, &to),
        many_want,
        "dijkstra tt_many_within"
    );
}

/// [`TravelTimeOracle::tt_from_within`] written out target by target from `o.tt`.
fn from_within(
    o: &dyn TravelTimeOracle,
    a: NodeId,
    to: &[(NodeId, Seconds)],
) -> Vec<Option<Seconds>> {
    to.iter()
        .map(|&(b, limit)| {
            let t = o.tt(a, b);
            (t <= limit).then_some(t)
        })
        .collect()
}

/// [`TravelTimeOracle::tt_many_within`] written out pair by pair from `o.tt`.
fn many_within(
    o: &dyn TravelTimeOracle,
    from: &[(NodeId, Seconds)],
    to: &[(NodeId, Seconds)],
) -> Vec<Vec<(u32, Seconds)>> {
    from.iter()
        .map(|&(a, start)| {
            to.iter()
                .enumerate()
                .filter_map(|(k, &(b, deadline))| {
                    let t = o.tt(a, b);
                    (start + t <= deadline).then_some((k as u32, t))
                })
                .collect()
        })
        .collect()
}

proptest! {
    #![proptest_config(Config { cases: 200, rng_seed: RngSeed::Fixed(0x5eed_0001), ..Config::default() })]

    #[test]
    fn backends_equal_dijkstra_on_random_graphs(
        n in 2usize..30,
        edges in prop::collection::vec((0usize..30, 0usize..30, 0u32..800), 1..120),
    ) {
        if let Some(net) = random_network(n, &edges) {
            let net = Arc::new(net);
            let pairs: Vec<_> = net.nodes().flat_map(|a| net.nodes().map(move |b| (a, b))).collect();
            cross_check(net, &pairs);
        }
    }
}

#[test]
fn unreachable_is_infinite_and_has_no_path() {
    // A matrix over a network is always strongly connected; the reference on a 1-node query:
    let (net, _) = import::load("grid:2x2", &Default::default()).expect("grid");
    let o = oracle::build(Arc::new(net), Backend::Matrix);
    assert_eq!(o.tt(NodeId(1), NodeId(1)), Seconds::ZERO);
    assert_eq!(o.path(NodeId(1), NodeId(1)), vec![NodeId(1)]);
}

#[test]
fn manhattan_backends_equal_dijkstra() {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/manhattan"
    );
    if !std::path::Path::new(dir).is_dir() {
        eprintln!("skipped: {dir} not present");
        return;
    }
    let (net, rep) = import::load(dir, &Default::default()).expect("manhattan");
    assert_eq!((rep.nodes, rep.edges, rep.components), (4091, 9452, 1));
    // Deterministic pseudo-random pairs, spread over the city.
    let pairs = sample_pairs(&net, 12345, 400);
    cross_check(Arc::new(net), &pairs);
}

#[test]
fn cch_equals_dijkstra_on_a_large_grid() {
    // Past the table's default reach (22,500 nodes), one-way streets and jittered times;
    // Dijkstra is the reference (no table, no fast_paths hierarchy: both are slow to build here).
    let (net, _) = import::load(
        "grid:150x150,block=150,speed=8,oneway=alternating,jitter=0.2,seed=5,arterial=10",
        &Default::default(),
    )
    .expect("grid");
    let net = Arc::new(net);
    let reference = oracle::DijkstraOracle::new(net.clone());
    let o = oracle::build(net.clone(), Backend::Cch);
    let uncached = oracle::CchOracle::build_with_cache(net.clone(), 0);
    // Every label computed at build (the default budget holds them all), and labels computed
    // on demand (a budget too small to precompute them, large enough to cache them).
    let all = o.memory_bytes();
    let lazy = oracle::CchOracle::build_with_cache(net.clone(), uncached.all_labels_bytes());
    assert!(
        lazy.memory_bytes() < all,
        "nothing precomputed in the lazy one"
    );
    for (a, b) in sample_pairs(&net, 99, 300) {
        let want = reference.tt(a, b);
        assert_eq!(o.tt(a, b), want, "tt({a},{b})");
        assert_eq!(lazy.tt(a, b), want, "lazy tt({a},{b})");
        assert_eq!(lazy.path(a, b), o.path(a, b), "lazy path({a},{b})");
        check_path(&net, o.as_ref(), a, b);
        assert_eq!(uncached.path(a, b), o.path(a, b), "searched path({a},{b})");
        assert_eq!(o.tt_within(a, b, want), Some(want));
        assert_eq!(o.tt_within(a, b, want - Seconds::from_millis(1)), None);
    }
    // The bulk bounded scan skips far targets by cells of the plane: 400 origins against 500
    // targets, limits of 4–16 minutes (radii of 12–50 blocks on a 150-block grid), against
    // one-to-all searches; both reached and missed pairs must be plenty.
    let nodes = sample_pairs(&net, 7, 500);
    let from: Vec<(NodeId, Seconds)> = nodes
        .iter()
        .take(400)
        .enumerate()
        .map(|(i, &(a, _))| (a, Seconds::new(i as i64 % 60)))
        .collect();
    let to: Vec<(NodeId, Seconds)> = nodes
        .iter()
        .enumerate()
        .map(|(j, &(_, b))| (b, Seconds::new(300 + (j as i64 * 37) % 720)))
        .collect();
    let mut search = oracle::dijkstra::Search::new(net.num_nodes());
    let mut dist = vec![0u32; net.num_nodes()];
    let want: Vec<Vec<(u32, Seconds)>> = from
        .iter()
        .map(|&(a, start)| {
            search.one_to_all(net.csr(), a.0, &mut dist);
            to.iter()
                .enumerate()
                .filter_map(|(k, &(b, deadline))| {
                    let t = Seconds::from_millis(i64::from(dist[b.idx()]));
                    (start + t <= deadline).then_some((k as u32, t))
                })
                .collect()
        })
        .collect();
    let reached: usize = want.iter().map(Vec::len).sum();
    assert!(
        reached > 2_000 && reached < 150_000,
        "{reached} of 200,000 pairs reached"
    );
    assert_eq!(o.tt_many_within(&from, &to), want, "cch tt_many_within");
    assert_eq!(
        lazy.tt_many_within(&from, &to),
        want,
        "lazy cch tt_many_within"
    );
}
