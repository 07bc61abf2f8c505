//! The request model and the accounting of every input row.

use ridepool_network::{LatLon, NodeId, Seconds};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

/// Dense index of a request within one [`Demand`] (`0..n`, in time order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct RequestId(pub u32);

impl RequestId {
    /// As `usize`, for indexing.
    #[inline]
    pub fn idx(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for RequestId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "r{}", self.0)
    }
}

/// One ride request.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// Dense id.
    pub id: RequestId,
    /// Id in the source file (its `request_id` column, or the 1-based data row).
    pub source_id: u64,
    /// Request time, seconds of the simulated day.
    pub time: Seconds,
    /// Origin node.
    pub origin: NodeId,
    /// Destination node.
    pub destination: NodeId,
    /// Pickup coordinate, when the source gave coordinates.
    pub origin_coord: Option<LatLon>,
    /// Drop-off coordinate, when the source gave coordinates.
    pub destination_coord: Option<LatLon>,
    /// The source's date column, when it has one (used to split history files into days).
    pub date: Option<String>,
    /// Seats the party needs (1 unless the source has a `seats` column).
    #[serde(default = "one_seat")]
    pub seats: u8,
}

/// One seat: the party size of a request that states none (a serde default).
pub fn one_seat() -> u8 {
    1
}

/// Most seats one request may ask for (the largest vehicle a scenario may have).
pub const MAX_SEATS: u8 = 20;

/// Why an input row did not become a request.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DropReason {
    /// Request time outside the selected window.
    OutsideWindow,
    /// Removed by `--sample`.
    SampledOut,
    /// Pickup coordinate invalid (NaN, out of range, or 0,0).
    OriginInvalid,
    /// Drop-off coordinate invalid.
    DestinationInvalid,
    /// Pickup farther than the snapping limit from any node.
    OriginTooFar,
    /// Drop-off farther than the snapping limit.
    DestinationTooFar,
    /// Origin and destination are the same node.
    SameNode,
    /// A node id that is not in the (cleaned) network.
    NodeNotInNetwork,
}

impl DropReason {
    /// Human-readable explanation.
    pub fn describe(self) -> &'static str {
        match self {
            DropReason::OutsideWindow => "outside the time window",
            DropReason::SampledOut => "removed by sampling",
            DropReason::OriginInvalid => "pickup coordinate invalid",
            DropReason::DestinationInvalid => "drop-off coordinate invalid",
            DropReason::OriginTooFar => "pickup beyond snapping distance",
            DropReason::DestinationTooFar => "drop-off beyond snapping distance",
            DropReason::SameNode => "origin and destination on the same node",
            DropReason::NodeNotInNetwork => "node id not in the network",
        }
    }
}

/// Accounting of an import: `rows_read = kept + Σ dropped`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DemandReport {
    /// Data rows read.
    pub rows_read: u64,
    /// Requests kept.
    pub kept: u64,
    /// Rows dropped, by reason.
    pub dropped: BTreeMap<DropReason, u64>,
    /// Earliest and latest request time among the rows read (before any window), when the
    /// rows had times.
    #[serde(default)]
    pub time_span: Option<(Seconds, Seconds)>,
}

impl DemandReport {
    /// Counts one dropped row.
    pub fn drop_row(&mut self, why: DropReason) {
        *self.dropped.entry(why).or_default() += 1;
    }
    /// Total dropped.
    pub fn total_dropped(&self) -> u64 {
        self.dropped.values().sum()
    }
    /// Whether every row is accounted for.
    pub fn balanced(&self) -> bool {
        self.rows_read == self.kept + self.total_dropped()
    }

    /// Widens the time span to include `t`.
    pub fn observe_time(&mut self, t: Seconds) {
        self.time_span = Some(match self.time_span {
            None => (t, t),
            Some((a, b)) => (a.min(t), b.max(t)),
        });
    }

    fn count(&self, why: DropReason) -> u64 {
        self.dropped.get(&why).copied().unwrap_or(0)
    }

