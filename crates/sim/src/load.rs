//! Turning a [`Scenario`] into loaded inputs: network, oracle, requests and fleet positions.

use crate::config::{DemandSpec, HistorySpec, LinkTimes, Scenario, ScenarioError};
use crate::engine::RunInputs;
use crate::SimError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ridepool_demand::cluster::{k_for_walking_range, NodeClusters};
use ridepool_demand::history::{synth_history, HistoryModel};
use ridepool_demand::synth::{parse_weekday, synthesize, OdTable, SynthOptions};
use ridepool_demand::trips::{read_trips, ImportOptions, TripFormat};
use ridepool_demand::uniform::{self, UniformDemand};
use ridepool_demand::zones::ZoneMap;
use ridepool_demand::Request;
use ridepool_demand::{Demand, TimeWindow};
use ridepool_dispatch::config::RebalancerKind;
use ridepool_network::import::{self, LoadOptions};
use ridepool_network::input::{CsvFile, InputError};
use ridepool_network::oracle;
use ridepool_network::snap::Snapper;
use ridepool_network::Seconds;
use ridepool_network::{CleanReport, NodeId, RoadNetwork, TravelTimes, Warning};
use std::path::Path;
use std::sync::Arc;

/// Everything a run needs, loaded.
pub struct Loaded {
    /// The network.
    pub net: Arc<RoadNetwork>,
    /// Its travel times (one oracle, or hourly ones).
    pub times: TravelTimes,
    /// Requests in the window.
    pub demand: Demand,
    /// Initial vehicle nodes.
    pub fleet: Vec<NodeId>,
    /// The window.
    pub window: TimeWindow,
    /// What network cleaning did.
    pub network_report: CleanReport,
    /// The historical demand model (proactive rebalancing only).
    pub history: Option<HistoryModel>,
    /// Plausibility warnings of the inputs (network checks, snapping losses), one line each.
    pub warnings: Vec<String>,
    /// Wall time of building the oracle, s.
    pub oracle_build_s: f64,
    /// Wall time of the whole start-up (network, demand, oracle, history), s.
    pub startup_s: f64,
}

impl Loaded {
    /// What the epoch loop reads.
    pub fn run_inputs(&self) -> RunInputs<'_> {
        RunInputs {
            net: &self.net,
            times: &self.times,
            requests: &self.demand.requests,
            fleet_start: &self.fleet,
        }
    }
}

/// Loads the network only (shared by `load` and tools that need just the network), with its
/// plausibility warnings.
pub fn load_network(
    s: &Scenario,
) -> Result<(Arc<RoadNetwork>, CleanReport, Vec<Warning>), SimError> {
    let (net, rep, warnings) = import::load_checked(&s.network, &load_options(s))?;
    Ok((Arc::new(net), rep, warnings))
}

/// The scenario's choice of times among those the network files hold.
fn load_options(s: &Scenario) -> LoadOptions {
    LoadOptions {
        profile: s.network_profile,
        hour: s.network_hour,
    }
}

/// The 24 hourly networks of a profile and their plausibility warnings.
type Hours = (Vec<RoadNetwork>, Vec<Warning>);

/// With hourly link times, the [`Hours`].
fn load_hours(s: &Scenario, net: &RoadNetwork) -> Result<Option<Hours>, SimError> {
    if s.link_times == LinkTimes::Daily {
        return Ok(None);
    }
    let hours = import::load_hourly(
        &s.network,
        &load_options(s),
        net,
        s.hourly_factors.as_deref(),
    )?;
    let warnings = ridepool_network::plausibility::check_hours(net, &hours, &s.network);
    Ok(Some((hours, warnings)))
}

/// Loads every input of a scenario (validating it first).
pub fn load(s: &Scenario) -> Result<Loaded, SimError> {
    load_with(s, &mut |_| {})
}

