//! One dispatch epoch at paper scale, phase by phase, Original against Speed-up on the same
//! snapshot in the same process. The snapshot is a real mid-run state: Manhattan, a
//! synthesized Monday (116,000 requests over 06:00–12:00), 2,000 vehicles of 4 seats,
//! Ω/Δ = 300/600 s, simulated with `original` from 08:00 and captured at 08:06 (passengers on
//! board, requests assigned earlier in the pool). Skips itself when `../shared/data` is absent.
//! A second group does the same on the full-day scenario's 18:00 peak ([`peak`]).
//! Run: `cargo bench -p ridepool-sim --bench epoch`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use ridepool_dispatch::assign::decompose::Decomposing;
use ridepool_dispatch::assign::highs_solver::HighsStockSolver;
use ridepool_dispatch::planner::Planner;
use ridepool_dispatch::{rtv, rv, Dispatcher, Snapshot};
use ridepool_network::Seconds;
use ridepool_sim::config::DemandSpec;
use ridepool_sim::{load, Method, Scenario};
use std::path::Path;
use std::time::Instant;

/// `base`'s inputs and the dispatcher's input at `at`, simulated from the window's start.
fn capture(base: &Scenario, at: Seconds) -> (load::Loaded, Snapshot) {
    let inputs = load::load(base).expect("inputs");
    let t = Instant::now();
    let snap = ridepool_sim::capture(base, &inputs, at)
        .expect("warm-up")
        .expect("captured snapshot");
    eprintln!(
        "warm-up {:.1} s; snapshot at {at}: {} requests in the pool, {} vehicles with passengers",
        t.elapsed().as_secs_f64(),
        snap.requests.len(),
        snap.vehicles
            .iter()
            .filter(|v| !v.onboard.is_empty())
            .count()
    );
    (inputs, snap)
}

fn bench(c: &mut Criterion) {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if !data.join("manhattan").is_dir() {
        eprintln!("skipped: {} not present", data.display());
        return;
    }
    let d = |p: &str| data.join(p);
    let base = Scenario {
        network: d("manhattan").to_string_lossy().into_owned(),
        demand: DemandSpec::Zones {
            zones: d("nyc-2018-zones/taxi_zones.geojson"),
            od: d("nyc-2018-zones/od_counts_15min.csv"),
            weekday: "mon".into(),
            total: Some(116_000.0),
            scale: None,
            day_window: Some("06:00-12:00".into()),
        },
        window: "08:00-08:07".into(),
        vehicles: 2000,
        capacity: 4,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        audit: false,
        ..Default::default()
    };
    let (inputs, snap) = capture(&base, Seconds::new(8 * 3600 + 360));
    let (from, to) = snap.horizon();
    let times = inputs.times.view(from, to);
    let o = &times;
    let mut g = c.benchmark_group("epoch_manhattan_2000v_c4_omega300");
    g.sample_size(10);
    for method in [Method::Original, Method::Speedup] {
        let s = Scenario {
            method,
            ..base.clone()
        };
        let cfg = s.dispatch_config().expect("config");
        let name = method.to_string();
        let plan = Dispatcher::new(cfg.clone(), None)
            .expect("dispatcher")
            .dispatch(&snap, o);
        let st = &plan.stats;
        eprintln!(
            "{name}: pool {} | candidates {} | rv edges {} rr edges {} | trips by size {:?} | ILP {} cols x {} rows, {} | assigned {} | moves {} | search nodes {} | rv {:.3} s rtv {:.3} s ilp {:.3} s rebalance {:.4} s | {:.0} planner checks/s in RV",
            st.pool, st.rv_candidates, st.rv_edges, st.rr_edges, st.trips_by_size, st.ilp_columns, st.ilp_rows,
            st.ilp_status, st.assigned, st.rebalancing_moves, st.search_nodes, st.rv_s, st.rtv_s, st.ilp_s,
            st.rebalance_s, st.rv_checks as f64 / st.rv_s.max(1e-9)
        );
        let planner = Planner::new(o, cfg.tuning.planner.clone(), cfg.techniques.pruning);
        let (rvg, _) = rv::build(&planner, &snap, &cfg, None);
        let rtvg = rtv::build(&planner, &snap, &rvg, &cfg, None);
        let disp = Dispatcher::new(cfg.clone(), None).expect("dispatcher");
        g.bench_function(format!("{name}/rv"), |b| {
            b.iter(|| rv::build(&planner, &snap, &cfg, None))
        });
        g.bench_function(format!("{name}/rtv"), |b| {
            b.iter(|| rtv::build(&planner, &snap, &rvg, &cfg, None))
        });
        g.bench_function(format!("{name}/ilp_and_rebalancing"), |b| {
            b.iter(|| disp.finish(&snap, o, &rvg, &rtvg, Default::default()))
        });
    }
    g.finish();
}

