//! # ridepool-experiment
//!
//! The fifth stage of the pipeline: grids of scenarios and what a researcher writes up.
//!
//! * [`grid`]: grid files (`[base]` + `[grid]`, optionally a `[sweep]`) expanded to cells;
//! * [`runner`]: running cells (in parallel with `jobs`, resumable), one folder each;
//! * [`report`]: `results.csv`, `results.md`, per-simulation reports, the comparison with a
//!   reference table, and the figures drawn by [`plot`];
//! * [`sensitivity`]: the tables and figures of a one-factor-at-a-time `[sweep]`;
//! * [`reference`]: published tables such as the paper's Table 1.

mod error;
pub mod grid;
pub mod plot;
pub mod reference;
pub mod report;
pub mod runner;
pub mod sensitivity;

pub use error::{CellError, ExperimentError, ReportError};
pub use grid::{Cell, CellOutcome};
pub use runner::{run, Note, RunOptions};