/// [`load`], naming each start-up stage to `stage` before it begins (for progress output:
/// large networks and clustering can take seconds).
pub fn load_with(s: &Scenario, stage: &mut dyn FnMut(&str)) -> Result<Loaded, SimError> {
    let t_start = std::time::Instant::now();
    s.validate()?;
    s.check_paths()?;
    stage(&format!("reading network {}", s.network));
    let window = TimeWindow::parse(&s.window).map_err(|e| ScenarioError::Value {
        key: "window".into(),
        problem: e.to_string(),
    })?;
    let (net, network_report, net_warnings) = load_network(s)?;
    let mut warnings: Vec<String> = net_warnings.iter().map(Warning::to_string).collect();
    if s.link_times == LinkTimes::Hourly {
        stage("reading the hourly link times");
    }
    let hours = load_hours(s, &net)?;
    if let Some((_, w)) = &hours {
        warnings.extend(w.iter().map(Warning::to_string));
    }
    let source = demand_source(s);
    stage(&format!("reading demand ({source})"));
    let demand = load_demand(s, &net, window)?;
    if demand.requests.is_empty() {
        return Err(SimError::NoRequests {
            why: format!(
                "{source}: {}",
                demand.report.explain_empty(&s.window, s.max_snap_m)
            ),
        });
    }
    warnings.extend(
        demand
            .report
            .hints(s.max_snap_m)
            .into_iter()
            .map(|h| format!("{source}: {h}")),
    );
    let too_big = demand
        .requests
        .iter()
        .filter(|r| r.seats > s.capacity)
        .count();
    if too_big > 0 {
        warnings.push(format!(
            "{source}: {too_big} requests need more seats than a vehicle has ({}); they will be rejected",
            s.capacity
        ));
    }
    if s.strict && !warnings.is_empty() {
        return Err(SimError::Strict {
            count: warnings.len(),
            first: warnings[0].clone(),
        });
    }
    let fleet = match &s.initial_positions {
        Some(p) => read_positions(p, &net, s.vehicles)?,
        None => {
            let mut rng = ChaCha8Rng::seed_from_u64(s.seeds().fleet);
            (0..s.vehicles)
                .map(|_| NodeId(rng.random_range(0..net.num_nodes() as u32)))
                .collect()
        }
    };
    stage(&format!(
        "building the travel-time oracle ({} nodes)",
        net.num_nodes()
    ));
    let t_oracle = std::time::Instant::now();
    let budget = (s.oracle_memory_gb * 1e9) as u64;
    let times = match hours {
        None => TravelTimes::fixed(oracle::build_within(net.clone(), s.oracle, budget)?),
        Some((hours, _)) => {
            TravelTimes::hourly_over(hours, s.oracle, budget, Some(leg_span(s, window)))?
        }
    };
    let oracle_build_s = t_oracle.elapsed().as_secs_f64();
    let history = match (s.techniques().rebalancer, &s.history) {
        (RebalancerKind::Proactive, Some(h)) => Some(load_history(s, h, &net, window, stage)?),
        _ => None,
    };
    Ok(Loaded {
        net,
        times,
        demand,
        fleet,
        window,
        network_report,
        history,
        warnings,
        oracle_build_s,
        startup_s: t_start.elapsed().as_secs_f64(),
    })
}

/// The instants a run's legs can depart in: from the window's start to its end plus
/// `Ω + Δ` and [`LEG_SPAN_MARGIN_S`] for the longest ride (a request made at the window's end
/// is dropped off by then). The lower metric of hourly times covers these hours only; an epoch
/// past them is counted in `epochs.csv`'s `travel_time_fallbacks`.
pub fn leg_span(s: &Scenario, window: TimeWindow) -> (Seconds, Seconds) {
    let tail = s.max_wait_s + s.max_delay_s + LEG_SPAN_MARGIN_S;
    (window.start, window.end + Seconds::from_secs_f64(tail))
}

/// Allowance for the longest direct ride past the window, s (Manhattan's longest is under an
/// hour even at its slowest hour).
pub const LEG_SPAN_MARGIN_S: f64 = 2.0 * 3600.0;

/// Where the scenario's requests come from, for messages.
pub fn demand_source(s: &Scenario) -> String {
    match (&s.requests, &s.demand) {
        (Some(p), _) => p.display().to_string(),
        (None, DemandSpec::Uniform { .. }) => "uniform demand".into(),
        (None, DemandSpec::Zones { od, .. }) => format!("zone demand ({})", od.display()),
        (None, DemandSpec::Gravity(_)) => "gravity demand".into(),
    }
}

/// Builds the history model: the days, the node clusters, `P(n | cluster, interval)`.
pub fn load_history(
    s: &Scenario,
    h: &HistorySpec,
    net: &RoadNetwork,
    window: TimeWindow,
    stage: &mut dyn FnMut(&str),
) -> Result<HistoryModel, SimError> {
    stage("reading history days");
    let days: Vec<Vec<Request>> = match (h.synth, &s.demand) {
        (Some(n), DemandSpec::Zones { .. }) => {
            let (od, zones, opts) = zone_model(s, net, window)?;
            synth_history(&od, &zones, &opts, n)?
        }
        (Some(_), _) => {
            return Err(ScenarioError::Value {
                key: "history.synth".into(),
                problem: "needs demand.kind = \"zones\"".into(),
            }
            .into())
        }
        (None, _) => {
            let snapper = Snapper::new(net, s.max_snap_m);
            let opts = ImportOptions {
                format: s.columns.clone().map(TripFormat::Mapped),
                max_snap_m: s.max_snap_m,
                ..Default::default()
            };
            let minus = match &h.minus {
                Some(p) => Some(read_trips(p, net, &snapper, &opts)?),
                None => None,
            };
            let mut days = Vec::new();
            for f in &h.files {
                let d = read_trips(f, net, &snapper, &opts)?;
                let reqs = match &minus {
                    Some(m) => d.minus(m),
                    None => d.requests.clone(),
                };
                if h.split_by_date {
                    let kept = Demand::from_unsorted(reqs, Default::default());
                    days.extend(kept.split_by_date().into_iter().map(|(_, r)| r));
                } else {
                    days.push(reqs);
                }
            }
            days
        }
    };
    let p = &s.dispatch.proactive;
    let k = if p.clusters > 0 {
        p.clusters
    } else {
        k_for_walking_range(net, p.alpha_m)?
    };
    stage(&format!(
        "clustering {} nodes into {k} clusters (walking range {} m)",
        net.num_nodes(),
        p.alpha_m
    ));
    let clusters = NodeClusters::kmeans(net, k, s.seeds().history_clusters)?;
    Ok(HistoryModel::build(
        days.iter().map(Vec::as_slice),
        clusters,
        Seconds::from_secs_f64(p.interval_s),
    )?)
}

