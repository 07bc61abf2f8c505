//! Writing requests as the node-based CSV (`time_s,origin,destination`, and `seats` when any
//! request needs more than one), atomically.

use crate::error::{DemandError, Result};
use crate::request::Request;
use ridepool_network::RoadNetwork;
use std::io::Write;
use std::path::Path;

/// Writes `requests` with the network's external node ids; times in seconds, 3 decimals.
/// The file appears only when complete (written to a temporary name, then renamed).
pub fn write_node_csv(path: &Path, requests: &[Request], net: &RoadNetwork) -> Result<()> {
    let werr = |e: std::io::Error| DemandError::Write {
        path: path.to_path_buf(),
        problem: e.to_string(),
    };
    let mut body = String::with_capacity(requests.len() * 24 + 32);
    let with_seats = requests.iter().any(|r| r.seats != 1);
    body.push_str(if with_seats {
        "time_s,origin,destination,seats\n"
    } else {
        "time_s,origin,destination\n"
    });
    for r in requests {
        body.push_str(&format!(
            "{},{},{}",
            r.time,
            net.external_id(r.origin),
            net.external_id(r.destination)
        ));
        if with_seats {
            body.push_str(&format!(",{}", r.seats));
        }
        body.push('\n');
    }
    let tmp = path.with_extension("csv.tmp");
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(werr)?;
    }
    let mut f = std::fs::File::create(&tmp).map_err(werr)?;
    f.write_all(body.as_bytes()).map_err(werr)?;
    f.sync_all().map_err(werr)?;
    std::fs::rename(&tmp, path).map_err(werr)?;
    Ok(())
}
