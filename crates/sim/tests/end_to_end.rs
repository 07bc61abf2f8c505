//! End-to-end simulations with the auditor on: the embedded default scenario, a real-data
//! window on Manhattan, and determinism across thread counts.

mod common;

use common::simulate as run;
use ridepool_sim::{load, output, Scenario};

fn check(res: &ridepool_sim::SimResult) {
    let s = &res.summary;
    assert!(s.audited && s.complete);
    assert_eq!(s.audit_violations, 0, "{:?}", res.audit_messages);
    assert_eq!(s.n_served + s.n_rejected, s.n_requests);
    assert_eq!(s.ilp_fallbacks, 0);
    assert!(res.epochs.iter().all(|e| e.lost_assigned == 0));
    assert!(res.epochs.iter().all(|e| e.lost_trips == 0));
}

/// Ten-seat vehicles carry routes longer than the exhaustive search's 12 stops, which the
/// insertion heuristic plans, and it can miss every order of a trip a vehicle is driving
/// (typically after a pickup, when it plans the rest anew from the passengers' drop-offs).
/// The planner keeps the vehicle's own order as a candidate (`VehicleState::planned`), so
/// every vehicle's assigned requests stay a trip of its own in every epoch (`lost_trips`)
/// and the assignment ILP always has a solution (no greedy fallback). Without the kept order
/// (`kept_order` answering `None`) this run lost a trip in 2 epochs, and in both no other
/// vehicle could take one of its requests: 2 greedy fallbacks.
#[test]
fn ten_seat_vehicles_keep_the_trips_they_drive() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let res = run(&Scenario {
        window: "07:00-09:00".into(),
        vehicles: 60,
        capacity: 10,
        max_wait_s: 420.0,
        max_delay_s: 840.0,
        method: ridepool_sim::Method::Speedup,
        ..common::manhattan(&data, "nyc-2016-01/requests_20.csv")
    });
    check(&res);
    // The fullest vehicle of any epoch (`occupancy` counts vehicles by seats taken).
    let fullest = res
        .epochs
        .iter()
        .filter_map(|e| {
            let counts: Vec<&str> = e.occupancy.split(';').collect();
            counts.iter().rposition(|n| *n != "0")
        })
        .max();
    assert!(
        fullest >= Some(8),
        "the fullest vehicle carried {fullest:?}"
    );
}

#[test]
fn default_scenario_is_clean() {
    let res = run(&Scenario::default());
    check(&res);
    assert!(res.summary.n_requests > 200);
    assert!(
        res.summary.service_rate > 0.5,
        "{}",
        res.summary.service_rate
    );
    assert!(
        res.summary.mean_occupancy > 1.0,
        "pooling happens: {}",
        res.summary.mean_occupancy
    );
    // Epoch-time figures cover the request window; the drain epochs after it are excluded.
    let end = load::load(&Scenario::default())
        .expect("inputs")
        .window
        .end
        .as_secs_f64();
    let in_window: Vec<f64> = res
        .epochs
        .iter()
        .filter(|e| e.time_s < end)
        .map(|e| e.epoch_s)
        .collect();
    assert!(
        in_window.len() < res.epochs.len(),
        "the run drains after the window"
    );
    let mean = in_window.iter().sum::<f64>() / in_window.len() as f64;
    assert!((res.summary.mean_epoch_s.expect("epochs") - mean).abs() < 1e-12);
    let max = in_window.iter().copied().reduce(f64::max);
    assert_eq!(res.summary.max_epoch_s, max);
}

