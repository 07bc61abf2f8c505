//! Zone-level synthesis of a day of requests from 15-minute OD counts.
//!
//! For each 15-minute slot overlapping the window and each zone pair with count `n`, draw a
//! Poisson number of requests with mean `n × scale × overlap` (overlap = the fraction of the
//! slot inside the window), times uniform in the overlap, origin and destination nodes uniform
//! among the nodes of the two zones (a destination equal to the origin is redrawn up to 16
//! times, then the request is counted as dropped). Rows naming zones that are absent from the
//! GeoJSON or contain no network node are reported with their expected trip mass.
//!
//! `scale` defaults to 1/50 (the source sums about 50 business days per weekday); with
//! `total = N` it is chosen so that the expected number of requests in the window is `N`.
//! One seeded ChaCha stream drives everything, in file order: same inputs and seed, same day.

use crate::error::{DemandError, Result};
use crate::request::{Demand, DemandReport, DropReason, Request, RequestId};
use crate::window::TimeWindow;
use crate::zones::ZoneMap;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};
use ridepool_network::input::CsvFile;
use ridepool_network::{NodeId, Seconds};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Slot length of the OD table.
pub const SLOT: Seconds = Seconds::new(900);

/// The OD counts of one weekday: `(slot, pickup zone, drop-off zone, n_trips)`.
#[derive(Clone, Debug, Default)]
pub struct OdTable {
    /// Rows in file order.
    pub rows: Vec<(u8, i64, i64, f64)>,
}

/// Weekday names accepted by `--weekday` (0 = Monday).
pub fn parse_weekday(s: &str) -> Result<u8> {
    let names = ["mon", "tue", "wed", "thu", "fri"];
    let l = s.to_ascii_lowercase();
    names
        .iter()
        .position(|n| l.starts_with(n))
        .or_else(|| l.parse::<usize>().ok().filter(|&d| d < 5))
        .map(|d| d as u8)
        .ok_or_else(|| {
            DemandError::option("--weekday", format!("`{s}`: use mon, tue, wed, thu or fri"))
        })
}

impl OdTable {
    /// Reads `dow,t_15min,puzone,dozone,n_trips` keeping weekday `dow`.
    pub fn read(path: &Path, dow: u8) -> Result<Self> {
        let mut f = CsvFile::open(path, true)?;
        const N: [&str; 5] = ["dow", "t_15min", "puzone", "dozone", "n_trips"];
        f.expect_headers(&N)?;
        let mut t = OdTable::default();
        while let Some(row) = f.next_row(&N, 5, 5)? {
            let d: u8 = row.parse(0)?;
            if d > 6 {
                return Err(row
                    .error(0, format!("day of week {d} is not in 0..=6"))
                    .into());
            }
            if d != dow {
                continue;
            }
            let slot: u8 = row.parse(1)?;
            if slot > 95 {
                return Err(row.error(1, format!("slot {slot} is not in 0..=95")).into());
            }
            let n = row.finite(4)?;
            if n < 0.0 {
                return Err(row.error(4, "negative trip count").into());
            }
            t.rows.push((slot, row.parse(2)?, row.parse(3)?, n));
        }
        Ok(t)
    }
}

/// Synthesis parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthOptions {
    /// Window of the day.
    pub window: TimeWindow,
    /// Expected total in the window (overrides `scale`).
    #[serde(default)]
    pub total: Option<f64>,
    /// Multiplier on the counts (default 1/50).
    #[serde(default)]
    pub scale: Option<f64>,
    /// Seed.
    pub seed: u64,
}

/// What synthesis did.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct SynthReport {
    /// Scale applied to the counts.
    pub scale: f64,
    /// Expected requests in the window (over usable zone pairs).
    pub expected: f64,
    /// Requests generated (before same-node drops).
    pub generated: u64,
    /// Zones that contain no network node.
    pub empty_zones: Vec<i64>,
    /// Expected requests lost to zones absent from the GeoJSON or without nodes.
    pub expected_lost: f64,
    /// OD rows (in the window) naming an unusable zone.
    pub unusable_rows: u64,
}

