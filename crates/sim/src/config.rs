//! The scenario: everything a simulation run is made of, as one typed struct read from TOML
//! (unknown keys rejected). Absent keys take the embedded default scenario's values.

use crate::seeds::Seeds;
use ridepool_dispatch::config::{
    DispatchConfig, DispatchTuning, Partition, Pruning, RebalancerKind, ServiceLimits, Techniques,
};
use ridepool_network::import::{self, DayProfile};
use ridepool_network::oracle::Backend;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The dispatch method: a preset of techniques (each can be overridden for ablations).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// PNAS 2017: at-arrival deadline checks, no cache, no partition, PNAS rebalancing.
    #[default]
    Original,
    /// The paper's speed-ups: proactive checks, feasibility cache, k-means partition, and the
    /// one-to-one capped rebalancing.
    Speedup,
    /// `speedup` plus proactive rebalancing from historical demand.
    Proactive,
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "original" => Ok(Method::Original),
            "speedup" | "speed-up" => Ok(Method::Speedup),
            "proactive" | "speedup+proactive" => Ok(Method::Proactive),
            _ => Err(format!(
                "unknown method `{s}` (original, speedup, proactive)"
            )),
        }
    }
}

impl Method {
    /// The techniques the method stands for.
    pub fn preset(self) -> Techniques {
        let speedup = Techniques {
            pruning: Pruning::LookAhead,
            cache: true,
            partition: Partition::Kmeans,
            rebalancer: RebalancerKind::OneToOne,
        };
        match self {
            Method::Original => Techniques {
                pruning: Pruning::AtArrival,
                cache: false,
                partition: Partition::None,
                rebalancer: RebalancerKind::Pnas,
            },
            Method::Speedup => speedup,
            Method::Proactive => Techniques {
                rebalancer: RebalancerKind::Proactive,
                ..speedup
            },
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::Original => "original",
            Method::Speedup => "speedup",
            Method::Proactive => "proactive",
        })
    }
}

/// Historical days for proactive rebalancing.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HistorySpec {
    /// Trip files, each one day (or split by their date column with `split_by_date`).
    pub files: Vec<PathBuf>,
    /// Requests also in this file are removed from the history (e.g. the test day itself,
    /// for nested samples: `requests_20 ∖ requests_10`).
    pub minus: Option<PathBuf>,
    /// Split each file into days by its date column.
    pub split_by_date: bool,
    /// N days synthesized from the scenario's zone demand, with seeds other than the test day's.
    pub synth: Option<usize>,
}

impl HistorySpec {
    /// Parses the `--history` flag: `synth:N` or comma-separated files.
    pub fn parse(s: &str) -> Result<Self, String> {
        if let Some(n) = s.strip_prefix("synth:") {
            let n: usize = n
                .parse()
                .map_err(|_| format!("--history `{s}`: N must be a whole number"))?;
            if n == 0 {
                return Err("--history synth:N needs N ≥ 1".into());
            }
            return Ok(HistorySpec {
                synth: Some(n),
                ..Default::default()
            });
        }
        let files: Vec<PathBuf> = s
            .split(',')
            .filter(|f| !f.is_empty())
            .map(PathBuf::from)
            .collect();
        if files.is_empty() {
            return Err("--history: give files or synth:N".into());
        }
        Ok(HistorySpec {
            files,
            ..Default::default()
        })
    }
}

/// Overrides of a method's preset, for ablations (absent: the preset's choice). TOML table
/// `[techniques]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TechniqueOverrides {
    /// Rebalancing policy.
    pub rebalancer: Option<RebalancerKind>,
    /// Feasibility cache.
    pub cache: Option<bool>,
    /// Deadline checks of the route search (`look-ahead` = the paper's proactive checks).
    pub pruning: Option<Pruning>,
    /// RV partition.
    pub partition: Option<Partition>,
}

