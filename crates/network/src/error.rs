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
    /// The chosen travel-time oracle would not fit the memory budget.
    #[error(
        "an all-pairs travel-time table of {nodes} nodes needs {:.1} GB, more than the oracle \
         memory budget of {:.1} GB: use --oracle cch (scenario key `oracle`), or raise \
         `oracle_memory_gb` if the machine has the memory",
        *needed_bytes as f64 / 1e9,
        *budget_bytes as f64 / 1e9
    )]
    OracleMemory {
        /// Nodes of the network.
        nodes: usize,
        /// Bytes the table needs.
        needed_bytes: u64,
        /// The budget.
        budget_bytes: u64,
    },
    /// A time-of-day profile that does not fit its network.
    #[error("{source_name}: time-of-day profile: {problem}")]
    Profile {
        /// Where the network came from.
        source_name: String,
        /// What is wrong.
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
