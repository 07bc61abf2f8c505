//! # ridepool-replay
//!
//! See a run. `ridepool replay RUN_DIR` turns a simulation folder written with
//! `--trajectories on` into
//!
//! * one self-contained HTML file ([`html`]) that works offline from `file://`: the road
//!   network is the map, vehicles move along the paths they really drove (interpolated
//!   between nodes, coloured by occupancy, rebalancing ones ringed, idle ones dimmed),
//!   waiting requests are coloured by how long they have waited, and a side panel follows the
//!   clock; the page is plain `<canvas>` 2D code of ours (`viewer/replay.js`), no library,
//!   no WebGL, no network;
//! * a PNG of one instant ([`figure`], plotters) for papers and docs.
//!
//! [`read`] parses the run folder, [`state`] computes the state at an instant from the
//! outputs alone (the page implements the same definitions; the browser test checks they
//! agree), [`blob`] packs what the page needs into typed arrays.

pub mod blob;
pub mod figure;
pub mod html;
pub mod read;
pub mod state;

pub use read::Run;

use std::path::PathBuf;

/// What can go wrong making a replay.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// A run file is missing or malformed (names the file, line and field).
    #[error(transparent)]
    Csv(#[from] ridepool_network::input::InputError),
    /// `summary.json` is missing or malformed.
    #[error("{}: {problem}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// The run has no trajectories.
    #[error("{}: no trajectories.csv.gz; run `ridepool simulate ... --trajectories on` (or set `trajectories = true` in the scenario) to record what the replay shows", .0.display())]
    NoTrajectories(PathBuf),
    /// The run's network cannot be loaded again.
    #[error("cannot load the run's network `{spec}` ({problem}); pass --network PATH")]
    Network {
        /// The network the scenario names.
        spec: String,
        /// Why.
        problem: String,
    },
    /// A time outside the run.
    #[error("{0}")]
    Time(String),
    /// Writing the output failed.
    #[error("writing {}: {problem}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// Why.
        problem: String,
    },
}

use ridepool_network::Seconds;

/// The replayed range: `[from, to]` within the run's span (defaults: the whole run).
pub fn range(
    run: &Run,
    from: Option<Seconds>,
    to: Option<Seconds>,
) -> Result<(Seconds, Seconds), ReplayError> {
    let (start, end) = run.span();
    let (a, b) = (from.unwrap_or(start), to.unwrap_or(end));
    let c = figure::clock;
    if a < start || a > end {
        return Err(ReplayError::Time(format!(
            "--from {} is outside the run ({}-{})",
            c(a),
            c(start),
            c(end)
        )));
    }
    if b < a {
        return Err(ReplayError::Time(format!(
            "--to {} is before --from {}",
            c(b),
            c(a)
        )));
    }
    Ok((a, b.min(end)))
}