/// Where requests come from when no trip file is given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum DemandSpec {
    /// Uniform random origins and destinations at a constant rate.
    Uniform {
        /// Requests per hour.
        per_hour: f64,
        /// Minimum origin–destination distance, metres.
        #[serde(default = "default_min_m")]
        min_distance_m: f64,
    },
    /// A gravity model over weighted points or zones (any city; no trips or OD counts
    /// needed), spread over the day by an hourly profile: see `ridepool_demand::gravity`.
    Gravity(ridepool_demand::gravity::GravitySpec),
    /// Poisson synthesis from zone-level OD counts.
    Zones {
        /// GeoJSON zones.
        zones: PathBuf,
        /// OD counts CSV.
        od: PathBuf,
        /// Weekday, `mon`..`fri`.
        #[serde(default = "default_weekday")]
        weekday: String,
        /// Expected total in the window.
        #[serde(default)]
        total: Option<f64>,
        /// Scale on the counts (default 1/50).
        #[serde(default)]
        scale: Option<f64>,
        /// The window `total` refers to, `HH:MM-HH:MM` (default: the simulated window). The
        /// day is drawn over this window and the simulated window cut from it, so a shorter
        /// simulated window sees the same requests as the full day in that time.
        #[serde(default)]
        day_window: Option<String>,
    },
}

impl DemandSpec {
    /// The window a synthesized day is drawn over (`demand.day_window`), parsed; `None` when
    /// not set (the simulated window is used) or for uniform demand.
    pub fn day_window(&self) -> Result<Option<ridepool_demand::TimeWindow>, ScenarioError> {
        let w = match self {
            DemandSpec::Zones { day_window, .. } => day_window.as_deref(),
            DemandSpec::Gravity(g) => g.day_window.as_deref(),
            DemandSpec::Uniform { .. } => None,
        };
        w.map(|w| {
            ridepool_demand::TimeWindow::parse(w).map_err(|e| ScenarioError::Value {
                key: "demand.day_window".into(),
                problem: e.to_string(),
            })
        })
        .transpose()
    }
}

fn default_min_m() -> f64 {
    500.0
}
fn default_weekday() -> String {
    "mon".into()
}

/// Which link times a run uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinkTimes {
    /// One time per link (the daily mean of an hourly profile).
    #[default]
    Daily,
    /// The hour's time, per leg by the hour it starts in.
    Hourly,
}

impl std::str::FromStr for LinkTimes {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "daily" => Ok(LinkTimes::Daily),
            "hourly" => Ok(LinkTimes::Hourly),
            _ => Err(format!("unknown link times `{s}` (daily, hourly)")),
        }
    }
}

impl std::fmt::Display for LinkTimes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LinkTimes::Daily => "daily",
            LinkTimes::Hourly => "hourly",
        })
    }
}

