//! The travel-time backends are exact, so the dispatch cannot tell them apart: the
//! elimination-tree CCH gives byte-identical runs to the all-pairs table (every epoch's trip
//! set, assignment and objective, and `requests.csv`), and stays deterministic across thread
//! counts.

mod common;

use ridepool_network::oracle::Backend;
use ridepool_sim::{Method, Scenario, SimResult};

/// The run of `s` on a pool of `threads` threads, checking it used the backend asked for.
fn run(s: &Scenario, threads: usize) -> (SimResult, Vec<u8>) {
    let out = common::run_to_bytes_on(s, threads);
    assert_eq!(out.0.summary.oracle, s.oracle.to_string());
    out
}

fn assert_same_dispatch(a: &(SimResult, Vec<u8>), b: &(SimResult, Vec<u8>), what: &str) {
    common::assert_same_epochs(&a.0, &b.0, what);
    assert_eq!(a.1, b.1, "{what}: requests.csv differs");
    assert!(a.0.summary.n_served > 0);
}

fn with_oracle(s: &Scenario, oracle: Backend) -> Scenario {
    Scenario {
        oracle,
        ..s.clone()
    }
}

#[test]
fn cch_equals_the_table_on_a_grid_across_thread_counts() {
    let s = Scenario {
        network: "grid:30x30,block=150,speed=8,oneway=alternating,jitter=0.2,seed=3".into(),
        vehicles: 60,
        window: "08:00-08:15".into(),
        method: Method::Speedup,
        ..Default::default()
    };
    let table = run(&with_oracle(&s, Backend::Matrix), 2);
    let cch1 = run(&with_oracle(&s, Backend::Cch), 1);
    let cch2 = run(&with_oracle(&s, Backend::Cch), 2);
    assert_same_dispatch(&table, &cch2, "cch vs matrix");
    assert_same_dispatch(&cch1, &cch2, "cch 1 vs 2 threads");
}

#[test]
fn cch_equals_the_table_on_manhattan() {
    let Some(data) = common::shared_data() else {
        return;
    };
    // Dense enough that equal-time paths occur (whole-second link times): with an arbitrary
    // tie-break instead of the canonical path this run differed at line 530.
    let s = Scenario {
        window: "07:30-08:00".into(),
        vehicles: 2000,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        method: Method::Speedup,
        ..common::manhattan(&data, "nyc-2016-01/requests_20.csv")
    };
    let table = run(&with_oracle(&s, Backend::Matrix), 2);
    let cch = run(&with_oracle(&s, Backend::Cch), 2);
    assert_same_dispatch(&table, &cch, "manhattan cch vs matrix");
}

/// Under hourly link times each hour gets its own oracle of the backend asked for: the CCH's
/// hours give the same dispatch as the tables', byte for byte (Manhattan across 05:00).
#[test]
fn cch_equals_the_table_under_hourly_link_times() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let s = Scenario {
        window: "04:40-05:20".into(),
        vehicles: 150,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        method: Method::Speedup,
        link_times: ridepool_sim::config::LinkTimes::Hourly,
        ..common::manhattan(&data, "nyc-2016-01/requests_10.csv")
    };
    let table = common::run_to_bytes(&with_oracle(&s, Backend::Matrix));
    let cch = common::run_to_bytes(&with_oracle(&s, Backend::Cch));
    assert_eq!(table.0.summary.oracle, "matrix (hourly)");
    assert_eq!(cch.0.summary.oracle, "cch (hourly)");
    assert!(
        cch.0.summary.hourly_oracle_builds >= 2,
        "two hours built during the run"
    );
    assert_same_dispatch(&table, &cch, "cch vs matrix, hourly");
}
