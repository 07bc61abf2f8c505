//! The historical demand model of proactive rebalancing (Liu & Samaranayake, Section IV):
//! the empirical distribution `P(n | cluster, interval)` of the number of requests appearing
//! in each node cluster in each interval of the day, over a set of historical days, and the
//! marginals `p_i = Σ_{n ≥ i} P(n)`.

use crate::cluster::NodeClusters;
use crate::error::{DemandError, Result};
use crate::request::Request;
use crate::synth::{synthesize, OdTable, SynthOptions};
use crate::zones::ZoneMap;
use ridepool_network::{NodeId, Seconds};

/// `P(n | cluster, interval)` from historical days.
#[derive(Clone, Debug)]
pub struct HistoryModel {
    clusters: NodeClusters,
    interval: Seconds,
    n_intervals: usize,
    days: usize,
    /// `hist[c * n_intervals + ξ][n]` = number of days with `n` requests.
    hist: Vec<Vec<u32>>,
}

impl HistoryModel {
    /// Builds the model from `days` (each the requests of one day, times in seconds of day).
    pub fn build<'a>(
        days: impl IntoIterator<Item = &'a [Request]>,
        clusters: NodeClusters,
        interval: Seconds,
    ) -> Result<Self> {
        if interval <= Seconds::ZERO {
            return Err(DemandError::option("interval", "must be positive"));
        }
        let n_intervals = (Seconds::new(86_400).millis() + interval.millis() - 1) as usize
            / interval.millis() as usize;
        let k = clusters.k();
        let mut hist: Vec<Vec<u32>> = vec![Vec::new(); k * n_intervals];
        let mut count = vec![0u32; k * n_intervals];
        let mut ndays = 0;
        for day in days {
            ndays += 1;
            count.fill(0);
            for r in day {
                let xi = Self::slot(interval, n_intervals, r.time);
                count[clusters.cluster_of(r.origin) * n_intervals + xi] += 1;
            }
            for (h, &c) in hist.iter_mut().zip(&count) {
                if h.len() <= c as usize {
                    h.resize(c as usize + 1, 0);
                }
                h[c as usize] += 1;
            }
        }
        if ndays == 0 {
            return Err(DemandError::option("history", "no historical days"));
        }
        // Cells never touched have all days at n = 0.
        for h in &mut hist {
            let total: u32 = h.iter().sum();
            if h.is_empty() {
                h.push(0);
            }
            h[0] += ndays as u32 - total;
        }
        Ok(HistoryModel {
            clusters,
            interval,
            n_intervals,
            days: ndays,
            hist,
        })
    }

    fn slot(interval: Seconds, n: usize, t: Seconds) -> usize {
        let day = Seconds::new(86_400).millis();
        let tod = t.millis().rem_euclid(day);
        ((tod / interval.millis()) as usize).min(n - 1)
    }

    /// Interval index of a time (times beyond 24 h wrap around).
    pub fn interval_of(&self, t: Seconds) -> usize {
        Self::slot(self.interval, self.n_intervals, t)
    }
    /// Interval length.
    pub fn interval(&self) -> Seconds {
        self.interval
    }
    /// Number of historical days.
    pub fn days(&self) -> usize {
        self.days
    }
    /// The clustering.
    pub fn clusters(&self) -> &NodeClusters {
        &self.clusters
    }
    /// Representative node of cluster `c`.
    pub fn representative(&self, c: usize) -> NodeId {
        self.clusters.representative[c]
    }

    /// `P(n | c, ξ)`.
    pub fn prob(&self, c: usize, xi: usize, n: usize) -> f64 {
        let h = &self.hist[c * self.n_intervals + xi];
        h.get(n).map_or(0.0, |&d| d as f64 / self.days as f64)
    }

    /// Marginals `p_i = Σ_{n ≥ i} P(n | c, ξ)` for `i = 1..=max n` (non-increasing in `i`).
    pub fn marginals(&self, c: usize, xi: usize) -> Vec<f64> {
        let h = &self.hist[c * self.n_intervals + xi];
        let mut out = vec![0.0; h.len().saturating_sub(1)];
        let mut tail = 0u32;
        for i in (1..h.len()).rev() {
            tail += h[i];
            out[i - 1] = tail as f64 / self.days as f64;
        }
        out
    }
}

