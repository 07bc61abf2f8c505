//! The speed-ups are exact: `speedup` with PNAS rebalancing gives byte-identical
//! `requests.csv` and identical per-epoch trip sets, assignments and objectives to `original`,
//! while searching fewer planner nodes and making fewer single-request checks. The cache's
//! trips of two or more requests are exercised too: `speedup` skips RTV candidates it knows
//! to be infeasible (`rtv_known_infeasible`) and request pairs it knows to be unshareable
//! (`rr_known_unshareable`), and the trip sets and RR edges stay the same.

mod common;

use common::run_to_bytes as run;
use ridepool_dispatch::config::RebalancerKind;
use ridepool_sim::config::TechniqueOverrides;
use ridepool_sim::metrics::EpochRecord;
use ridepool_sim::{Method, Scenario, SimResult};

/// A per-epoch count summed over a run.
fn total(r: &SimResult, count: impl Fn(&EpochRecord) -> u64) -> u64 {
    r.epochs.iter().map(count).sum()
}

fn compare(base: &Scenario) {
    let orig = Scenario {
        method: Method::Original,
        ..base.clone()
    };
    let fast = Scenario {
        method: Method::Speedup,
        techniques: TechniqueOverrides {
            rebalancer: Some(RebalancerKind::Pnas),
            ..Default::default()
        },
        ..base.clone()
    };
    let (a, ab) = run(&orig);
    let (b, bb) = run(&fast);
    common::assert_same_epochs(&a, &b, "speedup vs original");
    for (x, y) in a.epochs.iter().zip(&b.epochs) {
        assert_eq!(x.trips_by_size, y.trips_by_size);
        assert!(y.rv_checks <= x.rv_checks);
        assert!(y.shipped_kmeans > 0 || y.pool == 0 || y.rv_checks == 0);
    }
    assert_eq!(ab, bb, "requests.csv differs");
    let nodes = |r: &SimResult| total(r, |e| e.search_nodes);
    let checks = |r: &SimResult| r.epochs.iter().map(|e| e.rv_checks).sum::<usize>();
    assert!(
        nodes(&b) < nodes(&a),
        "search nodes {} vs {}",
        nodes(&b),
        nodes(&a)
    );
    assert!(
        checks(&b) < checks(&a),
        "checks {} vs {}",
        checks(&b),
        checks(&a)
    );
    let skipped = |r: &SimResult| total(r, |e| e.rtv_known_infeasible);
    assert_eq!(skipped(&a), 0, "original has no cache");
    assert!(skipped(&b) > 0, "the trip cache skipped no candidate");
    let pairs = |r: &SimResult| total(r, |e| e.rr_known_unshareable);
    assert_eq!(pairs(&a), 0, "original has no cache");
    assert!(pairs(&b) > 0, "the pair cache skipped no pair");
}

#[test]
fn speedup_equals_original_on_the_default_scenario() {
    // Fewer vehicles than the default so that requests wait and the cache is exercised.
    compare(&Scenario {
        vehicles: 20,
        ..Default::default()
    });
}

#[test]
fn speedup_equals_original_on_manhattan() {
    let Some(data) = common::shared_data() else {
        return;
    };
    compare(&Scenario {
        window: "07:30-08:00".into(),
        vehicles: 150,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        ..common::manhattan(&data, "nyc-2016-01/requests_10.csv")
    });
}

/// Parties of one to three seats in vehicles of four: the load counts seats, and the
/// speed-ups stay exact. The parties matter: the same requests with one seat each are
/// dispatched differently.
#[test]
fn speedup_equals_original_with_parties_of_several_seats() {
    let base = Scenario {
        vehicles: 20,
        ..Default::default()
    };
    let inputs = ridepool_sim::load::load(&base).expect("inputs");
    let dir = tempfile::tempdir().expect("tmp");
    let write = |name: &str, seats: &dyn Fn(usize) -> u8| {
        let reqs: Vec<_> = inputs
            .demand
            .requests
            .iter()
            .enumerate()
            .map(|(i, r)| ridepool_demand::Request {
                seats: seats(i),
                ..r.clone()
            })
            .collect();
        let path = dir.path().join(name);
        ridepool_demand::write::write_node_csv(&path, &reqs, &inputs.net).expect("write");
        path
    };
    // A deterministic mix: 1, 2, 1, 3, 1, 2, ...
    let parties = write("parties.csv", &|i| [1, 2, 1, 3][i % 4]);
    let singles = write("singles.csv", &|_| 1);
    let with = |p: &std::path::Path| Scenario {
        requests: Some(p.to_path_buf()),
        ..base.clone()
    };
    compare(&with(&parties));
    let (a, bytes) = run(&with(&parties));
    let (b, _) = run(&with(&singles));
    assert!(
        String::from_utf8_lossy(&bytes).lines().nth(1).is_some(),
        "no requests"
    );
    assert!(
        a.epochs
            .iter()
            .zip(&b.epochs)
            .any(|(x, y)| x.assignment_digest != y.assignment_digest),
        "seats changed no assignment"
    );
}