    /// Likely causes of large losses, one line each: most pickups or drop-offs beyond the
    /// snapping distance (swapped or projected coordinates, another city), invalid
    /// coordinates, node ids not in the network. Only shares above a quarter of the rows that
    /// reached snapping are reported.
    pub fn hints(&self, max_snap_m: f64) -> Vec<String> {
        let considered = self
            .rows_read
            .saturating_sub(self.count(DropReason::OutsideWindow))
            .saturating_sub(self.count(DropReason::SampledOut));
        if considered == 0 {
            return Vec::new();
        }
        let pct = |n: u64| 100.0 * n as f64 / considered as f64;
        let c = |why| self.count(why);
        // (rows lost, what they are, the likely cause)
        let rules = [
            (
                c(DropReason::OriginTooFar),
                "pickups",
                format!(
                    "are farther than {max_snap_m} m from the network: latitude and longitude \
                     swapped, projected coordinates, or trips of another city?"
                ),
            ),
            (
                c(DropReason::DestinationTooFar),
                "drop-offs",
                format!(
                    "are farther than {max_snap_m} m from the network (after the pickups that \
                     failed)"
                ),
            ),
            (
                c(DropReason::OriginInvalid) + c(DropReason::DestinationInvalid),
                "rows",
                "have an invalid coordinate (outside ±90 / ±180 degrees, or 0,0): columns \
                 swapped, or projected coordinates?"
                    .to_string(),
            ),
            (
                c(DropReason::NodeNotInNetwork),
                "rows",
                "name a node id that is not in the network: ids must be the `id` column of \
                 nodes.csv (not row numbers), and nodes outside the largest strongly connected \
                 component are dropped"
                    .to_string(),
            ),
        ];
        rules
            .into_iter()
            .filter(|(n, _, _)| pct(*n) > 25.0)
            .map(|(n, what, cause)| {
                format!("{:.0} % of {what} ({n} of {considered}) {cause}", pct(n))
            })
            .collect()
    }

    /// Why a demand has no request at all, for the error that refuses such a run.
    pub fn explain_empty(&self, window: &str, max_snap_m: f64) -> String {
        let mut why = format!("0 requests in the window {window}");
        if self.rows_read > 0 {
            why.push_str(&format!(": {} rows read", self.rows_read));
            for (r, n) in &self.dropped {
                why.push_str(&format!(", {n} {}", r.describe()));
            }
        }
        let outside = self.count(DropReason::OutsideWindow);
        if outside > 0 && outside == self.rows_read {
            if let Some((a, b)) = self.time_span {
                let hm = |t: Seconds| {
                    let s = t.millis() / 1000;
                    format!("{:02}:{:02}:{:02}", s / 3600, (s % 3600) / 60, s % 60)
                };
                why.push_str(&format!(
                    "; the file's requests are between {} and {} (seconds since midnight): \
                     give --window (or `window =`) to cover them",
                    hm(a),
                    hm(b)
                ));
            }
        }
        for h in self.hints(max_snap_m) {
            why.push_str("; ");
            why.push_str(&h);
        }
        why
    }
}

impl fmt::Display for DemandReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "rows read: {}", self.rows_read)?;
        writeln!(f, "requests kept: {}", self.kept)?;
        for (why, n) in &self.dropped {
            writeln!(f, "  dropped, {}: {n}", why.describe())?;
        }
        write!(f, "kept + dropped = {}", self.kept + self.total_dropped())
    }
}

/// A set of requests in time order, with how they were obtained.
#[derive(Clone, Debug, Default)]
pub struct Demand {
    /// Requests sorted by time (ties: source order); `requests[i].id == RequestId(i)`.
    pub requests: Vec<Request>,
    /// Accounting.
    pub report: DemandReport,
}

impl Demand {
    /// Sorts by time (stable) and assigns dense ids.
    pub fn from_unsorted(mut requests: Vec<Request>, report: DemandReport) -> Self {
        requests.sort_by_key(|r| r.time);
        for (i, r) in requests.iter_mut().enumerate() {
            r.id = RequestId(i as u32);
        }
        Demand { requests, report }
    }

    /// The requests of `self` that do not appear in `other` (same time, coordinates and date;
    /// for coordinate-free requests, same time and nodes). For nested samples such as
    /// `requests_20 ∖ requests_10`, whose ids are numbered independently.
    pub fn minus(&self, other: &Demand) -> Vec<Request> {
        type Key = (i64, [u64; 4], Option<String>, u32, u32);
        let key = |r: &Request| -> Key {
            let c =
                |p: Option<LatLon>| p.map_or([u64::MAX; 2], |p| [p.lat.to_bits(), p.lon.to_bits()]);
            let (o, d) = (c(r.origin_coord), c(r.destination_coord));
            (
                r.time.millis(),
                [o[0], o[1], d[0], d[1]],
                r.date.clone(),
                r.origin.0,
                r.destination.0,
            )
        };
        let mut drop: std::collections::HashMap<Key, usize> = std::collections::HashMap::new();
        for r in &other.requests {
            *drop.entry(key(r)).or_default() += 1;
        }
        self.requests
            .iter()
            .filter(|r| match drop.get_mut(&key(r)) {
                Some(n) if *n > 0 => {
                    *n -= 1;
                    false
                }
                _ => true,
            })
            .cloned()
            .collect()
    }

    /// Splits by the `date` column into separate days (sorted by date string; requests
    /// without a date go into one group keyed by the empty string).
    pub fn split_by_date(&self) -> Vec<(String, Vec<Request>)> {
        let mut by: BTreeMap<String, Vec<Request>> = BTreeMap::new();
        for r in &self.requests {
            by.entry(r.date.clone().unwrap_or_default())
                .or_default()
                .push(r.clone());
        }
        by.into_iter().collect()
    }
}
