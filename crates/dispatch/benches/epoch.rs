//! One dispatch epoch on Manhattan, phase by phase: 1,000 idle vehicles at seeded random nodes
//! and the requests of a 2-minute window of `requests_20.csv` at 08:00 (the pool at Ω = 120 s).
//! Skips itself when `../shared/data` is absent. Run: `cargo bench -p ridepool-dispatch`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use ridepool_demand::trips::{read_trips, ImportOptions};
use ridepool_demand::TimeWindow;
use ridepool_dispatch::planner::Planner;
use ridepool_dispatch::{
    rtv, rv, DispatchConfig, Dispatcher, PoolRequest, Snapshot, VehicleId, VehicleState,
};
use ridepool_network::snap::Snapper;
use ridepool_network::{import, oracle, NodeId, Seconds};
use std::path::Path;
use std::sync::Arc;

fn bench(c: &mut Criterion) {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if !data.join("manhattan").is_dir() {
        eprintln!("skipped: {} not present", data.display());
        return;
    }
    let (net, _) = import::load(
        data.join("manhattan").to_str().expect("utf8"),
        &Default::default(),
    )
    .expect("net");
    let net = Arc::new(net);
    let o = oracle::build(net.clone(), oracle::Backend::Matrix);
    let opts = ImportOptions {
        window: Some(TimeWindow::parse("08:00-08:02").expect("w")),
        ..Default::default()
    };
    let snapper = Snapper::new(&net, 250.0);
    let d = read_trips(
        &data.join("nyc-2016-01/requests_20.csv"),
        &net,
        &snapper,
        &opts,
    )
    .expect("trips");
    let (omega, delta) = (Seconds::new(120), Seconds::new(240));
    let now = Seconds::new(8 * 3600 + 120);
    let requests: Vec<PoolRequest> = d
        .requests
        .iter()
        .map(|r| {
            let direct = o.tt(r.origin, r.destination);
            PoolRequest {
                id: r.id,
                origin: r.origin,
                destination: r.destination,
                time: r.time,
                direct,
                pickup_deadline: r.time + omega,
                dropoff_deadline: r.time + direct + delta,
                assigned_to: None,
            }
        })
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let vehicles = (0..1000)
        .map(|i| VehicleState {
            id: VehicleId(i),
            node: NodeId(rng.random_range(0..net.num_nodes() as u32)),
            time: now,
            capacity: 4,
            onboard: vec![],
            assigned: vec![],
            rebalancing: false,
            rebalance_target: None,
        })
        .collect();
    let snap = Snapshot {
        now,
        vehicles,
        requests,
        travel_time_version: 0,
    };
    let cfg = DispatchConfig {
        max_wait_s: 120.0,
        max_delay_s: 240.0,
        ..Default::default()
    };
    let disp = Dispatcher::new(cfg.clone());
    let plan = disp.dispatch(&snap, o.as_ref());
    let s = &plan.stats;
    eprintln!(
        "pool {} | rv edges {} rr edges {} | trips by size {:?} | ILP {} cols x {} rows, {} | assigned {} | moves {} | search nodes {}",
        s.pool, s.rv_edges, s.rr_edges, s.trips_by_size, s.ilp_columns, s.ilp_rows, s.ilp_status, s.assigned,
        s.rebalancing_moves, s.search_nodes
    );
    let planner = Planner::new(o.as_ref(), cfg.planner.clone());
    let rvg = rv::build(&planner, &snap, &cfg, o.as_ref());
    let rtvg = rtv::build(&planner, &snap, &rvg, &cfg);
    let mut g = c.benchmark_group("epoch_manhattan_1000v");
    g.sample_size(10);
    g.bench_function("rv", |b| {
        b.iter(|| rv::build(&planner, &snap, &cfg, o.as_ref()))
    });
    g.bench_function("rtv", |b| {
        b.iter(|| rtv::build(&planner, &snap, &rvg, &cfg))
    });
    g.bench_function("ilp_and_rebalancing", |b| {
        b.iter(|| disp.finish(&snap, o.as_ref(), &rvg, &rtvg, Default::default()))
    });
    g.bench_function("whole_epoch", |b| {
        b.iter(|| disp.dispatch(&snap, o.as_ref()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
