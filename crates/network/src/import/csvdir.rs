//! The generic CSV directory format (headers required):
//! `nodes.csv` `id,lat,lon`; `edges.csv` `from,to,travel_time_s[,length_m]`.

use super::IdMap;
use crate::clean::{RawEdge, RawNetwork, RawNode};
use crate::error::Result;
use crate::input::{CsvFile, InputError};
use crate::types::LatLon;
use std::path::Path;

/// Reads a generic CSV directory.
pub fn read(dir: &Path) -> Result<RawNetwork> {
    let mut raw = RawNetwork::default();
    let mut ids = IdMap::default();
    let nodes = dir.join("nodes.csv");
    let mut f = CsvFile::open(&nodes, true)?;
    const NN: [&str; 3] = ["id", "lat", "lon"];
    f.expect_headers(&NN)?;
    while let Some(row) = f.next_row(&NN, 3, 3)? {
        let id: i64 = row.parse(0)?;
        let coord = LatLon {
            lat: row.finite(1)?,
            lon: row.finite(2)?,
        };
        if !(-90.0..=90.0).contains(&coord.lat) {
            return Err(row.error(1, "latitude outside -90..90").into());
        }
        if !(-180.0..=180.0).contains(&coord.lon) {
            return Err(row.error(2, "longitude outside -180..180").into());
        }
        if !ids.insert(id, raw.nodes.len() as u32) {
            return Err(row.error(0, format!("duplicate node id {id}")).into());
        }
        raw.nodes.push(RawNode { ext_id: id, coord });
    }
    if raw.nodes.is_empty() {
        return Err(InputError::file(&nodes, "no nodes").into());
    }
    let edges = dir.join("edges.csv");
    let mut f = CsvFile::open(&edges, true)?;
    const EN: [&str; 4] = ["from", "to", "travel_time_s", "length_m"];
    f.expect_headers(&EN[..3])?;
    let with_len = f.headers().is_some_and(|h| h.len() >= 4);
    let ncols = if with_len { 4 } else { 3 };
    while let Some(row) = f.next_row(&EN, ncols, ncols)? {
        let mut ends = [0u32; 2];
        for (k, end) in ends.iter_mut().enumerate() {
            let n: i64 = row.parse(k)?;
            *end = ids
                .get(n)
                .ok_or_else(|| row.error(k, format!("unknown node id {n}")))?;
        }
        // Bad times are not fatal here: cleaning drops and counts them. Unparsable text is.
        let time_s: f64 = row.parse(2)?;
        let length_m = if with_len {
            let l = row.finite(3)?;
            if l < 0.0 {
                return Err(row.error(3, "negative length").into());
            }
            Some(l)
        } else {
            None
        };
        raw.edges.push(RawEdge {
            from: ends[0],
            to: ends[1],
            time_s,
            length_m,
        });
    }
    if raw.edges.is_empty() {
        return Err(InputError::file(&edges, "no edges").into());
    }
    Ok(raw)
}
