//! The travel-time backends are exact, so the dispatch cannot tell them apart: the
//! elimination-tree CCH gives byte-identical runs to the all-pairs table (every epoch's trip
//! set, assignment and objective, and `requests.csv`), and stays deterministic across thread
//! counts.

use ridepool_network::oracle::Backend;
use ridepool_sim::{load, output, Method, Scenario, SimResult};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn run(s: &Scenario, threads: usize) -> (SimResult, Vec<u8>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| {
        let inputs = load::load(s).expect("inputs");
        assert_eq!(inputs.oracle.backend(), s.oracle.to_string());
        let res =
            ridepool_sim::simulate(s, &inputs, &AtomicBool::new(false), &mut |_| {}).expect("run");
        assert_eq!(res.summary.audit_violations, 0, "{:?}", res.audit_messages);
        let dir = tempfile::tempdir().expect("tmp");
        output::write(dir.path(), &res).expect("write");
        let bytes = std::fs::read(dir.path().join("requests.csv")).expect("read");
        (res, bytes)
    })
}

fn assert_same_dispatch(a: &(SimResult, Vec<u8>), b: &(SimResult, Vec<u8>), what: &str) {
    assert_eq!(a.0.epochs.len(), b.0.epochs.len());
    for (x, y) in a.0.epochs.iter().zip(&b.0.epochs) {
        assert_eq!(
            x.trips_digest, y.trips_digest,
            "{what}: trips at {}",
            x.time_s
        );
        assert_eq!(
            x.assignment_digest, y.assignment_digest,
            "{what}: assignment at {}",
            x.time_s
        );
        assert_eq!(
            x.objective.to_bits(),
            y.objective.to_bits(),
            "{what}: objective"
        );
    }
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
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if !data.join("manhattan").is_dir() {
        eprintln!("skipped: {} not present", data.display());
        return;
    }
    let s = Scenario {
        network: data.join("manhattan").to_string_lossy().into_owned(),
        // Dense enough that equal-time paths occur (whole-second link times): with an
        // arbitrary tie-break instead of the canonical path this run differed at line 530.
        requests: Some(data.join("nyc-2016-01/requests_20.csv")),
        window: "07:30-08:00".into(),
        vehicles: 2000,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        method: Method::Speedup,
        ..Default::default()
    };
    let table = run(&with_oracle(&s, Backend::Matrix), 2);
    let cch = run(&with_oracle(&s, Backend::Cch), 2);
    assert_same_dispatch(&table, &cch, "manhattan cch vs matrix");
}
