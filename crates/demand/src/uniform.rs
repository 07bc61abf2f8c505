//! Uniform synthetic demand on any network: Poisson arrivals at a constant rate, origin and
//! destination uniform over nodes (pairs closer than a minimum direct distance are redrawn).
//! This is the embedded default scenario's demand.

use crate::request::{Demand, DemandReport, Request, RequestId};
use crate::window::TimeWindow;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Exp};
use ridepool_network::{NodeId, RoadNetwork, Seconds};
use serde::{Deserialize, Serialize};

/// Parameters of uniform demand.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformDemand {
    /// Requests per hour.
    pub per_hour: f64,
    /// Minimum great-circle distance between origin and destination, metres.
    #[serde(default = "default_min_m")]
    pub min_distance_m: f64,
}

fn default_min_m() -> f64 {
    500.0
}

/// Draws requests in `window`.
pub fn generate(net: &RoadNetwork, spec: &UniformDemand, window: TimeWindow, seed: u64) -> Demand {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = net.num_nodes() as u32;
    let mut out = Vec::new();
    let mut report = DemandReport::default();
    let Ok(gap) = Exp::new(spec.per_hour / 3600.0) else {
        return Demand::default();
    };
    let mut t = window.start.as_secs_f64();
    loop {
        t += gap.sample(&mut rng);
        let time = Seconds::from_secs_f64(t);
        if !window.contains(time) {
            break;
        }
        let o = NodeId(rng.random_range(0..n));
        let mut d = NodeId(rng.random_range(0..n));
        for _ in 0..64 {
            if d != o && net.coord(o).haversine_m(net.coord(d)) >= spec.min_distance_m {
                break;
            }
            d = NodeId(rng.random_range(0..n));
        }
        report.rows_read += 1;
        if d == o {
            report.drop_row(crate::DropReason::SameNode);
            continue;
        }
        out.push(Request {
            id: RequestId(0),
            source_id: report.rows_read,
            time,
            origin: o,
            destination: d,
            origin_coord: None,
            destination_coord: None,
            date: None,
            seats: 1,
        });
    }
    report.kept = out.len() as u64;
    Demand::from_unsorted(out, report)
}
