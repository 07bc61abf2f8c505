//! The network crate's error type. Every variant renders as one line naming the file and,
//! where there is one, the line and field at fault.

use crate::input::InputError;
use std::path::PathBuf;

/// Errors from loading, building or exporting road networks.
#[derive(Debug, thiserror::Error)]
pub enum NetworkError {
    /// A malformed input file (names file, line and field).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The path's format could not be recognised.
    #[error("{path}: {problem}")]
    UnknownFormat {
        /// The path.
        path: PathBuf,
        /// What was expected.
        problem: String,
    },
    /// A synthetic-network specification is malformed.
    #[error("network spec `{spec}`: {problem}")]
    Spec {
        /// The spec string as given.
        spec: String,
        /// What is wrong.
        problem: String,
    },
    /// The OpenStreetMap reader failed.
    #[error("{path}: OSM PBF: {problem}")]
    Osm {
        /// The file.
        path: PathBuf,
        /// The reader's message.
        problem: String,
    },
    /// After cleaning, nothing usable is left.
    #[error("{source_name}: {problem}")]
    Degenerate {
        /// Where the network came from.
        source_name: String,
        /// What is wrong.
        problem: String,
    },
}

/// Shorthand result type.
pub type Result<T, E = NetworkError> = std::result::Result<T, E>;
