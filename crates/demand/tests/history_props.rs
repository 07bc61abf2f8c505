//! Property: the marginals of the history model are non-increasing, in [0, 1], and
//! `p_1 = 1 − P(0)`, on random days (fixed seed).

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use ridepool_demand::cluster::NodeClusters;
use ridepool_demand::history::HistoryModel;
use ridepool_demand::{Request, RequestId};
use ridepool_network::{LatLon, NodeId, Seconds};

proptest! {
    #![proptest_config(Config { cases: 300, rng_seed: RngSeed::Fixed(0x4157_0001), ..Config::default() })]
    #[test]
    fn marginals_are_a_tail_distribution(
        days in prop::collection::vec(prop::collection::vec((0i64..7200, 0u32..6), 0..40), 1..8),
    ) {
        let clusters = NodeClusters {
            of_node: vec![0, 0, 1, 1, 2, 2],
            centroids: vec![LatLon { lat: 0.0, lon: 0.0 }; 3],
            representative: vec![NodeId(0), NodeId(2), NodeId(4)],
        };
        let days: Vec<Vec<Request>> = days.iter().map(|d| d.iter().map(|&(t, o)| Request {
            id: RequestId(0), source_id: 0, time: Seconds::new(t), origin: NodeId(o),
            destination: NodeId(0), origin_coord: None, destination_coord: None, date: None, seats: 1,
        }).collect()).collect();
        let m = HistoryModel::build(days.iter().map(|d| d.as_slice()), clusters, Seconds::new(1800)).expect("model");
        for c in 0..3 {
            for xi in 0..4 {
                let p = m.marginals(c, xi);
                prop_assert!(p.windows(2).all(|w| w[0] >= w[1]));
                prop_assert!(p.iter().all(|&x| x > 0.0 && x <= 1.0));
                let p1 = p.first().copied().unwrap_or(0.0);
                prop_assert!((p1 - (1.0 - m.prob(c, xi, 0))).abs() < 1e-12);
                // Hand count: days with at least i requests in (c, xi).
                for (i, &pi) in p.iter().enumerate() {
                    let want = days.iter().filter(|d| d.iter().filter(|r| {
                        (r.origin.0 / 2) as usize == c && (r.time.millis() / 1_800_000) as usize == xi
                    }).count() > i).count() as f64 / days.len() as f64;
                    prop_assert!((pi - want).abs() < 1e-12);
                }
            }
        }
    }
}
