//! Trip-file importers.
//!
//! Formats, detected from the header row unless given explicitly:
//! * **nyc2016**: `request_id,longitude,latitude,longitude,latitude,time,date` (pickup lon/lat,
//!   drop-off lon/lat, `H:MM:SS`, `M/D/YYYY`), as in `../shared/data/nyc-2016-01`;
//! * **tlc**: NYC TLC taxi files (`tpep_pickup_datetime`/`lpep_pickup_datetime`/`pickup_datetime`,
//!   `pickup_longitude`, `pickup_latitude`, `dropoff_longitude`, `dropoff_latitude`);
//! * **nodes**: `time_s,origin,destination` with network node ids (what `demand synthesize`
//!   writes);
//! * **mapped**: any CSV with a [`ColumnMap`] naming the columns.
//!
//! Any layout may carry a `seats` column (for **mapped**, the column `seats=COL` names): the
//! seats the party needs, an integer in `1..=MAX_SEATS` (20). Without one every request needs one seat.
//! (TLC's `passenger_count` is not read as seats: it is the driver's entry, often 0, and the
//! paper's studies count one seat per request; name it with `--columns` to use it.)
//!
//! Every data row is accounted for in the [`DemandReport`]: kept, or dropped with a reason.
//! Malformed rows (wrong column count, unparsable or non-finite numbers, bad times) are errors
//! naming file, line and field.

use crate::error::{DemandError, Result};
use crate::request::{Demand, DemandReport, DropReason, Request, RequestId, MAX_SEATS};
use crate::window::{parse_time_of_day, TimeWindow};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ridepool_network::input::{CsvFile, InputError, Row};
use ridepool_network::snap::{SnapReject, Snapper};
use ridepool_network::{LatLon, RoadNetwork, Seconds};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Column names for a coordinate trip file in an unrecognised layout.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnMap {
    /// Request time: `H:MM[:SS]`, `YYYY-MM-DD HH:MM:SS`, or seconds of day.
    pub time: String,
    /// Pickup longitude.
    pub pickup_lon: String,
    /// Pickup latitude.
    pub pickup_lat: String,
    /// Drop-off longitude.
    pub dropoff_lon: String,
    /// Drop-off latitude.
    pub dropoff_lat: String,
    /// Optional date column.
    #[serde(default)]
    pub date: Option<String>,
    /// Optional id column.
    #[serde(default)]
    pub id: Option<String>,
    /// Optional seats column (default: a `seats` column if there is one).
    #[serde(default)]
    pub seats: Option<String>,
}

impl ColumnMap {
    /// Parses `time=COL,plon=COL,plat=COL,dlon=COL,dlat=COL[,date=COL][,id=COL][,seats=COL]`.
    pub fn parse(s: &str) -> Result<Self> {
        let err = |p: String| DemandError::option("--columns", p);
        let mut m = ColumnMap {
            time: String::new(),
            pickup_lon: String::new(),
            pickup_lat: String::new(),
            dropoff_lon: String::new(),
            dropoff_lat: String::new(),
            date: None,
            id: None,
            seats: None,
        };
        for part in s.split(',') {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| err(format!("`{part}` is not key=COLUMN")))?;
            let v = v.to_string();
            match k {
                "time" => m.time = v,
                "plon" | "pickup_lon" => m.pickup_lon = v,
                "plat" | "pickup_lat" => m.pickup_lat = v,
                "dlon" | "dropoff_lon" => m.dropoff_lon = v,
                "dlat" | "dropoff_lat" => m.dropoff_lat = v,
                "date" => m.date = Some(v),
                "id" => m.id = Some(v),
                "seats" => m.seats = Some(v),
                _ => {
                    return Err(err(format!(
                        "unknown key `{k}` (time, plon, plat, dlon, dlat, date, id, seats)"
                    )))
                }
            }
        }
        for (k, v) in [
            ("time", &m.time),
            ("plon", &m.pickup_lon),
            ("plat", &m.pickup_lat),
            ("dlon", &m.dropoff_lon),
            ("dlat", &m.dropoff_lat),
        ] {
            if v.is_empty() {
                return Err(err(format!("missing `{k}=COLUMN`")));
            }
        }
        Ok(m)
    }
}

