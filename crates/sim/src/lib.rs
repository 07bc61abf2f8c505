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
//! * [`hooks`]: user decisions in the loop (request acceptance, rebalancing targets);
//! * [`metrics`] and [`output`]: per-request, per-epoch and summary figures, written atomically;
//! * [`seeds`]: every random stream, derived from the scenario's seed in one place;
//! * [`trajectory`]: legs and plan changes for replays (`trajectories = true`);
//! * [`simulate`]: all of it for one scenario.

pub mod audit;
pub mod config;
pub mod engine;
mod error;
pub mod events;
pub mod fleet;
pub mod hooks;
pub mod load;
pub mod metrics;
pub mod output;
pub mod seeds;
pub mod trajectory;

pub use config::{Method, Scenario, ScenarioError};
pub use engine::{EpochLoop, LiveError, Progress, RequestStatus, RunInputs, RunParams, SimResult};
pub use error::SimError;
pub use metrics::Summary;

use ridepool_dispatch::Dispatcher;
use ridepool_network::Seconds;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// The dispatcher a scenario implies (the history model comes from [`load::Loaded`]; proactive
/// rebalancing without one is an error).
pub fn dispatcher_for(s: &Scenario, inputs: &load::Loaded) -> Result<Dispatcher, SimError> {
    Ok(Dispatcher::new(
        s.dispatch_config()?,
        inputs.history.as_ref(),
    )?)
}

/// The run parameters of a scenario.
pub fn run_params(s: &Scenario, inputs: &load::Loaded) -> Result<RunParams, SimError> {
    Ok(RunParams {
        window: inputs.window,
        epoch: Seconds::from_secs_f64(s.epoch_s),
        limits: s.limits()?,
        capacity: s.capacity,
        audit: s.audit,
        capture_at: None,
        trajectories: s.trajectories,
    })
}

/// Runs a loaded scenario with the dispatcher its method and techniques select.
pub fn simulate(
    s: &Scenario,
    inputs: &load::Loaded,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<SimResult, SimError> {
    let d = dispatcher_for(s, inputs)?;
    simulate_with(s, inputs, &d, stop, progress)
}

/// Completes a run's summary with what the engine does not know: the scenario's settings,
/// the start-up's warnings and times, the oracle. Every way of running a scenario (`simulate`,
/// stepping an [`engine::EpochLoop`]) ends with it.
pub fn fill_summary(s: &Scenario, inputs: &load::Loaded, r: &mut SimResult) {
    r.summary.method = s.method.to_string();
    r.summary.vehicles = s.vehicles;
    r.summary.capacity = s.capacity;
    r.summary.max_wait_s = s.max_wait_s;
    r.summary.max_delay_s = s.max_delay_s;
    r.summary.seed = s.seed;
    r.summary.warnings = inputs.warnings.clone();
    r.summary.version = env!("CARGO_PKG_VERSION").to_string();
    let ts = inputs.times.stats();
    r.summary.oracle = inputs.times.backend();
    r.summary.oracle_build_s = inputs.oracle_build_s;
    r.summary.oracle_bytes = ts.peak_bytes;
    r.summary.hourly_oracle_builds = ts.builds;
    r.summary.hourly_oracle_build_s = ts.build_s;
    r.summary.startup_s = inputs.startup_s;
    r.summary.scenario = Some(s.clone());
}

/// The dispatcher's input of the epoch at `at` (a real mid-run state, for benchmarks and
/// tests), simulated with the scenario's dispatcher from the window's start; `None` if no
/// epoch starts then.
pub fn capture(
    s: &Scenario,
    inputs: &load::Loaded,
    at: Seconds,
) -> Result<Option<ridepool_dispatch::Snapshot>, SimError> {
    let params = RunParams {
        capture_at: Some(at),
        ..run_params(s, inputs)?
    };
    let d = dispatcher_for(s, inputs)?;
    let stop = AtomicBool::new(false);
    Ok(engine::run(inputs.run_inputs(), &d, &params, &stop, &mut |_| {}).captured)
}

/// Runs a loaded scenario with a given dispatcher (e.g. one with an injected solver).
pub fn simulate_with(
    s: &Scenario,
    inputs: &load::Loaded,
    d: &Dispatcher,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<SimResult, SimError> {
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
        capture_at: dump.as_ref().map(|d| d.0),
        ..run_params(s, inputs)?
    };
    let mut r = engine::run(inputs.run_inputs(), d, &params, stop, progress);
    if let (Some((_, file)), Some(snap)) = (&dump, &r.captured) {
        if let Ok(json) = serde_json::to_vec(snap) {
            let _ = std::fs::write(file, json);
        }
    }
    fill_summary(s, inputs, &mut r);
    Ok(r)
}
