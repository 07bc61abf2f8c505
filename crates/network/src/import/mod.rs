//! Importers. The format is detected from the path:
//!
//! | path | format |
//! |---|---|
//! | directory with `points.csv` + `edges.csv` | PNAS / Manhattan ([`pnas`]) |
//! | directory with `nodes.csv` + `edges.csv` | generic CSV ([`csvdir`]) |
//! | file ending `.osm.pbf` (or `.pbf`) | OpenStreetMap ([`osm`]) |
//! | `grid` or `grid:ROWSxCOLS[,key=value…]` | synthetic grid city ([`grid`]) |
//!
//! Every importer produces a [`RawNetwork`] that [`crate::clean::build`] turns into a strongly
//! connected [`RoadNetwork`] with a [`CleanReport`].

pub mod csvdir;
pub mod grid;
pub mod osm;
pub mod pnas;

use crate::clean::{self, CleanReport, RawNetwork};
use crate::error::{NetworkError, Result};
use crate::graph::RoadNetwork;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Which day profile of hourly times to use (PNAS format only).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DayProfile {
    /// Monday to Friday (`week.csv`).
    #[default]
    Weekday,
    /// `sat.csv`.
    Saturday,
    /// `sun.csv`.
    Sunday,
}

impl std::str::FromStr for DayProfile {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "weekday" | "week" => Ok(DayProfile::Weekday),
            "saturday" | "sat" => Ok(DayProfile::Saturday),
            "sunday" | "sun" => Ok(DayProfile::Sunday),
            _ => Err(format!(
                "unknown day profile `{s}` (weekday, saturday, sunday)"
            )),
        }
    }
}

/// Options that select travel times from inputs that hold several.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadOptions {
    /// Day profile (PNAS format).
    #[serde(default)]
    pub profile: DayProfile,
    /// `Some(h)`: the times of hour `h` (0..=23); `None`: the mean of the 24 hours.
    #[serde(default)]
    pub hour: Option<u8>,
}

/// A recognised network source.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// PNAS / Manhattan directory.
    Pnas(PathBuf),
    /// Generic CSV directory.
    CsvDir(PathBuf),
    /// OpenStreetMap PBF file.
    OsmPbf(PathBuf),
    /// Synthetic grid.
    Grid(grid::GridSpec),
}

/// Whether `spec` names a synthetic grid (`grid` or `grid:…`) rather than a path.
pub fn is_grid_spec(spec: &str) -> bool {
    spec == "grid" || spec.starts_with("grid:")
}

/// Recognises the format of `spec` (a path or a `grid…` spec).
pub fn detect(spec: &str) -> Result<Source> {
    if is_grid_spec(spec) {
        return Ok(Source::Grid(grid::GridSpec::parse(spec)?));
    }
    let path = Path::new(spec);
    if path.is_dir() {
        if path.join("points.csv").is_file() && path.join("edges.csv").is_file() {
            return Ok(Source::Pnas(path.to_path_buf()));
        }
        if path.join("nodes.csv").is_file() && path.join("edges.csv").is_file() {
            return Ok(Source::CsvDir(path.to_path_buf()));
        }
        return Err(NetworkError::UnknownFormat {
            path: path.to_path_buf(),
            problem: "directory holds neither points.csv+edges.csv (PNAS) nor \
                      nodes.csv+edges.csv (generic CSV)"
                .into(),
        });
    }
    if !path.exists() {
        return Err(NetworkError::UnknownFormat {
            path: path.to_path_buf(),
            problem: "no such file or directory".into(),
        });
    }
    let lower = spec.to_ascii_lowercase();
    if lower.ends_with(".pbf") {
        return Ok(Source::OsmPbf(path.to_path_buf()));
    }
    Err(NetworkError::UnknownFormat {
        path: path.to_path_buf(),
        problem: "not a network: expected a PNAS or CSV directory, an .osm.pbf file, or grid:RxC"
            .into(),
    })
}

/// Reads the raw (uncleaned) network of a source.
pub fn read_raw(source: &Source, opts: &LoadOptions) -> Result<RawNetwork> {
    match source {
        Source::Pnas(dir) => pnas::read(dir, opts),
        Source::CsvDir(dir) => csvdir::read(dir),
        Source::OsmPbf(file) => osm::read(file),
        Source::Grid(spec) => Ok(grid::generate(spec)),
    }
}

/// Detects, reads and cleans a network.
pub fn load(spec: &str, opts: &LoadOptions) -> Result<(RoadNetwork, CleanReport)> {
    let source = detect(spec)?;
    let raw = read_raw(&source, opts)?;
    clean::build(raw, spec)
}

/// [`load`] plus the [`crate::plausibility`] checks of the result.
pub fn load_checked(
    spec: &str,
    opts: &LoadOptions,
) -> Result<(RoadNetwork, CleanReport, Vec<crate::plausibility::Warning>)> {
    let source = detect(spec)?;
    let raw = read_raw(&source, opts)?;
    let (net, report) = clean::build(raw, spec)?;
    let warnings = crate::plausibility::check(&net, &report, &source, spec);
    Ok((net, report, warnings))
}