/// A trip-file layout.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TripFormat {
    /// `../shared/data/nyc-2016-01` layout.
    Nyc2016,
    /// NYC TLC yellow/green taxi files.
    Tlc,
    /// `time_s,origin,destination` node ids.
    Nodes,
    /// Explicit column mapping.
    Mapped(ColumnMap),
}

/// How to import a trip file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportOptions {
    /// Layout; `None` detects it from the header.
    #[serde(default)]
    pub format: Option<TripFormat>,
    /// Keep only requests in this window.
    #[serde(default)]
    pub window: Option<TimeWindow>,
    /// Keep each in-window row with this probability (deterministic given `seed`).
    #[serde(default)]
    pub sample: Option<f64>,
    /// Seed for sampling.
    #[serde(default)]
    pub seed: u64,
    /// Snapping limit, metres.
    #[serde(default = "default_snap")]
    pub max_snap_m: f64,
}

fn default_snap() -> f64 {
    250.0
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            format: None,
            window: None,
            sample: None,
            seed: 0,
            max_snap_m: default_snap(),
        }
    }
}

/// Largest accepted request time (1000 days), so that fixed-point arithmetic cannot overflow.
const MAX_TIME_S: f64 = 86_400_000.0;

const NYC2016: [&str; 7] = [
    "request_id",
    "longitude",
    "latitude",
    "longitude",
    "latitude",
    "time",
    "date",
];
const NODES: [&str; 3] = ["time_s", "origin", "destination"];

/// Detects the layout from a header row.
pub fn detect(headers: &[String]) -> Option<TripFormat> {
    let lower: Vec<String> = headers.iter().map(|h| h.to_ascii_lowercase()).collect();
    if lower.len() == 7 && lower.iter().zip(NYC2016).all(|(a, b)| a == b) {
        return Some(TripFormat::Nyc2016);
    }
    if lower.len() >= 3 && lower[..3].iter().zip(NODES).all(|(a, b)| a == b) {
        return Some(TripFormat::Nodes);
    }
    let has = |c: &str| lower.iter().any(|h| h == c);
    let time_col = [
        "tpep_pickup_datetime",
        "lpep_pickup_datetime",
        "pickup_datetime",
    ]
    .iter()
    .any(|c| has(c));
    if time_col
        && [
            "pickup_longitude",
            "pickup_latitude",
            "dropoff_longitude",
            "dropoff_latitude",
        ]
        .iter()
        .all(|c| has(c))
    {
        return Some(TripFormat::Tlc);
    }
    None
}

/// Column positions of a coordinate format.
struct Cols {
    id: Option<usize>,
    time: usize,
    plon: usize,
    plat: usize,
    dlon: usize,
    dlat: usize,
    date: Option<usize>,
}

/// The seats column: the one `--columns` names, else a column called `seats`, if any.
fn seats_column(path: &Path, headers: &[String], format: &TripFormat) -> Result<Option<usize>> {
    match format {
        TripFormat::Mapped(ColumnMap { seats: Some(c), .. }) => find(path, headers, c).map(Some),
        _ => Ok(headers.iter().position(|h| h.eq_ignore_ascii_case("seats"))),
    }
}

/// The seats of a row: 1 without a seats column, else an integer in `1..=MAX_SEATS`.
fn row_seats(row: &Row<'_>, col: Option<usize>) -> Result<u8> {
    let Some(i) = col else { return Ok(1) };
    let text = row.str(i)?;
    match text.trim().parse::<u8>() {
        Ok(n) if (1..=MAX_SEATS).contains(&n) => Ok(n),
        _ => Err(row
            .error(
                i,
                format!("seats `{text}` is not an integer in 1..={MAX_SEATS}"),
            )
            .into()),
    }
}

