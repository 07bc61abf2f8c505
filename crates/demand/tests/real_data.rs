//! Demand on the real data in `../shared/data` (each test skips itself when it is absent).

use ridepool_demand::history::HistoryModel;
use ridepool_demand::synth::{synthesize, OdTable, SynthOptions};
use ridepool_demand::trips::{read_trips, ImportOptions};
use ridepool_demand::zones::ZoneMap;
use ridepool_demand::{cluster::NodeClusters, write, TimeWindow};
use ridepool_network::snap::Snapper;
use ridepool_network::{import, RoadNetwork, Seconds};
use std::path::{Path, PathBuf};

fn data(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("skipped: {} not present", p.display());
        None
    }
}

fn manhattan() -> Option<RoadNetwork> {
    let dir = data("manhattan")?;
    Some(
        import::load(dir.to_str().expect("utf8"), &Default::default())
            .expect("manhattan")
            .0,
    )
}

#[test]
fn requests_20_every_row_accounted_for() {
    let (Some(net), Some(file)) = (manhattan(), data("nyc-2016-01/requests_20.csv")) else {
        return;
    };
    let snapper = Snapper::new(&net, 250.0);
    let d = read_trips(&file, &net, &snapper, &ImportOptions::default()).expect("reads");
    assert_eq!(d.report.rows_read, 80_211);
    assert!(d.report.balanced(), "{}", d.report);
    assert_eq!(d.report.kept as usize, d.requests.len());
    assert!(d.requests.len() > 75_000, "{}", d.report);
    assert!(d.requests.windows(2).all(|w| w[0].time <= w[1].time));
    assert!(d
        .requests
        .iter()
        .enumerate()
        .all(|(i, r)| r.id.idx() == i && r.origin != r.destination));
    // A window and a sample keep the books balanced too, and sampling is seeded.
    let opts = ImportOptions {
        window: Some(TimeWindow::parse("07:00-09:00").expect("window")),
        sample: Some(0.5),
        seed: 3,
        ..Default::default()
    };
    let a = read_trips(&file, &net, &snapper, &opts).expect("reads");
    let b = read_trips(&file, &net, &snapper, &opts).expect("reads");
    assert!(a.report.balanced());
    assert_eq!(a.requests, b.requests);
    assert!(a
        .requests
        .iter()
        .all(|r| opts.window.expect("w").contains(r.time)));
    let c = read_trips(
        &file,
        &net,
        &snapper,
        &ImportOptions {
            seed: 4,
            ..opts.clone()
        },
    )
    .expect("reads");
    assert_ne!(a.requests, c.requests);
}

/// Source shares per hour straight from the OD file (an independent reading of it).
fn source_hour_shares(od: &Path) -> [f64; 6] {
    let text = std::fs::read_to_string(od).expect("od");
    let mut h = [0.0; 6];
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (dow, slot, n): (u32, u32, f64) = (
            f[0].parse().expect("dow"),
            f[1].parse().expect("slot"),
            f[4].parse().expect("n"),
        );
        if dow == 0 && (24..48).contains(&slot) {
            h[((slot - 24) / 4) as usize] += n;
        }
    }
    let total: f64 = h.iter().sum();
    h.map(|x| x / total)
}

#[test]
fn synthesized_monday_morning_matches_the_source() {
    let (Some(net), Some(zones_p), Some(od_p)) = (
        manhattan(),
        data("nyc-2018-zones/taxi_zones.geojson"),
        data("nyc-2018-zones/od_counts_15min.csv"),
    ) else {
        return;
    };
    let zones = ZoneMap::read(&zones_p, &net).expect("zones");
    let od = OdTable::read(&od_p, 0).expect("od");
    let window = TimeWindow::parse("06:00-12:00").expect("window");
    let opts = SynthOptions {
        window,
        total: Some(116_000.0),
        scale: None,
        seed: 11,
    };
    let (a, rep) = synthesize(&od, &zones, &opts).expect("synth");
    let n = a.requests.len() as f64;
    assert!((n - 116_000.0).abs() / 116_000.0 < 0.01, "{n} requests");
    assert!((rep.expected - 116_000.0).abs() < 1e-6);
    assert!(a.report.balanced());
    // Hourly shares: each hour holds ~19k requests, so the Poisson noise of a share is about
    // sqrt(19k)/116k = 0.0012; zones without nodes could shift mass too (none here). A
    // tolerance of 0.006 is five standard deviations.
    let src = source_hour_shares(&od_p);
    let mut got = [0.0; 6];
    for r in &a.requests {
        got[((r.time.millis() / 1000 - 6 * 3600) / 3600) as usize] += 1.0 / n;
    }
    for h in 0..6 {
        assert!(
            (got[h] - src[h]).abs() < 0.006,
            "hour {}: {} vs {}",
            6 + h,
            got[h],
            src[h]
        );
    }
    // Same seed: identical file; other seed: different.
    let dir = tempfile::tempdir().expect("tmp");
    let write_day = |seed: u64, name: &str| {
        let (d, _) = synthesize(
            &od,
            &zones,
            &SynthOptions {
                seed,
                ..opts.clone()
            },
        )
        .expect("synth");
        let p = dir.path().join(name);
        write::write_node_csv(&p, &d.requests, &net).expect("write");
        std::fs::read(p).expect("read")
    };
    let f1 = write_day(11, "a.csv");
    let f2 = write_day(11, "b.csv");
    let f3 = write_day(12, "c.csv");
    assert_eq!(f1, f2);
    assert_ne!(f1, f3);
    // The written file reads back as the same requests.
    let snapper = Snapper::new(&net, 250.0);
    let back = read_trips(
        &dir.path().join("a.csv"),
        &net,
        &snapper,
        &ImportOptions::default(),
    )
    .expect("reads");
    assert_eq!(back.requests.len(), a.requests.len());
    assert!(back
        .requests
        .iter()
        .zip(&a.requests)
        .all(|(x, y)| x.time == y.time && x.origin == y.origin && x.destination == y.destination));
}

#[test]
fn history_from_synthesized_days() {
    let (Some(net), Some(zones_p), Some(od_p)) = (
        manhattan(),
        data("nyc-2018-zones/taxi_zones.geojson"),
        data("nyc-2018-zones/od_counts_15min.csv"),
    ) else {
        return;
    };
    let zones = ZoneMap::read(&zones_p, &net).expect("zones");
    let od = OdTable::read(&od_p, 0).expect("od");
    let window = TimeWindow::parse("07:00-08:00").expect("window");
    let opts = SynthOptions {
        window,
        total: Some(5_000.0),
        scale: None,
        seed: 1,
    };
    let days = ridepool_demand::history::synth_history(&od, &zones, &opts, 5).expect("days");
    let k = ridepool_demand::cluster::k_for_walking_range(&net, 400.0).expect("k");
    assert!(k > 20 && k < 400, "k = {k}");
    let clusters = NodeClusters::kmeans(&net, k, 1).expect("kmeans");
    let m = HistoryModel::build(
        days.iter().map(|d| d.as_slice()),
        clusters,
        Seconds::new(900),
    )
    .expect("model");
    let xi = m.interval_of(Seconds::new(7 * 3600 + 100));
    let mut any = false;
    for c in 0..m.clusters().k() {
        let p = m.marginals(c, xi);
        assert!(p.windows(2).all(|w| w[0] >= w[1]), "cluster {c}: {p:?}");
        assert!(p.iter().all(|&x| (0.0..=1.0).contains(&x)));
        any |= !p.is_empty();
    }
    assert!(any, "some cluster has demand at 07:00");
}
