//! Benchmarks: all-pairs table build on Manhattan (when `../shared/data` is present) and on
//! the default synthetic grid.
#![allow(missing_docs)]
use criterion::{criterion_group, criterion_main, Criterion};
use ridepool_network::{import, oracle};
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
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