fn find(path: &Path, headers: &[String], name: &str) -> Result<usize> {
    headers
        .iter()
        .position(|h| h.eq_ignore_ascii_case(name))
        .ok_or_else(|| {
            InputError::line(path, 1, format!("no column named `{name}` in header")).into()
        })
}

/// Parses a time field: `H:MM[:SS]`, `YYYY-MM-DD HH:MM:SS` / `…THH:MM:SS`, or seconds.
/// Returns (time of day, date part if any).
fn parse_time_field(s: &str) -> Option<(Seconds, Option<String>)> {
    let s = s.trim();
    if let Some((d, t)) = s.split_once([' ', 'T']) {
        return parse_time_of_day(t).map(|t| (t, Some(d.to_string())));
    }
    if s.contains(':') {
        return parse_time_of_day(s).map(|t| (t, None));
    }
    let v: f64 = s.parse().ok()?;
    (v.is_finite() && (0.0..=MAX_TIME_S).contains(&v)).then(|| (Seconds::from_secs_f64(v), None))
}

struct Importer<'a> {
    net: &'a RoadNetwork,
    snapper: &'a Snapper,
    opts: &'a ImportOptions,
    rng: ChaCha8Rng,
    report: DemandReport,
    out: Vec<Request>,
}

impl Importer<'_> {
    /// Window and sampling; `true` if the row goes on.
    fn admit(&mut self, t: Seconds) -> bool {
        self.report.observe_time(t);
        if let Some(w) = self.opts.window {
            if !w.contains(t) {
                self.report.drop_row(DropReason::OutsideWindow);
                return false;
            }
        }
        if let Some(p) = self.opts.sample {
            if self.rng.random::<f64>() >= p {
                self.report.drop_row(DropReason::SampledOut);
                return false;
            }
        }
        true
    }

    fn coord(row: &Row<'_>, lon: usize, lat: usize) -> Result<LatLon> {
        Ok(LatLon {
            lat: row.finite(lat)?,
            lon: row.finite(lon)?,
        })
    }

    fn push_coords(
        &mut self,
        source_id: u64,
        time: Seconds,
        o: LatLon,
        d: LatLon,
        date: Option<String>,
        seats: u8,
    ) {
        let snap = |p: LatLon, invalid, far| {
            if p.lat == 0.0 && p.lon == 0.0 {
                return Err(invalid);
            }
            self.snapper.snap(p).map_err(|e| match e {
                SnapReject::InvalidCoordinate => invalid,
                SnapReject::TooFar(_) => far,
            })
        };
        let os = snap(o, DropReason::OriginInvalid, DropReason::OriginTooFar);
        let ds = snap(
            d,
            DropReason::DestinationInvalid,
            DropReason::DestinationTooFar,
        );
        match (os, ds) {
            (Err(why), _) | (_, Err(why)) => self.report.drop_row(why),
            (Ok(a), Ok(b)) if a.node == b.node => self.report.drop_row(DropReason::SameNode),
            (Ok(a), Ok(b)) => self.out.push(Request {
                id: RequestId(0),
                source_id,
                time,
                origin: a.node,
                destination: b.node,
                origin_coord: Some(o),
                destination_coord: Some(d),
                date,
                seats,
            }),
        }
    }
}