#[test]
fn same_seed_same_bytes_across_thread_counts() {
    let s = Scenario {
        vehicles: 25,
        window: "08:00-08:10".into(),
        ..Default::default()
    };
    let bytes = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let res = pool.install(|| run(&s));
        check(&res);
        let dir = tempfile::tempdir().expect("tmp");
        output::write(dir.path(), &res).expect("write");
        (
            std::fs::read(dir.path().join("requests.csv")).expect("read"),
            res.summary,
        )
    };
    let (a, sa) = bytes(1);
    let (b, sb) = bytes(2);
    assert_eq!(a, b, "requests.csv differs between 1 and 2 threads");
    assert_eq!(
        (sa.n_served, sa.vehicle_km.to_bits()),
        (sb.n_served, sb.vehicle_km.to_bits())
    );
    let (c, _) = {
        let other = Scenario {
            seed: 2,
            ..s.clone()
        };
        let res = run(&other);
        let dir = tempfile::tempdir().expect("tmp");
        output::write(dir.path(), &res).expect("write");
        (
            std::fs::read(dir.path().join("requests.csv")).expect("read"),
            (),
        )
    };
    assert_ne!(a, c, "another seed gives another day");
}

#[test]
fn manhattan_real_data_window_is_clean() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let s = Scenario {
        window: "07:30-07:50".into(),
        vehicles: 150,
        max_wait_s: 120.0,
        max_delay_s: 240.0,
        ..common::manhattan(&data, "nyc-2016-01/requests_10.csv")
    };
    let res = run(&s);
    check(&res);
    assert!(res.summary.n_requests > 300, "{}", res.summary.n_requests);
    assert!(res.summary.n_served > 100);
}

#[test]
fn recording_trajectories_changes_nothing_in_the_run() {
    let base = Scenario {
        method: ridepool_sim::Method::Speedup,
        vehicles: 60,
        max_wait_s: 120.0,
        max_delay_s: 240.0,
        ..Scenario::default()
    };
    let (plain, a) = common::run_to_bytes(&base);
    let (traced, b) = common::run_to_bytes(&Scenario {
        trajectories: true,
        ..base.clone()
    });
    assert!(plain.trajectories.is_none());
    let t = traced.trajectories.as_ref().expect("trajectories");
    assert!(!t.legs.is_empty() && !t.plans.is_empty());
    assert_eq!(a, b, "requests.csv with and without trajectories");
    common::assert_same_epochs(&plain, &traced, "trajectories on/off");
}

/// Hourly link times are as deterministic as daily ones: Manhattan across 05:00, one thread
/// against two, byte-identical `requests.csv`.
#[test]
fn hourly_times_same_bytes_across_thread_counts() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let s = Scenario {
        window: "04:45-05:15".into(),
        vehicles: 100,
        method: ridepool_sim::Method::Speedup,
        link_times: ridepool_sim::config::LinkTimes::Hourly,
        ..common::manhattan(&data, "nyc-2016-01/requests_10.csv")
    };
    let bytes = |threads: usize| {
        let (res, bytes) = common::run_to_bytes_on(&s, threads);
        check(&res);
        bytes
    };
    assert_eq!(
        bytes(1),
        bytes(2),
        "requests.csv differs between 1 and 2 threads"
    );
}

/// A whole weekday with hourly link times keeps every promise. Across 24 hour changes a
/// vehicle's passengers-only route sometimes misses a deadline that its route with an
/// assigned pickup keeps (removing the pickup moves later legs into an earlier, slower hour);
/// such a vehicle must keep a trip. Before that rule this day had one late drop-off (a
/// request dropped 6 s after its deadline at 08:00:50).
#[test]
fn a_whole_hourly_day_keeps_every_promise() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let s = Scenario {
        window: "00:00-24:00".into(),
        vehicles: 400,
        capacity: 4,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        method: ridepool_sim::Method::Speedup,
        link_times: ridepool_sim::config::LinkTimes::Hourly,
        ..common::manhattan(&data, "nyc-2016-01/requests_20.csv")
    };
    let res = run(&s);
    check(&res);
    assert_eq!(res.summary.audit_violations, 0, "{:?}", res.audit_messages);
    assert!(
        res.epochs.iter().any(|e| e.infeasible_base > 0),
        "the day never put a vehicle in that position"
    );
    assert_eq!(res.summary.hourly_oracle_builds, 24);
}
