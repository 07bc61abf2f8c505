//! Bringing one's own city: a CSV network and weighted points, no trips and no OD counts;
//! a scenario file with relative paths run from another working directory; plausibility
//! warnings that are reported and recorded (and refused with `--strict`).

mod common;
use common::run as ridepool;
use std::path::Path;

/// A two-way 12×12 grid of 150 m blocks in Helsinki, written as `nodes.csv` / `edges.csv`;
/// `time_scale` multiplies every travel time (1/60: a user who wrote minutes).
fn write_city(dir: &Path, time_scale: f64) {
    std::fs::create_dir_all(dir.join("net")).expect("mkdir");
    let (n, block, speed) = (12usize, 150.0, 8.0);
    let (lat0, lon0) = (60.17f64, 24.94f64);
    let dlat = block / 111_195.0;
    let dlon = block / (111_195.0 * lat0.to_radians().cos());
    let mut nodes = String::from("id,lat,lon\n");
    let mut edges = String::from("from,to,travel_time_s,length_m\n");
    let id = |r: usize, c: usize| 1000 + r * n + c;
    for r in 0..n {
        for c in 0..n {
            nodes.push_str(&format!(
                "{},{:.7},{:.7}\n",
                id(r, c),
                lat0 + r as f64 * dlat,
                lon0 + c as f64 * dlon
            ));
            for (rr, cc) in [(r, c + 1), (r + 1, c)] {
                if rr < n && cc < n {
                    let t = block / speed * time_scale;
                    edges.push_str(&format!("{},{},{t},{block}\n", id(r, c), id(rr, cc)));
                    edges.push_str(&format!("{},{},{t},{block}\n", id(rr, cc), id(r, c)));
                }
            }
        }
    }
    std::fs::write(dir.join("net/nodes.csv"), nodes).expect("nodes");
    std::fs::write(dir.join("net/edges.csv"), edges).expect("edges");
    let mut pts = String::from("id,lat,lon,weight\n");
    for (i, (r, c, w)) in [
        (1, 1, 5000),
        (2, 9, 1200),
        (9, 3, 800),
        (10, 10, 3000),
        (6, 6, 2500),
    ]
    .into_iter()
    .enumerate()
    {
        pts.push_str(&format!(
            "{},{:.7},{:.7},{w}\n",
            i + 1,
            lat0 + r as f64 * dlat,
            lon0 + c as f64 * dlon
        ));
    }
    std::fs::write(dir.join("centres.csv"), pts).expect("points");
}

const SCENARIO: &str = r#"
network = "net"
window = "08:00-08:30"
vehicles = 30
method = "speedup"
[demand]
kind = "gravity"
points = "centres.csv"
total = 300
"#;

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).expect("summary"))
        .expect("json")
}

#[test]
fn gravity_demand_for_a_city_without_trips_or_od_runs_from_any_working_directory() {
    let root = tempfile::tempdir().expect("tmp");
    let city = root.path().join("city");
    write_city(&city, 1.0);
    std::fs::write(city.join("scenario.toml"), SCENARIO).expect("scenario");

    // From the parent folder: the scenario's paths resolve against its own folder.
    let (code, _, err) = ridepool(
        root.path(),
        &[
            "simulate",
            "--config",
            "city/scenario.toml",
            "--out",
            "out_a",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let s = summary(&root.path().join("out_a"));
    let n = s["n_requests"].as_f64().expect("n");
    // Poisson with mean 300: 5 standard deviations either side.
    assert!((n - 300.0).abs() < 5.0 * 300f64.sqrt(), "{n} requests");
    assert_eq!(s["audit_violations"], 0);
    assert_eq!(s["warnings"], serde_json::json!([]), "{err}");
    assert_eq!(s["scenario"]["demand"]["kind"], "gravity");
    assert!(s["version"].as_str().is_some_and(|v| !v.is_empty()));

    // From inside the city folder: the same requests, byte for byte.
    let (code, _, err) = ridepool(
        &city,
        &["simulate", "--config", "scenario.toml", "--out", "out_b"],
    );
    assert_eq!(code, 0, "{err}");
    let a = std::fs::read(root.path().join("out_a/requests.csv")).expect("a");
    let b = std::fs::read(city.join("out_b/requests.csv")).expect("b");
    assert_eq!(a, b);

    // A missing file is named with its key and resolved path.
    std::fs::write(
        city.join("broken.toml"),
        SCENARIO.replace("centres.csv", "nope.csv"),
    )
    .expect("broken");
    let (code, _, err) = ridepool(
        root.path(),
        &["simulate", "--config", "city/broken.toml", "--out", "out_c"],
    );
    assert_ne!(code, 0);
    assert!(
        err.contains("`demand.points`") && err.contains("city/nope.csv: no such file"),
        "{err}"
    );
}

#[test]
fn implausible_units_are_reported_and_recorded_and_refused_when_strict() {
    let root = tempfile::tempdir().expect("tmp");
    write_city(root.path(), 1.0 / 60.0);
    std::fs::write(root.path().join("scenario.toml"), SCENARIO).expect("scenario");
    let (code, _, err) = ridepool(
        root.path(),
        &["simulate", "--config", "scenario.toml", "--out", "out"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning:") && err.contains("times in minutes"),
        "{err}"
    );
    let s = summary(&root.path().join("out"));
    let w = s["warnings"].as_array().expect("warnings");
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].as_str().is_some_and(|m| m.contains("edges.csv")));
    let (code, _, err) = ridepool(
        root.path(),
        &[
            "simulate",
            "--config",
            "scenario.toml",
            "--strict",
            "--out",
            "out_strict",
        ],
    );
    assert_ne!(code, 0);
    assert!(
        err.contains("strict") && err.contains("times in minutes"),
        "{err}"
    );
}

#[test]
fn network_route_reports_time_length_and_path() {
    let root = tempfile::tempdir().expect("tmp");
    write_city(root.path(), 1.0);
    // Corner to corner along the grid: 22 blocks of 150 m at 8 m/s.
    let (code, out, err) = ridepool(
        root.path(),
        &[
            "network", "route", "net", "--from", "1000", "--to", "1143", "--json",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["time_s"].as_f64(), Some(22.0 * 18.75));
    assert_eq!(v["length_m"].as_f64(), Some(22.0 * 150.0));
    assert_eq!(v["nodes"].as_array().map(Vec::len), Some(23));
    // The same from snapped coordinates of those corners.
    let (code, out, err) = ridepool(
        root.path(),
        &[
            "network",
            "route",
            "net",
            "--from",
            "60.17,24.94",
            "--to",
            "60.1848,24.9697",
            "--json",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let w: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(w["from"], 1000);
    assert_eq!(w["to"], 1143);
    // A node that is not in the network is an error naming it.
    let (code, _, err) = ridepool(
        root.path(),
        &["network", "route", "net", "--from", "7", "--to", "1143"],
    );
    assert_ne!(code, 0);
    assert!(err.contains("node 7 is not in the network"), "{err}");
}
