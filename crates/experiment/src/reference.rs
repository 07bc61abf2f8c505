//! Published reference results (e.g. the paper's Table 1) and the cell-by-cell comparison.

use crate::error::ReportError;
use serde::Deserialize;
use std::path::Path;

/// One row of a reference table.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct RefRow {
    /// Fleet size.
    pub vehicles: usize,
    /// Seats.
    pub capacity: u8,
    /// Ω.
    pub max_wait_s: f64,
    /// Δ.
    pub max_delay_s: f64,
    /// Method as the paper names it.
    pub method: String,
    /// Mean computation time per epoch, s.
    pub mean_comp_time_s: f64,
    /// Service rate.
    pub service_rate: f64,
    /// Mean wait, s.
    pub mean_wait_s: f64,
    /// Mean total delay, s.
    pub mean_total_delay_s: f64,
}

/// Our method name for a paper method name.
pub fn method_key(paper: &str) -> Option<&'static str> {
    match paper.trim().to_ascii_lowercase().as_str() {
        "original" => Some("original"),
        "speed-up" | "speedup" => Some("speedup"),
        "speed-up+proactive" | "proactive" | "speedup+proactive" => Some("proactive"),
        _ => None,
    }
}

/// Reads a reference CSV (lines starting with `#` are comments).
pub fn read(path: &Path) -> Result<Vec<RefRow>, ReportError> {
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| ReportError::file(path, e))?;
    let mut out = Vec::new();
    for row in r.deserialize::<RefRow>() {
        out.push(row.map_err(|e| {
            // The csv crate knows the line even with comment lines skipped.
            let line = e.position().map_or(0, |p| p.line() as usize);
            ReportError::Line {
                path: path.into(),
                line,
                problem: e.to_string(),
            }
        })?);
    }
    Ok(out)
}