/// The 24 hourly networks of `spec`'s time-of-day profile (`opts.profile`), hour `h` at
/// index `h`, each with `base`'s nodes and edges (`base` is the network loaded with
/// `opts`, the daily mean). PNAS directories carry them in the day profile's file, generic
/// CSV directories in `edge_times.csv`; other formats have none. An hour whose times
/// would make cleaning keep other edges than the daily mean does (a missing or non-positive
/// time) is an error naming the hour, as is a source without hourly times.
pub fn load_hourly(
    spec: &str,
    opts: &LoadOptions,
    base: &RoadNetwork,
    factors: Option<&Path>,
) -> Result<Vec<RoadNetwork>> {
    let source = detect(spec)?;
    let profile_error = |problem: String| NetworkError::Profile {
        source_name: spec.to_string(),
        problem,
    };
    match (&source, factors) {
        (Source::OsmPbf(file), Some(f)) => return load_hourly_osm(file, f, spec, base),
        (Source::OsmPbf(_), None) => {
            return Err(profile_error(
                "an OSM extract has one free-flow time per link: hourly link times need a \
                 table of hourly factors per road class (`hourly_factors`, --hourly-factors; \
                 docs/formats.md)"
                    .into(),
            ))
        }
        (_, Some(f)) => {
            return Err(profile_error(format!(
                "{}: hourly factors per road class apply to OSM extracts only",
                f.display()
            )))
        }
        _ => {}
    }
    let dir = match &source {
        Source::Pnas(dir) => dir,
        Source::CsvDir(dir) => return load_hourly_csv(dir, spec, base),
        _ => {
            return Err(profile_error(
                "hourly link times are read from a PNAS directory's week.csv / sat.csv / \
                 sun.csv or a CSV directory's edge_times.csv; this format has one time per \
                 link (use link_times = \"daily\")"
                    .into(),
            ))
        }
    };
    if opts.hour.is_some() {
        return Err(profile_error(
            "hourly link times and a fixed hour (`network_hour`, --hour) exclude each other".into(),
        ));
    }
    let times_name = pnas::times_file(opts.profile);
    if !dir.join(times_name).is_file() {
        return Err(profile_error(format!(
            "no {times_name} in {}: hourly link times need it",
            dir.display()
        )));
    }
    let (raw, times) = pnas::read_hourly(dir, opts.profile)?;
    hourly_networks(&raw, spec, times_name, base, |e, h, _| times[e][h])
}

/// [`load_hourly`] for a generic CSV directory: `edges.csv` with `edge_times.csv`'s times.
fn load_hourly_csv(dir: &Path, spec: &str, base: &RoadNetwork) -> Result<Vec<RoadNetwork>> {
    if !dir.join(csvdir::HOURLY_FILE).is_file() {
        return Err(NetworkError::Profile {
            source_name: spec.to_string(),
            problem: format!(
                "no {} in {}: hourly link times need it (docs/formats.md)",
                csvdir::HOURLY_FILE,
                dir.display()
            ),
        });
    }
    let raw = csvdir::read(dir)?;
    let times = csvdir::read_hourly(dir, &raw)?;
    hourly_networks(&raw, spec, csvdir::HOURLY_FILE, base, |e, h, _| times[e][h])
}

/// [`load_hourly`] for an OSM extract: each edge's free-flow time times its class's factor.
fn load_hourly_osm(
    file: &Path,
    factors: &Path,
    spec: &str,
    base: &RoadNetwork,
) -> Result<Vec<RoadNetwork>> {
    let (raw, classes) = osm::read_with_classes(file)?;
    let table = osm::HourlyFactors::read(factors)?;
    let mut missing: Vec<(&str, usize)> = Vec::new();
    for e in 0..raw.edges.len() {
        let c = classes.of(e);
        if table.of(c).is_none() {
            match missing.iter_mut().find(|m| m.0 == c) {
                Some(m) => m.1 += 1,
                None => missing.push((c, 1)),
            }
        }
    }
    if !missing.is_empty() {
        let list: Vec<String> = missing
            .iter()
            .map(|(c, n)| format!("`{c}` ({n} edges)"))
            .collect();
        return Err(NetworkError::Profile {
            source_name: spec.to_string(),
            problem: format!(
                "{}: no factors for {}: add their rows, or a `*` row for every other class",
                factors.display(),
                list.join(", ")
            ),
        });
    }
    let name = factors.display().to_string();
    hourly_networks(&raw, spec, &name, base, |e, h, free_flow| {
        free_flow * table.of(classes.of(e)).map_or(1.0, |f| f[h])
    })
}

/// The 24 networks of `raw` with edge `e`'s time in hour `h` given by
/// `time(e, h, raw time)`, each cleaned and checked to keep exactly `base`'s nodes and edges
/// (an error naming `file` and the hour otherwise).
fn hourly_networks(
    raw: &RawNetwork,
    spec: &str,
    file: &str,
    base: &RoadNetwork,
    time: impl Fn(usize, usize, f64) -> f64,
) -> Result<Vec<RoadNetwork>> {
    (0..24)
        .map(|h| {
            let mut r = raw.clone();
            for (e, edge) in r.edges.iter_mut().enumerate() {
                edge.time_s = time(e, h, edge.time_s);
            }
            let (net, _) = clean::build(r, spec)?;
            if net.same_topology(base) {
                return Ok(net);
            }
            Err(NetworkError::Profile {
                source_name: spec.to_string(),
                problem: format!(
                    "{file}: hour {h}'s times keep other nodes or edges than the daily network \
                     does ({} nodes and {} edges against {} and {}): an edge without a usable \
                     time at that hour",
                    net.num_nodes(),
                    net.num_edges(),
                    base.num_nodes(),
                    base.num_edges()
                ),
            })
        })
        .collect()
}

/// Maps input node ids to dense indices, rejecting duplicates.
#[derive(Default)]
pub(crate) struct IdMap(HashMap<i64, u32>);

impl IdMap {
    pub(crate) fn insert(&mut self, id: i64, idx: u32) -> bool {
        self.0.insert(id, idx).is_none()
    }
    pub(crate) fn get(&self, id: i64) -> Option<u32> {
        self.0.get(&id).copied()
    }
}
