//! The speed-ups are exact: `speedup` with PNAS rebalancing gives byte-identical
//! `requests.csv` and identical per-epoch trip sets, assignments and objectives to `original`,
//! while searching fewer planner nodes and making fewer single-request checks.

use ridepool_dispatch::config::RebalancerKind;
use ridepool_sim::config::TechniqueOverrides;
use ridepool_sim::{load, output, Method, Scenario};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn run(s: &Scenario) -> (ridepool_sim::SimResult, Vec<u8>) {
    let inputs = load::load(s).expect("inputs");
    let res =
        ridepool_sim::simulate(s, &inputs, &AtomicBool::new(false), &mut |_| {}).expect("run");
    assert_eq!(res.summary.audit_violations, 0, "{:?}", res.audit_messages);
    let dir = tempfile::tempdir().expect("tmp");
    output::write(dir.path(), &res).expect("write");
    let bytes = std::fs::read(dir.path().join("requests.csv")).expect("read");
    (res, bytes)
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
    assert_eq!(a.epochs.len(), b.epochs.len());
    for (x, y) in a.epochs.iter().zip(&b.epochs) {
        assert_eq!(
            x.trips_digest, y.trips_digest,
            "trip sets differ at {}",
            x.time_s
        );
        assert_eq!(
            x.assignment_digest, y.assignment_digest,
            "assignment differs at {}",
            x.time_s
        );
        assert_eq!(
            x.objective.to_bits(),
            y.objective.to_bits(),
            "objective differs at {}",
            x.time_s
        );
        assert_eq!(x.trips_by_size, y.trips_by_size);
        assert!(y.rv_checks <= x.rv_checks);
        assert!(y.shipped_kmeans > 0 || y.pool == 0 || y.rv_checks == 0);
    }
    assert_eq!(ab, bb, "requests.csv differs");
    let nodes = |r: &ridepool_sim::SimResult| r.epochs.iter().map(|e| e.search_nodes).sum::<u64>();
    let checks = |r: &ridepool_sim::SimResult| r.epochs.iter().map(|e| e.rv_checks).sum::<usize>();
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
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if !data.join("manhattan").is_dir() {
        eprintln!("skipped: {} not present", data.display());
        return;
    }
    compare(&Scenario {
        network: data.join("manhattan").to_string_lossy().into_owned(),
        requests: Some(data.join("nyc-2016-01/requests_10.csv")),
        window: "07:30-08:00".into(),
        vehicles: 150,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        ..Default::default()
    });
}
