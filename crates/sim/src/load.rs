//! Turning a [`Scenario`] into loaded inputs: network, oracle, requests and fleet positions.

use crate::config::{DemandSpec, Scenario, ScenarioError};
use crate::SimError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ridepool_demand::synth::{parse_weekday, synthesize, OdTable, SynthOptions};
use ridepool_demand::trips::{read_trips, ImportOptions};
use ridepool_demand::uniform::{self, UniformDemand};
use ridepool_demand::zones::ZoneMap;
use ridepool_demand::{Demand, TimeWindow};
use ridepool_network::import::{self, LoadOptions};
use ridepool_network::input::{CsvFile, InputError};
use ridepool_network::oracle::{self, Backend};
use ridepool_network::snap::Snapper;
use ridepool_network::{CleanReport, NodeId, RoadNetwork, TravelTimeOracle};
use std::path::Path;
use std::sync::Arc;

/// Everything a run needs, loaded.
pub struct Loaded {
    /// The network.
    pub net: Arc<RoadNetwork>,
    /// Its oracle.
    pub oracle: Arc<dyn TravelTimeOracle>,
    /// Requests in the window.
    pub demand: Demand,
    /// Initial vehicle nodes.
    pub fleet: Vec<NodeId>,
    /// The window.
    pub window: TimeWindow,
    /// What network cleaning did.
    pub network_report: CleanReport,
}

/// Salt so that fleet placement and demand use different random streams from one seed.
const FLEET_SALT: u64 = 0xF1EE_7000_0000_0001;

/// Loads the network only (shared by `load` and tools that need just the network).
pub fn load_network(s: &Scenario) -> Result<(Arc<RoadNetwork>, CleanReport), SimError> {
    let opts = LoadOptions {
        profile: s.network_profile,
        hour: s.network_hour,
    };
    let (net, rep) = import::load(&s.network, &opts)?;
    Ok((Arc::new(net), rep))
}

/// Loads every input of a scenario (validating it first).
pub fn load(s: &Scenario) -> Result<Loaded, SimError> {
    s.validate()?;
    let window = TimeWindow::parse(&s.window).map_err(|e| ScenarioError::Value {
        key: "window".into(),
        problem: e.to_string(),
    })?;
    let (net, network_report) = load_network(s)?;
    let demand = load_demand(s, &net, window)?;
    let fleet = match &s.initial_positions {
        Some(p) => read_positions(p, &net, s.vehicles)?,
        None => {
            let mut rng = ChaCha8Rng::seed_from_u64(s.seed ^ FLEET_SALT);
            (0..s.vehicles)
                .map(|_| NodeId(rng.random_range(0..net.num_nodes() as u32)))
                .collect()
        }
    };
    let oracle = oracle::build(net.clone(), Backend::Auto);
    Ok(Loaded {
        net,
        oracle,
        demand,
        fleet,
        window,
        network_report,
    })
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
                window: Some(window),
                sample: s.sample,
                seed: s.seed,
                max_snap_m: s.max_snap_m,
                ..Default::default()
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
            s.seed,
        ),
        (
            None,
            DemandSpec::Zones {
                zones,
                od,
                weekday,
                total,
                scale,
            },
        ) => {
            let dow = parse_weekday(weekday)?;
            let zones = ZoneMap::read(zones, net)?;
            let od = OdTable::read(od, dow)?;
            synthesize(
                &od,
                &zones,
                &SynthOptions {
                    window,
                    total: *total,
                    scale: *scale,
                    seed: s.seed,
                },
            )?
            .0
        }
    })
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