/// A simulation scenario. `Scenario::default()` is the embedded default scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Network path or `grid…` spec.
    pub network: String,
    /// PNAS networks: hour of the day's link times (none = daily mean).
    pub network_hour: Option<u8>,
    /// PNAS networks: day profile.
    pub network_profile: DayProfile,
    /// Link times: `daily` (one time per link, the day's mean: the paper's setting) or
    /// `hourly` (the day profile's time of each hour, under the leg rule of
    /// `ridepool_network::oracle::timed`; PNAS networks).
    pub link_times: LinkTimes,
    /// OSM networks with `link_times = "hourly"`: the table of hourly factors per road class
    /// (`highway,f0,…,f23`, docs/formats.md).
    pub hourly_factors: Option<PathBuf>,
    /// Travel-time oracle: `auto` (the all-pairs table up to 20,000 nodes when it fits the
    /// budget, else the customizable contraction hierarchy), `matrix`, `cch`, `ch`, `dijkstra`.
    pub oracle: Backend,
    /// Memory budget of the oracle, GB: `auto` never picks a table above it and an explicit
    /// `matrix` above it is an error.
    pub oracle_memory_gb: f64,
    /// Trip file (none = use `demand`).
    pub requests: Option<PathBuf>,
    /// Synthetic demand when there is no trip file.
    pub demand: DemandSpec,
    /// Trip files (and history files): the column names of a coordinate trip file in a
    /// layout that is not recognised (`[columns]` with `time`, `pickup_lon`, `pickup_lat`,
    /// `dropoff_lon`, `dropoff_lat`, optional `date`, `id`).
    pub columns: Option<ridepool_demand::trips::ColumnMap>,
    /// Trip files: keep each request with this probability.
    pub sample: Option<f64>,
    /// Trip files: snapping limit, metres.
    pub max_snap_m: f64,
    /// Simulated window, `HH:MM-HH:MM` (requests outside are not loaded).
    pub window: String,
    /// Fleet size.
    pub vehicles: usize,
    /// Seats per vehicle.
    pub capacity: u8,
    /// Initial vehicle nodes: a CSV with a `node` column of network node ids (none = random).
    pub initial_positions: Option<PathBuf>,
    /// Ω, seconds.
    pub max_wait_s: f64,
    /// Δ, seconds.
    pub max_delay_s: f64,
    /// Epoch length, seconds.
    pub epoch_s: f64,
    /// Dispatch method.
    pub method: Method,
    /// Overrides of the method's techniques.
    pub techniques: TechniqueOverrides,
    /// History for proactive rebalancing.
    pub history: Option<HistorySpec>,
    /// Seed of everything random; the streams are derived from it in [`crate::seeds`].
    pub seed: u64,
    /// Worker threads (0 = one per core).
    pub threads: usize,
    /// Run the auditor after every epoch.
    pub audit: bool,
    /// Write `trajectories.csv.gz` and `plans.csv.gz` (what `ridepool replay` shows; about 6
    /// bytes per edge driven, see [`crate::trajectory`]).
    pub trajectories: bool,
    /// Treat plausibility warnings (network units, directedness, coordinates; trips that
    /// mostly fail to snap) as errors.
    pub strict: bool,
    /// Dispatcher knobs (`[dispatch]`; defined once, in the dispatch crate).
    pub dispatch: DispatchTuning,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            network: "grid:20x20".into(),
            network_hour: None,
            network_profile: DayProfile::Weekday,
            link_times: LinkTimes::Daily,
            hourly_factors: None,
            oracle: Backend::Auto,
            oracle_memory_gb: 4.0,
            requests: None,
            demand: DemandSpec::Uniform {
                per_hour: 1200.0,
                min_distance_m: default_min_m(),
            },
            columns: None,
            sample: None,
            max_snap_m: 250.0,
            window: "08:00-08:15".into(),
            vehicles: 40,
            capacity: 4,
            initial_positions: None,
            max_wait_s: 300.0,
            max_delay_s: 600.0,
            epoch_s: 30.0,
            method: Method::Original,
            techniques: TechniqueOverrides::default(),
            history: None,
            seed: 1,
            threads: 0,
            audit: true,
            trajectories: false,
            strict: false,
            dispatch: DispatchTuning::default(),
        }
    }
}

/// TOML that does not parse, or has unknown keys or wrong types: the parser's message as one
/// line, with the line it points at.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{message}", line.map(|l| format!("line {l}: ")).unwrap_or_default())]
pub struct TomlError {
    /// 1-based line, when the parser names a position.
    pub line: Option<usize>,
    /// What is wrong (names the key).
    pub message: String,
}

impl TomlError {
    /// From a parser error on `text`.
    pub fn new(text: &str, e: &toml::de::Error) -> Self {
        TomlError {
            line: e
                .span()
                .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1),
            message: e.message().replace('\n', " "),
        }
    }
}

/// A scenario that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// A scenario file that cannot be read.
    #[error("{}: {problem}", path.display())]
    Read {
        /// File.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
    /// TOML that does not parse or has unknown keys (`path` when it came from a file).
    #[error("{}{source}", path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default())]
    Toml {
        /// File.
        path: Option<PathBuf>,
        /// The parser's complaint.
        source: TomlError,
    },
    /// A value out of range or inconsistent with another.
    #[error("scenario key `{key}`: {problem}")]
    Value {
        /// Key.
        key: String,
        /// What is wrong.
        problem: String,
    },
}

