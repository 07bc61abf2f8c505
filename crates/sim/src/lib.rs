//! # ridepool-sim
//!
//! The fourth stage of the pipeline: simulate a fleet over a window, epoch by epoch, with the
//! dispatcher in the loop, and measure it.
//!
//! * [`config`]: the [`Scenario`] (TOML, unknown keys rejected; its `Default` is the embedded
//!   default scenario);
//! * [`load`]: scenario → network, oracle, requests, fleet;
//! * [`engine`]: the epoch loop; [`fleet`]: vehicles moving node by node; [`events`]: what
//!   happens;
//! * [`audit`]: an independent checker of every epoch's events;
//! * [`metrics`] and [`output`]: per-request, per-epoch and summary figures, written atomically;
//! * [`simulate`]: all of it for one scenario.

pub mod audit;
pub mod config;
pub mod engine;
pub mod events;
pub mod fleet;
pub mod load;
pub mod metrics;
pub mod output;

pub use config::{Method, Scenario, ScenarioError};
pub use engine::{Progress, RunParams, SimResult};
pub use metrics::Summary;

use ridepool_demand::history::HistoryModel;
use ridepool_dispatch::config::RebalancerKind;
use ridepool_dispatch::rebalance::one_to_one::OneToOneRebalancer;
use ridepool_dispatch::rebalance::proactive::ProactiveRebalancer;
use ridepool_dispatch::Dispatcher;
use ridepool_network::Seconds;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// The simulation crate's errors.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Bad scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Network problem.
    #[error(transparent)]
    Network(#[from] ridepool_network::NetworkError),
    /// Demand problem.
    #[error(transparent)]
    Demand(#[from] ridepool_demand::DemandError),
    /// Malformed input file.
    #[error(transparent)]
    Input(#[from] ridepool_network::input::InputError),
    /// Writing outputs failed.
    #[error("{path}: {problem}")]
    Output {
        /// File or directory.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
}

/// The dispatcher a scenario implies (the history model comes from [`load::Loaded`]).
pub fn dispatcher_for(s: &Scenario, history: Option<&HistoryModel>) -> Dispatcher {
    let cfg = s.dispatch_config();
    match (cfg.rebalancer, history) {
        (RebalancerKind::Proactive, Some(model)) => {
            let inner = OneToOneRebalancer::new(cfg.one_to_one.clone(), cfg.seed);
            let omega = Seconds::from_secs_f64(s.max_wait_s);
            let reb = ProactiveRebalancer::new(model.clone(), cfg.proactive.clone(), omega, inner);
            Dispatcher::with_rebalancer(cfg, Box::new(reb))
        }
        _ => Dispatcher::new(cfg),
    }
}

/// Runs a loaded scenario with the dispatcher its method and techniques select.
pub fn simulate(
    s: &Scenario,
    inputs: &load::Loaded,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> SimResult {
    let d = dispatcher_for(s, inputs.history.as_ref());
    simulate_with(s, inputs, &d, stop, progress)
}

/// Runs a loaded scenario with a given dispatcher (e.g. one with an injected solver).
pub fn simulate_with(
    s: &Scenario,
    inputs: &load::Loaded,
    d: &Dispatcher,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> SimResult {
    // Debugging aid: `RIDEPOOL_DUMP_SNAPSHOT=<seconds of day>:<file.json>` writes the
    // dispatcher's input of that epoch.
    let dump: Option<(Seconds, PathBuf)> =
        std::env::var("RIDEPOOL_DUMP_SNAPSHOT").ok().and_then(|v| {
            let (at, file) = v.split_once(':')?;
            Some((
                Seconds::from_secs_f64(at.parse().ok()?),
                PathBuf::from(file),
            ))
        });
    let params = RunParams {
        window: inputs.window,
        epoch: Seconds::from_secs_f64(s.epoch_s),
        omega: Seconds::from_secs_f64(s.max_wait_s),
        delta: Seconds::from_secs_f64(s.max_delay_s),
        capacity: s.capacity,
        audit: s.audit,
        capture_at: dump.as_ref().map(|d| d.0),
    };
    let mut r = engine::run(
        &inputs.net,
        inputs.oracle.as_ref(),
        d,
        &inputs.demand.requests,
        &inputs.fleet,
        &params,
        stop,
        progress,
    );
    if let (Some((_, file)), Some(snap)) = (&dump, &r.captured) {
        if let Ok(json) = serde_json::to_vec(snap) {
            let _ = std::fs::write(file, json);
        }
    }
    r.summary.method = s.method.to_string();
    r.summary.vehicles = s.vehicles;
    r.summary.capacity = s.capacity;
    r.summary.max_wait_s = s.max_wait_s;
    r.summary.max_delay_s = s.max_delay_s;
    r.summary.seed = s.seed;
    r
}
