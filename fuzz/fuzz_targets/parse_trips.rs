//! Arbitrary bytes as a trip file (each layout forced in turn and detected): the importer must
//! return a request set or an error, never panic, and keep its books balanced.
#![no_main]
use libfuzzer_sys::fuzz_target;
use ridepool_demand::trips::{read_trips, ImportOptions, TripFormat};
use ridepool_network::snap::Snapper;
use ridepool_network::{import, RoadNetwork};
use std::sync::OnceLock;

fn net() -> &'static (RoadNetwork, Snapper) {
    static N: OnceLock<(RoadNetwork, Snapper)> = OnceLock::new();
    N.get_or_init(|| {
        let (n, _) = import::load("grid:5x5", &Default::default()).expect("grid");
        let s = Snapper::new(&n, 250.0);
        (n, s)
    })
}

fuzz_target!(|data: &[u8]| {
    let (n, snapper) = net();
    let dir = std::env::temp_dir().join(format!("ridepool-fuzz-trips-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join("trips.csv");
    if std::fs::write(&path, data).is_err() {
        return;
    }
    for format in [None, Some(TripFormat::Nyc2016), Some(TripFormat::Tlc), Some(TripFormat::Nodes)] {
        let opts = ImportOptions { format, sample: Some(0.7), ..Default::default() };
        if let Ok(d) = read_trips(&path, n, snapper, &opts) {
            assert!(d.report.balanced(), "{:?}", d.report);
            assert!(d.requests.iter().all(|r| r.origin != r.destination));
        }
    }
});