impl Scenario {
    /// Reads a TOML scenario file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Read {
            path: path.into(),
            problem: e.to_string(),
        })?;
        let mut s: Scenario = toml::from_str(&text).map_err(|e| ScenarioError::Toml {
            path: Some(path.into()),
            source: TomlError::new(&text, &e),
        })?;
        s.resolve_relative_to(path.parent().unwrap_or(std::path::Path::new("")));
        Ok(s)
    }

    /// Makes every relative path of the scenario relative to `dir` (the folder of the file it
    /// was read from), as other tools' configuration files do. Absolute paths and `grid…`
    /// specs are left alone.
    pub fn resolve_relative_to(&mut self, dir: &std::path::Path) {
        if dir.as_os_str().is_empty() {
            return;
        }
        let fix = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = dir.join(&*p);
            }
        };
        if !import::is_grid_spec(&self.network) {
            let mut p = PathBuf::from(&self.network);
            fix(&mut p);
            self.network = p.to_string_lossy().into_owned();
        }
        for (_, p) in self.path_fields() {
            fix(p);
        }
    }

    /// Every file path of the scenario but the network's, with its key: the one list that
    /// resolving and checking paths both walk.
    fn path_fields(&mut self) -> Vec<(&'static str, &mut PathBuf)> {
        let mut out: Vec<(&'static str, &mut PathBuf)> = Vec::new();
        if let Some(p) = self.requests.as_mut() {
            out.push(("requests", p));
        }
        if let Some(p) = self.initial_positions.as_mut() {
            out.push(("initial_positions", p));
        }
        if let Some(p) = self.hourly_factors.as_mut() {
            out.push(("hourly_factors", p));
        }
        match &mut self.demand {
            DemandSpec::Zones { zones, od, .. } => {
                out.push(("demand.zones", zones));
                out.push(("demand.od", od));
            }
            DemandSpec::Gravity(g) => {
                let keyed = [
                    ("demand.points", &mut g.points),
                    ("demand.zones", &mut g.zones),
                    ("demand.od", &mut g.od),
                    ("demand.profile", &mut g.profile),
                ];
                out.extend(
                    keyed
                        .into_iter()
                        .filter_map(|(k, p)| p.as_mut().map(|p| (k, p))),
                );
            }
            DemandSpec::Uniform { .. } => {}
        }
        if let Some(h) = self.history.as_mut() {
            out.extend(h.files.iter_mut().map(|p| ("history.files", p)));
            if let Some(p) = h.minus.as_mut() {
                out.push(("history.minus", p));
            }
        }
        out
    }

    /// Every input path the scenario reads, with its key (demand files only when there is no
    /// trip file).
    pub fn input_paths(&self) -> Vec<(&'static str, PathBuf)> {
        let mut out = Vec::new();
        if !import::is_grid_spec(&self.network) {
            out.push(("network", PathBuf::from(&self.network)));
        }
        let uses_demand = self.requests.is_none();
        let mut copy = self.clone();
        out.extend(
            copy.path_fields()
                .into_iter()
                .filter(|(k, _)| uses_demand || !k.starts_with("demand."))
                .map(|(k, p)| (k, p.clone())),
        );
        out
    }

    /// Checks that every input path exists; the error names the key and the resolved path.
    pub fn check_paths(&self) -> Result<(), ScenarioError> {
        for (key, p) in self.input_paths() {
            if !p.exists() {
                let shown = std::path::absolute(&p).unwrap_or(p);
                return Err(ScenarioError::Value {
                    key: key.into(),
                    problem: format!("{}: no such file or directory", shown.display()),
                });
            }
        }
        Ok(())
    }

    /// Parses TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Toml {
            path: None,
            source: TomlError::new(text, &e),
        })
    }

    /// The method's techniques with the overrides applied.
    pub fn techniques(&self) -> Techniques {
        let preset = self.method.preset();
        let o = &self.techniques;
        Techniques {
            pruning: o.pruning.unwrap_or(preset.pruning),
            cache: o.cache.unwrap_or(preset.cache),
            partition: o.partition.unwrap_or(preset.partition),
            rebalancer: o.rebalancer.unwrap_or(preset.rebalancer),
        }
    }

    /// Ω and Δ, checked (positive, Δ ≥ Ω): the one conversion of the two to seconds.
    pub fn limits(&self) -> Result<ServiceLimits, ScenarioError> {
        ServiceLimits::from_secs(self.max_wait_s, self.max_delay_s).map_err(|e| {
            ScenarioError::Value {
                key: e.key,
                problem: e.problem,
            }
        })
    }

    /// The run's random streams.
    pub fn seeds(&self) -> Seeds {
        Seeds::from_seed(self.seed)
    }

    /// The dispatcher configuration this scenario implies.
    pub fn dispatch_config(&self) -> Result<DispatchConfig, ScenarioError> {
        Ok(DispatchConfig {
            techniques: self.techniques(),
            tuning: self.dispatch.clone(),
            limits: self.limits()?,
            seed: self.seeds().dispatch,
        })
    }

    /// Checks every value and the consistency between them.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let err = |k: &str, p: String| {
            Err(ScenarioError::Value {
                key: k.into(),
                problem: p,
            })
        };
        if self.vehicles == 0 {
            return err("vehicles", "must be at least 1".into());
        }
        if !(1..=ridepool_demand::MAX_SEATS).contains(&self.capacity) {
            return err(
                "capacity",
                format!(
                    "{} is not in 1..={}",
                    self.capacity,
                    ridepool_demand::MAX_SEATS
                ),
            );
        }
        if !(self.epoch_s.is_finite() && self.epoch_s >= 1.0) {
            return err("epoch_s", format!("{} must be at least 1 s", self.epoch_s));
        }
        if !(self.oracle_memory_gb.is_finite() && self.oracle_memory_gb > 0.0) {
            return err("oracle_memory_gb", "must be positive".into());
        }
        if !(self.max_snap_m.is_finite() && self.max_snap_m > 0.0) {
            return err("max_snap_m", "must be positive".into());
        }
        if let Some(p) = self.sample {
            if !(p > 0.0 && p <= 1.0) {
                return err("sample", format!("{p} is not in (0, 1]"));
            }
        }
        self.limits()?;
        if self.techniques().rebalancer == RebalancerKind::Proactive {
            match &self.history {
                None => {
                    return err(
                        "history",
                        "proactive rebalancing needs history (files or synth = N)".into(),
                    )
                }
                Some(h)
                    if h.synth.is_some() && !matches!(self.demand, DemandSpec::Zones { .. }) =>
                {
                    return err(
                        "history.synth",
                        "synthesized history needs `demand.kind = \"zones\"`".into(),
                    )
                }
                Some(h) if h.synth.is_none() && h.files.is_empty() => {
                    return err("history", "give files or synth = N".into())
                }
                _ => {}
            }
        }
        ridepool_demand::TimeWindow::parse(&self.window).map_err(|e| ScenarioError::Value {
            key: "window".into(),
            problem: e.to_string(),
        })?;
        if let DemandSpec::Gravity(g) = &self.demand {
            g.validate().map_err(|p| ScenarioError::Value {
                key: "demand".into(),
                problem: p,
            })?;
        }
        self.demand.day_window()?;
        if let DemandSpec::Uniform { per_hour, .. } = self.demand {
            if !(per_hour.is_finite() && per_hour > 0.0) {
                return err("demand.per_hour", format!("{per_hour} must be positive"));
            }
        }
        self.dispatch.validate().map_err(|e| ScenarioError::Value {
            key: format!("dispatch.{}", e.key),
            problem: e.problem,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_and_unknown_keys_fail() {
        let d = Scenario::default();
        let text = toml::to_string(&d).expect("ser");
        assert_eq!(Scenario::from_toml(&text).expect("de"), d);
        let e = Scenario::from_toml("vehicles = 10\ncolour = 3\n")
            .expect_err("unknown")
            .to_string();
        assert!(e.contains("line 2") && e.contains("colour"), "{e}");
        assert!(Scenario::from_toml("[dispatch]\nfoo = 1").is_err());
        let s = Scenario {
            max_delay_s: 100.0,
            max_wait_s: 200.0,
            ..Default::default()
        };
        assert!(s.validate().is_err());
        assert!(Scenario {
            capacity: 0,
            ..Default::default()
        }
        .validate()
        .is_err());
        assert!(Scenario::default().validate().is_ok());
    }
}
