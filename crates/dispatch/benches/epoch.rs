//! One dispatch epoch at paper scale, phase by phase, Original against Speed-up on the same
//! snapshot in the same process: Manhattan, 2,000 idle vehicles (capacity 4) at seeded random
//! nodes, and the pool of a synthesized Monday (116,000 requests over 06:00–12:00) at
//! Ω = 300 s: the requests of 08:00–08:05. Skips itself when `../shared/data` is absent.
//! Run: `cargo bench -p ridepool-dispatch --bench epoch`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use ridepool_demand::synth::{synthesize, OdTable, SynthOptions};
use ridepool_demand::zones::ZoneMap;
use ridepool_demand::TimeWindow;
use ridepool_dispatch::config::{Partition, Pruning, RebalancerKind};
use ridepool_dispatch::planner::Planner;
use ridepool_dispatch::{
    rtv, rv, DispatchConfig, Dispatcher, PoolRequest, Snapshot, VehicleId, VehicleState,
};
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
    let zones =
        ZoneMap::read(&data.join("nyc-2018-zones/taxi_zones.geojson"), &net).expect("zones");
    let od = OdTable::read(&data.join("nyc-2018-zones/od_counts_15min.csv"), 0).expect("od");
    let day = SynthOptions {
        window: TimeWindow::parse("06:00-12:00").expect("w"),
        total: Some(116_000.0),
        scale: None,
        seed: 1,
    };
    let (demand, rep) = synthesize(&od, &zones, &day).expect("synth");
    let (omega, delta) = (Seconds::new(300), Seconds::new(600));
    let now = Seconds::new(8 * 3600 + 300);
    let requests: Vec<PoolRequest> = demand
        .requests
        .iter()
        .filter(|r| r.time > now - omega && r.time <= now)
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
    let vehicles = (0..2000)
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
    let base = DispatchConfig {
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        ..Default::default()
    };
    let original = base.clone();
    let speedup = DispatchConfig {
        cache: true,
        partition: Partition::Kmeans,
        rebalancer: RebalancerKind::OneToOne,
        planner: ridepool_dispatch::config::PlannerConfig {
            pruning: Pruning::Proactive,
            ..base.planner.clone()
        },
        ..base
    };
    eprintln!(
        "synthesized day: {} requests (expected {:.0})",
        demand.requests.len(),
        rep.expected
    );
    let mut g = c.benchmark_group("epoch_manhattan_2000v_c4_omega300");
    g.sample_size(10);
    for (name, cfg) in [("original", original), ("speedup", speedup)] {
        let disp = Dispatcher::new(cfg.clone());
        let plan = disp.dispatch(&snap, o.as_ref());
        let s = &plan.stats;
        eprintln!(
            "{name}: pool {} | rv edges {} rr edges {} | trips by size {:?} | ILP {} cols x {} rows, {} | assigned {} | moves {} | search nodes {} | phases rv {:.3} rtv {:.3} ilp {:.3} rebalance {:.3} s",
            s.pool, s.rv_edges, s.rr_edges, s.trips_by_size, s.ilp_columns, s.ilp_rows, s.ilp_status, s.assigned,
            s.rebalancing_moves, s.search_nodes, s.rv_s, s.rtv_s, s.ilp_s, s.rebalance_s
        );
        let planner = Planner::new(o.as_ref(), cfg.planner.clone());
        let (rvg, _) = rv::build(&planner, &snap, &cfg, o.as_ref(), None);
        let rtvg = rtv::build(&planner, &snap, &rvg, &cfg);
        g.bench_function(format!("{name}/rv"), |b| {
            b.iter(|| rv::build(&planner, &snap, &cfg, o.as_ref(), None))
        });
        g.bench_function(format!("{name}/rtv"), |b| {
            b.iter(|| rtv::build(&planner, &snap, &rvg, &cfg))
        });
        g.bench_function(format!("{name}/ilp_and_rebalancing"), |b| {
            b.iter(|| disp.finish(&snap, o.as_ref(), &rvg, &rtvg, Default::default()))
        });
        // The cache only helps from the second epoch on, so the whole-epoch figure is a first
        // epoch for both methods.
        g.bench_function(format!("{name}/whole_epoch"), |b| {
            b.iter(|| Dispatcher::new(cfg.clone()).dispatch(&snap, o.as_ref()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