/// Reads a trip file and snaps it onto `net`.
pub fn read_trips(
    path: &Path,
    net: &RoadNetwork,
    snapper: &Snapper,
    opts: &ImportOptions,
) -> Result<Demand> {
    if let Some(p) = opts.sample {
        if !(p > 0.0 && p <= 1.0) {
            return Err(DemandError::option(
                "--sample",
                format!("{p} is not in (0, 1]"),
            ));
        }
    }
    let mut file = CsvFile::open(path, true)?;
    let headers: Vec<String> = file.headers().unwrap_or(&[]).to_vec();
    let format = match &opts.format {
        Some(f) => f.clone(),
        None => detect(&headers).ok_or_else(|| {
            InputError::line(
                path,
                1,
                format!(
                    "unrecognised trip header `{}` (expected the nyc2016, TLC or time_s,origin,destination layout; for another layout give --columns time=COL,plon=COL,plat=COL,dlon=COL,dlat=COL, or a [columns] table in the scenario)",
                    headers.join(",")
                ),
            )
        })?,
    };
    let mut imp = Importer {
        net,
        snapper,
        opts,
        rng: ChaCha8Rng::seed_from_u64(opts.seed),
        report: DemandReport::default(),
        out: Vec::new(),
    };
    let names: Vec<&str> = headers.iter().map(String::as_str).collect();
    let ncols = headers.len();
    let cols = match &format {
        TripFormat::Nodes => None,
        TripFormat::Nyc2016 => Some(Cols {
            id: Some(0),
            plon: 1,
            plat: 2,
            dlon: 3,
            dlat: 4,
            time: 5,
            date: Some(6),
        }),
        TripFormat::Tlc => {
            let time = [
                "tpep_pickup_datetime",
                "lpep_pickup_datetime",
                "pickup_datetime",
            ]
            .iter()
            .find_map(|c| find(path, &headers, c).ok())
            .ok_or_else(|| InputError::line(path, 1, "no pickup datetime column"))?;
            Some(Cols {
                id: None,
                time,
                plon: find(path, &headers, "pickup_longitude")?,
                plat: find(path, &headers, "pickup_latitude")?,
                dlon: find(path, &headers, "dropoff_longitude")?,
                dlat: find(path, &headers, "dropoff_latitude")?,
                date: None,
            })
        }
        TripFormat::Mapped(m) => Some(Cols {
            id: m
                .id
                .as_deref()
                .map(|c| find(path, &headers, c))
                .transpose()?,
            time: find(path, &headers, &m.time)?,
            plon: find(path, &headers, &m.pickup_lon)?,
            plat: find(path, &headers, &m.pickup_lat)?,
            dlon: find(path, &headers, &m.dropoff_lon)?,
            dlat: find(path, &headers, &m.dropoff_lat)?,
            date: m
                .date
                .as_deref()
                .map(|c| find(path, &headers, c))
                .transpose()?,
        }),
    };
    let seats_col = seats_column(path, &headers, &format)?;
    let mut data_row = 0u64;
    while let Some(row) = file.next_row(&names, ncols, ncols)? {
        data_row += 1;
        imp.report.rows_read += 1;
        match &cols {
            None => {
                let t: f64 = row.finite(0)?;
                if t < 0.0 {
                    return Err(row.error(0, "negative time").into());
                }
                if t > MAX_TIME_S {
                    return Err(row
                        .error(0, format!("time {} s is beyond 1000 days", row.str(0)?))
                        .into());
                }
                let time = Seconds::from_secs_f64(t);
                let o: i64 = row.parse(1)?;
                let d: i64 = row.parse(2)?;
                let seats = row_seats(&row, seats_col)?;
                if !imp.admit(time) {
                    continue;
                }
                match (imp.net.node_by_external(o), imp.net.node_by_external(d)) {
                    (Some(a), Some(b)) if a == b => imp.report.drop_row(DropReason::SameNode),
                    (Some(a), Some(b)) => imp.out.push(Request {
                        id: RequestId(0),
                        source_id: data_row,
                        time,
                        origin: a,
                        destination: b,
                        origin_coord: None,
                        destination_coord: None,
                        date: None,
                        seats,
                    }),
                    _ => imp.report.drop_row(DropReason::NodeNotInNetwork),
                }
            }
            Some(c) => {
                let raw_t = row.str(c.time)?;
                let (time, date_in_time) = parse_time_field(raw_t)
                    .ok_or_else(|| row.error(c.time, format!("cannot parse time `{raw_t}`")))?;
                let source_id = match c.id {
                    Some(i) => row.parse::<u64>(i)?,
                    None => data_row,
                };
                let o = Importer::coord(&row, c.plon, c.plat)?;
                let d = Importer::coord(&row, c.dlon, c.dlat)?;
                let date = match c.date {
                    Some(i) => Some(row.str(i)?.to_string()),
                    None => date_in_time,
                };
                let seats = row_seats(&row, seats_col)?;
                if !imp.admit(time) {
                    continue;
                }
                imp.push_coords(source_id, time, o, d, date, seats);
            }
        }
    }
    if imp.report.rows_read == 0 {
        return Err(InputError::file(path, "no data rows").into());
    }
    imp.report.kept = imp.out.len() as u64;
    Ok(Demand::from_unsorted(imp.out, imp.report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_fields() {
        assert_eq!(parse_time_field("0:00:05"), Some((Seconds::new(5), None)));
        assert_eq!(
            parse_time_field("2016-01-10 01:02:03"),
            Some((Seconds::new(3723), Some("2016-01-10".into())))
        );
        assert_eq!(
            parse_time_field("90.5"),
            Some((Seconds::from_millis(90_500), None))
        );
        assert_eq!(parse_time_field("-3"), None);
        assert_eq!(parse_time_field("soon"), None);
    }

    /// A `seats` column is read in any layout, written back by `write_node_csv`, and a bad
    /// value is an error naming the line and the column.
    #[test]
    fn seats_column() {
        let (net, _) =
            ridepool_network::import::load("grid:3x3", &Default::default()).expect("grid");
        let snapper = Snapper::new(&net, 250.0);
        let dir = tempfile::tempdir().expect("tmp");
        let read = |text: &str| {
            let p = dir.path().join("t.csv");
            std::fs::write(&p, text).expect("write");
            read_trips(&p, &net, &snapper, &ImportOptions::default())
        };
        let d = read("time_s,origin,destination,seats\n10,0,4,3\n20,1,5,1\n").expect("read");
        assert_eq!(
            d.requests.iter().map(|r| r.seats).collect::<Vec<_>>(),
            [3, 1]
        );
        let out = dir.path().join("out.csv");
        crate::write::write_node_csv(&out, &d.requests, &net).expect("write");
        let again = read(&std::fs::read_to_string(&out).expect("read")).expect("parse");
        assert_eq!(again.requests, d.requests);
        let singles = read("time_s,origin,destination\n10,0,4\n").expect("read");
        assert_eq!(singles.requests[0].seats, 1);
        for bad in ["0", "21", "two", "-1"] {
            let e = read(&format!("time_s,origin,destination,seats\n10,0,4,{bad}\n"))
                .expect_err(bad)
                .to_string();
            assert!(e.contains(":2") && e.contains("seats"), "{bad}: {e}");
        }
    }

    #[test]
    fn column_map() {
        let m = ColumnMap::parse("time=t,plon=a,plat=b,dlon=c,dlat=d,date=day").expect("ok");
        assert_eq!(m.date.as_deref(), Some("day"));
        assert!(ColumnMap::parse("time=t,plon=a").is_err());
        assert!(ColumnMap::parse("time=t,plon=a,plat=b,dlon=c,dlat=d,speed=x").is_err());
    }

    #[test]
    fn detects_layouts() {
        let h = |s: &str| s.split(',').map(String::from).collect::<Vec<_>>();
        assert_eq!(
            detect(&h(
                "request_id,longitude,latitude,longitude,latitude,time,date"
            )),
            Some(TripFormat::Nyc2016)
        );
        assert_eq!(
            detect(&h("time_s,origin,destination")),
            Some(TripFormat::Nodes)
        );
        assert_eq!(
            detect(&h("VendorID,tpep_pickup_datetime,tpep_dropoff_datetime,pickup_longitude,pickup_latitude,dropoff_longitude,dropoff_latitude")),
            Some(TripFormat::Tlc)
        );
        assert_eq!(detect(&h("a,b,c")), None);
    }
}
