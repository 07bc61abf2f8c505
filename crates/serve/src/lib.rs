//! # ridepool-serve
//!
//! Live dispatch: the paper's dispatcher as an HTTP service (`ridepool serve`). Requests and
//! vehicles come in over the network, the dispatcher runs every epoch — on the wall clock, or
//! on a clock the client drives (tests, co-simulation) — and assignments go out as plans and
//! as a resumable event stream.
//!
//! * [`core`]: the state machine without I/O — accepted inputs, their checks, their effect on
//!   the simulator's epoch loop fed live; the state is a function of the input sequence;
//! * [`log`]: the durable event log (every accepted input is `fsync`ed before its 2xx; a torn
//!   last record is cut, never replayed);
//! * [`replay`]: the state rebuilt from the log, at restart and offline (`serve-replay`);
//! * [`tokens`]: bearer tokens with roles, compared in constant time;
//! * [`api`]: the axum routes (`/v1/…`), authentication, body-size and rate limits, the
//!   wall-clock ticker.
//!
//! Restarting on the same data directory replays the log through [`core::Core`] and arrives
//! at the same state: the same requests with the same ids, plans and sequence numbers.

pub mod api;
pub mod core;
pub mod gate;
pub mod log;
pub mod replay;
pub mod tokens;

use std::path::PathBuf;

/// The service's errors (start-up and storage; client errors are [`core::Refusal`]s).
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The tokens file is unusable.
    #[error("{}:{line}: {problem}", path.display())]
    Tokens {
        /// File.
        path: PathBuf,
        /// 1-based line (0: the whole file).
        line: usize,
        /// What is wrong.
        problem: String,
    },
    /// Reading or writing the data directory failed.
    #[error("{}: {problem}", path.display())]
    Io {
        /// File or directory.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
    /// The event log is damaged before its end (not a torn last write).
    #[error("{}: damaged record at byte {offset}: {problem}", path.display())]
    CorruptLog {
        /// File.
        path: PathBuf,
        /// Byte offset of the bad frame.
        offset: u64,
        /// What is wrong.
        problem: String,
    },
    /// A logged record could not be replayed.
    #[error("{}: record {index}: {problem}", path.display())]
    Replay {
        /// The log.
        path: PathBuf,
        /// 0-based record.
        index: usize,
        /// Why.
        problem: String,
    },
    /// Loading the scenario failed.
    #[error(transparent)]
    Sim(#[from] ridepool_sim::SimError),
    /// The listening address is unusable.
    #[error("{0}")]
    Listen(String),
}

impl ServeError {
    pub(crate) fn io(path: &std::path::Path, e: impl ToString) -> Self {
        ServeError::Io {
            path: path.into(),
            problem: e.to_string(),
        }
    }
}
