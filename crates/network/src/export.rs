//! Writing a network in the generic CSV directory format (`nodes.csv`, `edges.csv`), atomically:
//! each file is written to a temporary name and renamed into place.

use crate::error::Result;
use crate::graph::RoadNetwork;
use crate::input::InputError;
use std::io::Write;
use std::path::Path;

/// Writes `net` to `dir` (created if needed). Node ids are the network's external ids; times
/// are seconds with millisecond precision; lengths in metres.
pub fn write_csv_dir(net: &RoadNetwork, dir: &Path) -> Result<()> {
    let io = |p: &Path, e: std::io::Error| InputError::file(p, e.to_string());
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let mut nodes = String::from("id,lat,lon\n");
    for n in net.nodes() {
        let c = net.coord(n);
        nodes.push_str(&format!(
            "{},{:.7},{:.7}\n",
            net.external_id(n),
            c.lat,
            c.lon
        ));
    }
    let mut edges = String::from("from,to,travel_time_s,length_m\n");
    for (a, b, t, len) in net.edges() {
        edges.push_str(&format!(
            "{},{},{},{:.2}\n",
            net.external_id(a),
            net.external_id(b),
            t,
            len
        ));
    }
    for (name, body) in [("nodes.csv", nodes), ("edges.csv", edges)] {
        let path = dir.join(name);
        let tmp = dir.join(format!(".{name}.tmp"));
        let mut f = std::fs::File::create(&tmp).map_err(|e| io(&tmp, e))?;
        f.write_all(body.as_bytes()).map_err(|e| io(&tmp, e))?;
        f.sync_all().map_err(|e| io(&tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| io(&path, e))?;
    }
    Ok(())
}
