//! The simulation crate's errors.

use crate::config::ScenarioError;
use std::path::PathBuf;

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
    /// The dispatcher cannot be built as configured.
    #[error(transparent)]
    Dispatch(#[from] ridepool_dispatch::DispatchError),
    /// Nothing to simulate: the demand has no request in the window.
    #[error("{why}")]
    NoRequests {
        /// What the import saw and the likely cause.
        why: String,
    },
    /// `strict = true` and the inputs drew plausibility warnings.
    #[error("{count} plausibility warning(s) and strict mode: {first}")]
    Strict {
        /// How many.
        count: usize,
        /// The first.
        first: String,
    },
    /// Writing outputs failed.
    #[error("{}: {problem}", path.display())]
    Output {
        /// File or directory.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
}
