//! The experiment crate's errors.

use std::path::PathBuf;

/// An experiment failure.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// A cell's inputs or outputs failed.
    #[error("cell {cell}: {source}")]
    Cell {
        /// Cell name.
        cell: String,
        /// Cause.
        source: CellError,
    },
    /// `resume` found a finished cell that was run with another scenario.
    #[error(
        "cell {cell}: {dir} holds a finished run of a different scenario (its scenario.toml \
         differs from the grid's); delete that folder or choose another --out"
    )]
    Stale {
        /// Cell name.
        cell: String,
        /// Its folder.
        dir: PathBuf,
    },
    /// Writing combined results failed.
    #[error("{path}: {problem}")]
    Write {
        /// File.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
}

/// Why one cell failed.
#[derive(Debug, thiserror::Error)]
pub enum CellError {
    /// Loading, simulating or writing the run.
    #[error(transparent)]
    Sim(#[from] ridepool_sim::SimError),
    /// Writing its report.
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// A report, a figure or a reference table that cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file that cannot be read, parsed or written.
    #[error("{}: {problem}", path.display())]
    File {
        /// File or folder.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
    /// A row of a CSV file that cannot be used.
    #[error("{}: line {line}: {problem}", path.display())]
    Line {
        /// File.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        problem: String,
    },
    /// A figure that cannot be drawn.
    #[error("figure {}: {problem}", path.display())]
    Figure {
        /// Its file stem.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
}

impl ReportError {
    /// A file error.
    pub fn file(path: &std::path::Path, problem: impl ToString) -> Self {
        ReportError::File {
            path: path.into(),
            problem: problem.to_string(),
        }
    }
}