/// Hourly link times (the leg rule) on Manhattan over 03:40–06:10, across three hour changes
/// at which some links get faster and others slower (on average 04:00 is a slow-down, 05:00
/// and 06:00 speed-ups): the look-ahead's lower-metric bounds, the candidate scan and the
/// cache's per-pair survival rule keep `speedup` byte-identical to `original`. No leg is
/// timed outside an epoch's resolved hours, the auditor (which times every edge by its leg's
/// hour) finds nothing, and the hours matter: the daily means dispatch differently.
#[test]
fn speedup_equals_original_under_hourly_link_times() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let base = Scenario {
        window: "03:40-06:10".into(),
        vehicles: 150,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        link_times: ridepool_sim::config::LinkTimes::Hourly,
        ..common::manhattan(&data, "nyc-2016-01/requests_10.csv")
    };
    compare(&base);
    let (hourly, hb) = run(&base);
    assert_eq!(hourly.summary.audit_violations, 0);
    assert!(hourly.epochs.iter().all(|e| e.travel_time_fallbacks == 0));
    let (_, db) = run(&Scenario {
        link_times: ridepool_sim::config::LinkTimes::Daily,
        ..base.clone()
    });
    assert_ne!(hb, db, "hourly times changed nothing");
}

/// `base` and `base` with the planner's options changed by `off`, run: every epoch the same
/// trip sets, assignment and objective, and `requests.csv` byte-identical (`what` names the
/// switch in a failure). Returns the runs (with, without).
fn same_with_and_without(
    base: &Scenario,
    what: &str,
    off: impl FnOnce(&mut ridepool_dispatch::config::PlannerConfig),
) -> (SimResult, SimResult) {
    let mut without = base.clone();
    off(&mut without.dispatch.planner);
    let (a, ab) = run(base);
    let (b, bb) = run(&without);
    common::assert_same_epochs(&a, &b, &format!("with vs without {what}"));
    assert_eq!(ab, bb, "requests.csv differs");
    (a, b)
}

/// Manhattan at ten seats over 07:30–07:45 with the 10 % sample's trips.
fn manhattan_ten_seats(data: &std::path::Path) -> Scenario {
    Scenario {
        window: "07:30-07:45".into(),
        vehicles: 150,
        capacity: 10,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        ..common::manhattan(data, "nyc-2016-01/requests_10.csv")
    }
}

/// The planner's test without the passengers on board (`PlannerConfig`'s
/// `refute_without_passengers`) changes no trip: with it and without, every epoch has the
/// same trip sets, assignment and objective and `requests.csv` is byte-identical, while it
/// refutes candidates (each then not searched, so fewer search nodes). `original` at ten
/// seats, where vehicles carry several passengers while trips of several requests are
/// searched; on Manhattan too with the shared data, under `speedup` (look-ahead and cache).
fn compare_refutation(base: &Scenario) {
    let (a, b) = same_with_and_without(base, "the test without passengers", |p| {
        p.refute_without_passengers = false
    });
    let refuted = |r: &SimResult| total(r, |e| e.rtv_refuted);
    let nodes = |r: &SimResult| total(r, |e| e.search_nodes);
    assert_eq!(refuted(&b), 0, "switched off, it refuted");
    assert!(refuted(&a) > 100, "refuted only {}", refuted(&a));
    assert!(
        nodes(&a) < nodes(&b),
        "search nodes {} vs {}",
        nodes(&a),
        nodes(&b)
    );
    eprintln!(
        "refuted {} candidates; search nodes {} instead of {}",
        refuted(&a),
        nodes(&a),
        nodes(&b)
    );
}

#[test]
fn the_test_without_passengers_changes_no_trip() {
    compare_refutation(&Scenario {
        vehicles: 20,
        capacity: 10,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        method: Method::Original,
        ..Default::default()
    });
}

#[test]
fn the_test_without_passengers_changes_no_trip_on_manhattan() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let manhattan = manhattan_ten_seats(&data);
    for method in [Method::Original, Method::Speedup] {
        compare_refutation(&Scenario {
            method,
            ..manhattan.clone()
        });
    }
}

/// The last epoch's cheapest orders taken again where they provably stay cheapest
/// (`PlannerConfig`'s `reuse_orders`, `ridepool_dispatch::reuse`) change no trip: with and
/// without, every epoch has the same trip sets, assignment and objective and `requests.csv`
/// is byte-identical, while candidates are reused (each then not searched). `original` at
/// ten seats and `speedup` at four; on Manhattan too with the shared data; with hourly
/// times the rule is not used.
fn compare_reuse(base: &Scenario, least: u64) {
    let (a, b) = same_with_and_without(base, "the last epoch's orders", |p| p.reuse_orders = false);
    let reused = |r: &SimResult| total(r, |e| e.rtv_reused);
    let nodes = |r: &SimResult| total(r, |e| e.search_nodes);
    assert_eq!(reused(&b), 0, "switched off, it reused");
    if least > 0 {
        assert!(reused(&a) >= least, "reused only {}", reused(&a));
        assert!(
            nodes(&a) < nodes(&b),
            "search nodes {} vs {}",
            nodes(&a),
            nodes(&b)
        );
    } else {
        assert_eq!(reused(&a), 0, "reused with hourly times");
    }
    eprintln!(
        "reused {} candidates; search nodes {} instead of {}",
        reused(&a),
        nodes(&a),
        nodes(&b)
    );
}

#[test]
fn the_last_epochs_orders_change_no_trip() {
    for (method, capacity) in [(Method::Original, 10), (Method::Speedup, 4)] {
        compare_reuse(
            &Scenario {
                vehicles: 20,
                capacity,
                max_wait_s: 300.0,
                max_delay_s: 600.0,
                method,
                ..Default::default()
            },
            100,
        );
    }
}

#[test]
fn the_last_epochs_orders_change_no_trip_on_manhattan() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let manhattan = manhattan_ten_seats(&data);
    for method in [Method::Original, Method::Speedup] {
        compare_reuse(
            &Scenario {
                method,
                ..manhattan.clone()
            },
            200,
        );
    }
    compare_reuse(
        &Scenario {
            link_times: ridepool_sim::config::LinkTimes::Hourly,
            ..manhattan
        },
        0,
    );
}
