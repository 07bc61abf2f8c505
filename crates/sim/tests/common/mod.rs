//! Shared by the simulation tests: the real-data directory, the small scenario stepped by the
//! live and hook tests, running a scenario to its `requests.csv` bytes, and comparing two
//! runs' dispatch epoch by epoch.
#![allow(dead_code)] // each test crate uses a part

use ridepool_sim::{load, output, Scenario, SimResult};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// `../shared/data` when it holds the Manhattan network; `None` (with a note) otherwise.
pub fn shared_data() -> Option<PathBuf> {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if data.join("manhattan").is_dir() {
        Some(data)
    } else {
        eprintln!("skipped: {} not present", data.display());
        None
    }
}

/// A Manhattan scenario on `data`'s network with trips from `data/<requests>`; the rest of the
/// embedded default scenario's values, to be overridden.
pub fn manhattan(data: &std::path::Path, requests: &str) -> Scenario {
    Scenario {
        network: data.join("manhattan").to_string_lossy().into_owned(),
        requests: Some(data.join(requests)),
        ..Default::default()
    }
}

/// The small scenario the live and hook tests step through: the default city, 60 vehicles,
/// the speed-up method, Ω/Δ 120/240 s.
pub fn small_speedup() -> Scenario {
    Scenario {
        method: ridepool_sim::Method::Speedup,
        vehicles: 60,
        max_wait_s: 120.0,
        max_delay_s: 240.0,
        ..Scenario::default()
    }
}

/// `s`'s inputs, dispatcher and run parameters, for a loop to step.
pub fn prepare(
    s: &Scenario,
) -> (
    load::Loaded,
    ridepool_dispatch::Dispatcher,
    ridepool_sim::RunParams,
) {
    let inputs = load::load(s).expect("inputs");
    let d = ridepool_sim::dispatcher_for(s, &inputs).expect("dispatcher");
    let p = ridepool_sim::run_params(s, &inputs).expect("params");
    (inputs, d, p)
}

/// Loads and simulates `s` with no interruption.
pub fn simulate(s: &Scenario) -> SimResult {
    let inputs = load::load(s).expect("inputs");
    ridepool_sim::simulate(s, &inputs, &AtomicBool::new(false), &mut |_| {}).expect("run")
}

/// [`simulate`], asserting a clean audit, with the bytes of the `requests.csv` it writes.
pub fn run_to_bytes(s: &Scenario) -> (SimResult, Vec<u8>) {
    let res = simulate(s);
    assert_eq!(res.summary.audit_violations, 0, "{:?}", res.audit_messages);
    let dir = tempfile::tempdir().expect("tmp");
    output::write(dir.path(), &res).expect("write");
    let bytes = std::fs::read(dir.path().join("requests.csv")).expect("read");
    (res, bytes)
}

/// [`run_to_bytes`] on a pool of `threads` threads.
pub fn run_to_bytes_on(s: &Scenario, threads: usize) -> (SimResult, Vec<u8>) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
        .install(|| run_to_bytes(s))
}

/// The two runs made the same dispatch: as many epochs, each with the same trip set,
/// assignment and objective (`what` names the comparison in failures).
pub fn assert_same_epochs(a: &SimResult, b: &SimResult, what: &str) {
    assert_eq!(a.epochs.len(), b.epochs.len(), "{what}: epochs");
    for (x, y) in a.epochs.iter().zip(&b.epochs) {
        assert_eq!(
            x.trips_digest, y.trips_digest,
            "{what}: trip sets differ at {}",
            x.time_s
        );
        assert_eq!(
            x.assignment_digest, y.assignment_digest,
            "{what}: assignment differs at {}",
            x.time_s
        );
        assert_eq!(
            x.objective.to_bits(),
            y.objective.to_bits(),
            "{what}: objective differs at {}",
            x.time_s
        );
    }
}
