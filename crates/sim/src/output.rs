//! Writing a run's outputs (`summary.json`, `requests.csv`, `epochs.csv`, and with
//! trajectories `trajectories.csv.gz` and `plans.csv.gz`) atomically: each file is written
//! under a temporary name and renamed, so a file that exists is complete.

use crate::engine::SimResult;
use crate::trajectory;
use crate::SimError;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

fn atomic_write(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let werr = |e: std::io::Error| SimError::Output {
        path: path.to_path_buf(),
        problem: e.to_string(),
    };
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    let mut f = std::fs::File::create(&tmp).map_err(werr)?;
    f.write_all(bytes).map_err(werr)?;
    f.sync_all().map_err(werr)?;
    std::fs::rename(&tmp, path).map_err(werr)
}

/// CSV text of records.
pub fn csv_bytes<T: Serialize>(rows: &[T]) -> Result<Vec<u8>, SimError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| SimError::Output {
            path: "csv".into(),
            problem: e.to_string(),
        })?;
    }
    w.into_inner().map_err(|e| SimError::Output {
        path: "csv".into(),
        problem: e.to_string(),
    })
}

/// Gzip-compressed `bytes` (text or binary).
pub fn gzip(bytes: impl AsRef<[u8]>) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    // Writing to a Vec cannot fail.
    let _ = e.write_all(bytes.as_ref());
    e.finish().unwrap_or_default()
}

/// Writes the output files into `dir` (created if needed).
pub fn write(dir: &Path, res: &SimResult) -> Result<(), SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::Output {
        path: dir.to_path_buf(),
        problem: e.to_string(),
    })?;
    atomic_write(&dir.join("requests.csv"), &csv_bytes(&res.requests)?)?;
    atomic_write(&dir.join("epochs.csv"), &csv_bytes(&res.epochs)?)?;
    let json = serde_json::to_vec_pretty(&res.summary).map_err(|e| SimError::Output {
        path: dir.join("summary.json"),
        problem: e.to_string(),
    })?;
    if let Some(t) = &res.trajectories {
        atomic_write(
            &dir.join("trajectories.csv.gz"),
            &gzip(trajectory::legs_csv(t)),
        )?;
        atomic_write(&dir.join("plans.csv.gz"), &gzip(trajectory::plans_csv(t)))?;
        atomic_write(
            &dir.join("vehicles.csv"),
            trajectory::vehicles_csv(t).as_bytes(),
        )?;
    }
    atomic_write(&dir.join("summary.json"), &json)
}