/// The full-day scenario's evening peak (`experiments/scenarios/nyc-full-day.toml`: 3,000
/// vehicles of 4 seats, the synthesized Monday at its own scale, Ω/Δ 300/600, Speed-up),
/// simulated from 17:00 and captured at 18:00; each phase on that snapshot, and the ILP with
/// the stock solver (HiGHS's default MIP settings, multi-vehicle components merged) against
/// the current one.
fn peak(c: &mut Criterion) {
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/scenarios/nyc-full-day.toml");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if !data.join("manhattan").is_dir() {
        eprintln!("skipped: {} not present", data.display());
        return;
    }
    let base = Scenario {
        window: "17:00-18:01".into(),
        audit: false,
        ..Scenario::from_file(&file).expect("scenario")
    };
    let (inputs, snap) = capture(&base, Seconds::new(18 * 3600));
    let (from, to) = snap.horizon();
    let times = inputs.times.view(from, to);
    let o = &times;
    let cfg = base.dispatch_config().expect("config");
    let planner = Planner::new(o, cfg.tuning.planner.clone(), cfg.techniques.pruning);
    let (rvg, _) = rv::build(&planner, &snap, &cfg, None);
    let rtvg = rtv::build(&planner, &snap, &rvg, &cfg, None);
    let current = Dispatcher::new(cfg.clone(), None).expect("dispatcher");
    let stock = Dispatcher::with_solver(
        cfg.clone(),
        None,
        Box::new(Decomposing::merged(HighsStockSolver)),
    )
    .expect("dispatcher");
    for (name, d) in [("current", &current), ("stock", &stock)] {
        let st = d.finish(&snap, o, &rvg, &rtvg, Default::default()).stats;
        eprintln!(
            "{name}: ILP {} cols x {} rows, objective {:.3}, {} | ilp {:.3} s",
            st.ilp_columns, st.ilp_rows, st.objective, st.ilp_status, st.ilp_s
        );
    }
    let mut g = c.benchmark_group("epoch_nyc_full_day_1800_3000v_c4_omega300");
    g.sample_size(10);
    g.bench_function("speedup/candidates", |b| {
        b.iter(|| rv::candidates(&snap, o, &cfg))
    });
    g.bench_function("speedup/rv", |b| {
        b.iter(|| rv::build(&planner, &snap, &cfg, None))
    });
    g.bench_function("speedup/rtv", |b| {
        b.iter(|| rtv::build(&planner, &snap, &rvg, &cfg, None))
    });
    g.bench_function("speedup/ilp_and_rebalancing", |b| {
        b.iter(|| current.finish(&snap, o, &rvg, &rtvg, Default::default()))
    });
    g.bench_function("speedup/ilp_stock_solver", |b| {
        b.iter(|| stock.finish(&snap, o, &rvg, &rtvg, Default::default()))
    });
    g.finish();
}

criterion_group!(benches, bench, peak);
criterion_main!(benches);
