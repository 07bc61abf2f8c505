//! The demand crate's error type; every message is one line naming file, line and field.

use ridepool_network::input::InputError;
use ridepool_network::NetworkError;
use std::path::PathBuf;

/// Errors from reading, synthesising or modelling demand.
#[derive(Debug, thiserror::Error)]
pub enum DemandError {
    /// A malformed input file.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A network problem (e.g. loading the network named by a history spec).
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// A GeoJSON zone file that cannot be used.
    #[error("{path}: {problem}")]
    Zones {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// An option value that cannot be used.
    #[error("{option}: {problem}")]
    Option {
        /// The option (flag or config key).
        option: String,
        /// What is wrong.
        problem: String,
    },
    /// Writing output failed.
    #[error("{path}: {problem}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
}

impl DemandError {
    pub(crate) fn option(option: impl Into<String>, problem: impl Into<String>) -> Self {
        DemandError::Option {
            option: option.into(),
            problem: problem.into(),
        }
    }
}

/// Shorthand result type.
pub type Result<T, E = DemandError> = std::result::Result<T, E>;