/// The scenario's requests in its window.
pub fn load_demand(
    s: &Scenario,
    net: &RoadNetwork,
    window: TimeWindow,
) -> Result<Demand, SimError> {
    Ok(match (&s.requests, &s.demand) {
        (Some(path), _) => {
            let snapper = Snapper::new(net, s.max_snap_m);
            let opts = ImportOptions {
                format: s.columns.clone().map(TripFormat::Mapped),
                window: Some(window),
                sample: s.sample,
                seed: s.seeds().trip_sampling,
                max_snap_m: s.max_snap_m,
            };
            read_trips(path, net, &snapper, &opts)?
        }
        (
            None,
            DemandSpec::Uniform {
                per_hour,
                min_distance_m,
            },
        ) => uniform::generate(
            net,
            &UniformDemand {
                per_hour: *per_hour,
                min_distance_m: *min_distance_m,
            },
            window,
            s.seeds().demand,
        ),
        (None, DemandSpec::Zones { .. }) => {
            let (od, zones, opts) = zone_model(s, net, window)?;
            cut(synthesize(&od, &zones, &opts)?.0, window)
        }
        (None, DemandSpec::Gravity(g)) => {
            let day = s.demand.day_window()?.unwrap_or(window);
            cut(g.synthesize(net, day, s.seeds().demand)?.0, window)
        }
    })
}

/// The zone model of a `demand.kind = "zones"` scenario: OD counts of its weekday, zones on
/// the network, and synthesis options over its day window.
fn zone_model(
    s: &Scenario,
    net: &RoadNetwork,
    window: TimeWindow,
) -> Result<(OdTable, ZoneMap, SynthOptions), SimError> {
    let DemandSpec::Zones {
        zones,
        od,
        weekday,
        total,
        scale,
        ..
    } = &s.demand
    else {
        return Err(ScenarioError::Value {
            key: "demand.kind".into(),
            problem: "zone synthesis needs demand.kind = \"zones\"".into(),
        }
        .into());
    };
    let dow = parse_weekday(weekday)?;
    let zones = ZoneMap::read(zones, net)?;
    let od = OdTable::read(od, dow)?;
    let day = s.demand.day_window()?.unwrap_or(window);
    Ok((
        od,
        zones,
        SynthOptions {
            window: day,
            total: *total,
            scale: *scale,
            seed: s.seeds().demand,
        },
    ))
}

/// The requests of `d` inside `window`, renumbered; rows outside are counted as dropped.
fn cut(d: Demand, window: TimeWindow) -> Demand {
    let mut report = d.report;
    let (inside, outside): (Vec<Request>, Vec<Request>) = d
        .requests
        .into_iter()
        .partition(|r| window.contains(r.time));
    for _ in &outside {
        report.drop_row(ridepool_demand::DropReason::OutsideWindow);
    }
    report.kept = inside.len() as u64;
    Demand::from_unsorted(inside, report)
}

/// Reads `n` initial positions from a CSV with a `node` column (cycled if shorter).
fn read_positions(path: &Path, net: &RoadNetwork, n: usize) -> Result<Vec<NodeId>, SimError> {
    let mut f = CsvFile::open(path, true)?;
    let col = f
        .headers()
        .and_then(|h| h.iter().position(|c| c.eq_ignore_ascii_case("node")))
        .ok_or_else(|| InputError::line(path, 1, "no `node` column"))?;
    let ncols = f.headers().map_or(1, <[String]>::len);
    let names: Vec<String> = f.headers().map(<[String]>::to_vec).unwrap_or_default();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut nodes = Vec::new();
    while let Some(row) = f.next_row(&names, ncols, ncols)? {
        let id: i64 = row.parse(col)?;
        let node = net
            .node_by_external(id)
            .ok_or_else(|| row.error(col, format!("node {id} is not in the network")))?;
        nodes.push(node);
    }
    if nodes.is_empty() {
        return Err(InputError::file(path, "no positions").into());
    }
    Ok((0..n).map(|i| nodes[i % nodes.len()]).collect())
}
