//! The PNAS 2017 / Manhattan directory format (no headers):
//! `points.csv` `node_id,lat,lon`; `edges.csv` `edge_id,source_node,sink_node`;
//! `week.csv` / `sat.csv` / `sun.csv` `edge_id,t0,…,t23` (seconds per hour of day).
//! Without a times file, edge times are great-circle length at 10 m/s (reported).

use super::{DayProfile, IdMap, LoadOptions};
use crate::clean::{RawEdge, RawNetwork, RawNode};
use crate::error::Result;
use crate::input::{CsvFile, InputError};
use crate::types::LatLon;
use std::collections::HashMap;
use std::path::Path;

/// Reads a PNAS directory.
pub fn read(dir: &Path, opts: &LoadOptions) -> Result<RawNetwork> {
    let mut raw = RawNetwork::default();
    let mut ids = IdMap::default();
    let points = dir.join("points.csv");
    let mut f = CsvFile::open(&points, false)?;
    const PN: [&str; 3] = ["node_id", "lat", "lon"];
    while let Some(row) = f.next_row(&PN, 3, 3)? {
        let id: i64 = row.parse(0)?;
        let coord = LatLon {
            lat: row.finite(1)?,
            lon: row.finite(2)?,
        };
        if !coord.is_valid() {
            return Err(row.error(1, "coordinate outside WGS84 range").into());
        }
        if !ids.insert(id, raw.nodes.len() as u32) {
            return Err(row.error(0, format!("duplicate node id {id}")).into());
        }
        raw.nodes.push(RawNode { ext_id: id, coord });
    }
    if raw.nodes.is_empty() {
        return Err(InputError::file(&points, "no nodes").into());
    }

    let edges_path = dir.join("edges.csv");
    let mut f = CsvFile::open(&edges_path, false)?;
    const EN: [&str; 3] = ["edge_id", "source_node", "sink_node"];
    let mut edge_ids: Vec<i64> = Vec::new();
    let mut seen = HashMap::new();
    while let Some(row) = f.next_row(&EN, 3, 3)? {
        let id: i64 = row.parse(0)?;
        let mut ends = [0u32; 2];
        for (k, end) in ends.iter_mut().enumerate() {
            let n: i64 = row.parse(k + 1)?;
            *end = ids
                .get(n)
                .ok_or_else(|| row.error(k + 1, format!("unknown node id {n}")))?;
        }
        if seen.insert(id, edge_ids.len()).is_some() {
            return Err(row.error(0, format!("duplicate edge id {id}")).into());
        }
        edge_ids.push(id);
        raw.edges.push(RawEdge {
            from: ends[0],
            to: ends[1],
            time_s: f64::NAN,
            length_m: None,
        });
    }
    if raw.edges.is_empty() {
        return Err(InputError::file(&edges_path, "no edges").into());
    }

    let times_name = match opts.profile {
        DayProfile::Weekday => "week.csv",
        DayProfile::Saturday => "sat.csv",
        DayProfile::Sunday => "sun.csv",
    };
    let times = dir.join(times_name);
    if let Some(h) = opts.hour {
        if h > 23 {
            return Err(InputError::file(&times, format!("hour {h} is not in 0..=23")).into());
        }
    }
    if !times.is_file() {
        for e in &mut raw.edges {
            let (a, b) = (
                raw.nodes[e.from as usize].coord,
                raw.nodes[e.to as usize].coord,
            );
            e.time_s = a.haversine_m(b) / 10.0;
        }
        raw.notes.push((
            format!("no {times_name}: edges timed at 10 m/s"),
            raw.edges.len() as u64,
        ));
        return Ok(raw);
    }
    let mut f = CsvFile::open(&times, false)?;
    let names: Vec<String> = std::iter::once("edge_id".to_string())
        .chain((0..24).map(|h| format!("t{h}")))
        .collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut filled = vec![false; raw.edges.len()];
    while let Some(row) = f.next_row(&names, 25, 25)? {
        let id: i64 = row.parse(0)?;
        let &k = seen
            .get(&id)
            .ok_or_else(|| row.error(0, format!("unknown edge id {id}")))?;
        if filled[k] {
            return Err(row.error(0, format!("duplicate edge id {id}")).into());
        }
        let t = match opts.hour {
            Some(h) => row.finite(h as usize + 1)?,
            None => {
                let mut sum = 0.0;
                for i in 1..25 {
                    sum += row.finite(i)?;
                }
                sum / 24.0
            }
        };
        raw.edges[k].time_s = t;
        filled[k] = true;
    }
    if let Some(k) = filled.iter().position(|f| !f) {
        return Err(InputError::file(
            &times,
            format!("no travel times for edge id {}", edge_ids[k]),
        )
        .into());
    }
    Ok(raw)
}