/// Seeds for `n` synthesized history days, all different from `test_seed`.
pub fn history_seeds(test_seed: u64, n: usize) -> Vec<u64> {
    // SplitMix64 steps from the test seed: distinct from it and from each other.
    let mut x = test_seed;
    (0..n)
        .map(|_| {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        })
        .collect()
}

/// Synthesizes `n` history days from the zone model, seeds from [`history_seeds`].
pub fn synth_history(
    od: &OdTable,
    zones: &ZoneMap,
    opts: &SynthOptions,
    n: usize,
) -> Result<Vec<Vec<Request>>> {
    history_seeds(opts.seed, n)
        .into_iter()
        .map(|seed| {
            synthesize(
                od,
                zones,
                &SynthOptions {
                    seed,
                    ..opts.clone()
                },
            )
            .map(|(d, _)| d.requests)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::request::RequestId;
    use ridepool_network::LatLon;

    fn req(t: i64, o: u32) -> Request {
        Request {
            id: RequestId(0),
            source_id: 0,
            time: Seconds::new(t),
            origin: NodeId(o),
            destination: NodeId(0),
            origin_coord: None,
            destination_coord: None,
            date: None,
            seats: 1,
        }
    }

    fn two_clusters() -> NodeClusters {
        // Nodes 0,1 in cluster 0; node 2 in cluster 1.
        NodeClusters {
            of_node: vec![0, 0, 1],
            centroids: vec![LatLon { lat: 0.0, lon: 0.0 }; 2],
            representative: vec![NodeId(0), NodeId(2)],
        }
    }

    #[test]
    fn hand_computed_fixture() {
        // Interval 600 s. Cluster 0, interval 0 counts over 3 days: 0, 2, 3.
        let d1 = vec![req(700, 0)]; // interval 1
        let d2 = vec![req(10, 0), req(20, 1), req(30, 2)];
        let d3 = vec![req(1, 0), req(2, 0), req(599, 1), req(3, 2)];
        let days = [d1, d2, d3];
        let m = HistoryModel::build(
            days.iter().map(|d| d.as_slice()),
            two_clusters(),
            Seconds::new(600),
        )
        .expect("model");
        assert_eq!(m.days(), 3);
        assert_eq!(m.interval_of(Seconds::new(599)), 0);
        assert_eq!(m.interval_of(Seconds::new(600)), 1);
        let third = 1.0 / 3.0;
        for (n, p) in [(0, third), (1, 0.0), (2, third), (3, third), (4, 0.0)] {
            assert!((m.prob(0, 0, n) - p).abs() < 1e-12, "P({n})");
        }
        let marg = m.marginals(0, 0);
        assert_eq!(marg.len(), 3);
        for (got, want) in marg.iter().zip([2.0 * third, 2.0 * third, third]) {
            assert!((got - want).abs() < 1e-12, "{marg:?}");
        }
        // Cluster 1, interval 0: days 0, 1, 1 → p_1 = 2/3.
        assert_eq!(m.marginals(1, 0).len(), 1);
        assert!((m.marginals(1, 0)[0] - 2.0 * third).abs() < 1e-12);
        // Cluster 0 interval 1: 1, 0, 0.
        assert!((m.marginals(0, 1)[0] - third).abs() < 1e-12);
        // An interval nobody used: no marginals, P(0) = 1.
        assert!(m.marginals(1, 100).is_empty());
        assert!((m.prob(1, 100, 0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn seeds_differ_from_test_seed() {
        let s = history_seeds(7, 10);
        assert!(!s.contains(&7));
        let mut u = s.clone();
        u.sort();
        u.dedup();
        assert_eq!(u.len(), 10);
    }
}