/// One synthesized request at `t` between two zones: origin and destination uniform among
/// their nodes, a destination equal to the origin redrawn up to 16 times (`None` if it still
/// is). Shared by every zone-based synthesis so that they draw alike.
pub(crate) fn draw_request(
    rng: &mut ChaCha8Rng,
    origins: &[NodeId],
    destinations: &[NodeId],
    t: Seconds,
    source_id: u64,
) -> Option<Request> {
    let o = origins[rng.random_range(0..origins.len())];
    let mut d = destinations[rng.random_range(0..destinations.len())];
    let mut tries = 0;
    while d == o && tries < 16 {
        d = destinations[rng.random_range(0..destinations.len())];
        tries += 1;
    }
    (d != o).then_some(Request {
        id: RequestId(0),
        source_id,
        time: t,
        origin: o,
        destination: d,
        origin_coord: None,
        destination_coord: None,
        date: None,
        seats: 1,
    })
}

/// Draws one day of requests.
pub fn synthesize(
    od: &OdTable,
    zones: &ZoneMap,
    opts: &SynthOptions,
) -> Result<(Demand, SynthReport)> {
    let w = opts.window;
    let overlap = |slot: u8| -> (Seconds, Seconds) {
        let s = Seconds::new(slot as i64 * 900);
        (s.max(w.start), (s + SLOT).min(w.end))
    };
    // Usable rows and their base mass.
    let mut usable = Vec::new();
    let mut rep = SynthReport {
        empty_zones: zones.empty_zones(),
        ..Default::default()
    };
    let mut lost_mass = 0.0;
    let mut mass = 0.0;
    for &(slot, pu, dz, n) in &od.rows {
        let (a, b) = overlap(slot);
        if b <= a || n == 0.0 {
            continue;
        }
        let frac = (b - a).as_secs_f64() / SLOT.as_secs_f64();
        let zp = zones.zone(pu).filter(|&z| !zones.nodes[z].is_empty());
        let zd = zones.zone(dz).filter(|&z| !zones.nodes[z].is_empty());
        match (zp, zd) {
            (Some(p), Some(d)) => {
                mass += n * frac;
                usable.push((a, b, p, d, n * frac));
            }
            _ => {
                rep.unusable_rows += 1;
                lost_mass += n * frac;
            }
        }
    }
    let scale = match (opts.total, opts.scale) {
        (Some(t), _) if t <= 0.0 || !t.is_finite() => {
            return Err(DemandError::option(
                "--total",
                format!("{t} must be positive"),
            ))
        }
        (Some(_), _) if mass == 0.0 => {
            return Err(DemandError::option(
                "--total",
                "no OD trips in the window on usable zones",
            ))
        }
        (Some(t), _) => t / mass,
        (None, Some(s)) if s > 0.0 && s.is_finite() => s,
        (None, Some(s)) => {
            return Err(DemandError::option(
                "--scale",
                format!("{s} must be positive"),
            ))
        }
        (None, None) => 1.0 / 50.0,
    };
    rep.scale = scale;
    rep.expected = mass * scale;
    rep.expected_lost = lost_mass * scale;
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut out = Vec::new();
    let mut report = DemandReport::default();
    for (a, b, p, d, m) in usable {
        let lambda = m * scale;
        let k = Poisson::new(lambda)
            .map(|dist| dist.sample(&mut rng) as u64)
            .unwrap_or(0);
        let span = (b - a).millis();
        for _ in 0..k {
            report.rows_read += 1;
            let t = a + Seconds::from_millis(rng.random_range(0..span));
            match draw_request(
                &mut rng,
                &zones.nodes[p],
                &zones.nodes[d],
                t,
                report.rows_read,
            ) {
                Some(r) => out.push(r),
                None => report.drop_row(DropReason::SameNode),
            }
        }
    }
    rep.generated = report.rows_read;
    report.kept = out.len() as u64;
    Ok((Demand::from_unsorted(out, report), rep))
}
