//! Benchmarks: all-pairs table and CCH build on Manhattan (when `../shared/data` is present)
//! and on a synthetic grid; CCH queries with cold labels (a fresh oracle per batch) and with
//! cached ones, against table lookups of the same pairs.
#![allow(missing_docs)]
use criterion::{criterion_group, criterion_main, Criterion};
use ridepool_network::{import, oracle, NodeId, TravelTimeOracle};
use std::sync::Arc;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("oracle_build");
    g.sample_size(10);
    let manhattan = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/manhattan"
    );
    let mut specs = vec!["grid:40x40".to_string()];
    if std::path::Path::new(manhattan).is_dir() {
        specs.push(manhattan.to_string());
    }
    for spec in specs {
        let (net, _) = import::load(&spec, &Default::default()).expect("network");
        let net = Arc::new(net);
        let label = if spec.starts_with("grid") {
            spec.clone()
        } else {
            "manhattan".into()
        };
        g.bench_function(format!("matrix/{label}"), |b| {
            b.iter(|| oracle::MatrixOracle::build(net.clone()))
        });
        g.bench_function(format!("cch/{label}"), |b| {
            b.iter(|| oracle::CchOracle::build(net.clone()))
        });
    }
    g.finish();

    let (net, _) = import::load(
        "grid:60x60,block=150,speed=8,oneway=alternating,jitter=0.2,seed=1",
        &Default::default(),
    )
    .expect("grid");
    let net = Arc::new(net);
    let n = net.num_nodes() as u64;
    let mut x = 7u64;
    let pairs: Vec<(NodeId, NodeId)> = (0..1000)
        .map(|_| {
            let mut next = || {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                NodeId(((x >> 33) % n) as u32)
            };
            (next(), next())
        })
        .collect();
    let table = oracle::MatrixOracle::build(net.clone());
    let cch = oracle::CchOracle::build(net.clone());
    let sum =
        |o: &dyn TravelTimeOracle| pairs.iter().map(|&(a, b)| o.tt(a, b).millis()).sum::<i64>();
    assert_eq!(sum(&table), sum(&cch));
    let mut g = c.benchmark_group("oracle_query_1000_pairs_grid60");
    g.sample_size(10);
    g.bench_function("matrix", |b| b.iter(|| sum(&table)));
    g.bench_function("cch/cached", |b| b.iter(|| sum(&cch)));
    g.bench_function("cch/cold", |b| {
        b.iter_batched(
            || oracle::CchOracle::build(net.clone()),
            |o| sum(&o),
            criterion::BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
