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
    let (mut raw, edges) = read_graph(dir)?;
    let times = dir.join(times_file(opts.profile));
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
            format!("no {}: edges timed at 10 m/s", times_file(opts.profile)),
            raw.edges.len() as u64,
        ));
        return Ok(raw);
    }
    let per_edge = read_times(&times, &edges, |row| match opts.hour {
        Some(h) => row.finite(h as usize + 1),
        None => {
            let mut sum = 0.0;
            for i in 1..25 {
                sum += row.finite(i)?;
            }
            Ok(sum / 24.0)
        }
    })?;
    for (e, t) in raw.edges.iter_mut().zip(per_edge) {
        e.time_s = t;
    }
    Ok(raw)
}

/// The day profile's file name.
pub fn times_file(profile: DayProfile) -> &'static str {
    match profile {
        DayProfile::Weekday => "week.csv",
        DayProfile::Saturday => "sat.csv",
        DayProfile::Sunday => "sun.csv",
    }
}

/// A PNAS directory with all 24 hourly times of each raw edge (its day profile's file read
/// once; every column must be a finite number).
pub fn read_hourly(dir: &Path, profile: DayProfile) -> Result<(RawNetwork, Vec<[f64; 24]>)> {
    let (raw, edges) = read_graph(dir)?;
    let per_edge = read_times(&dir.join(times_file(profile)), &edges, |row| {
        let mut t = [0.0; 24];
        for (h, x) in t.iter_mut().enumerate() {
            *x = row.finite(h + 1)?;
        }
        Ok(t)
    })?;
    Ok((raw, per_edge))
}

/// The edge ids of `edges.csv`, in raw edge order, and where each id is.
struct EdgeIds {
    ids: Vec<i64>,
    index: HashMap<i64, usize>,
}

/// `points.csv` and `edges.csv` (times not yet set).
fn read_graph(dir: &Path) -> Result<(RawNetwork, EdgeIds)> {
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
    Ok((
        raw,
        EdgeIds {
            ids: edge_ids,
            index: seen,
        },
    ))
}

/// One value per edge from a times file (`edge_id,t0,…,t23`), each row read by `value`; an
/// unknown, repeated or missing edge id is an error naming the line or the id.
fn read_times<T: Clone>(
    times: &Path,
    edges: &EdgeIds,
    mut value: impl FnMut(&crate::input::Row<'_>) -> std::result::Result<T, InputError>,
) -> Result<Vec<T>> {
    let mut f = CsvFile::open(times, false)?;
    let names = crate::input::hour_columns(&["edge_id"], 't');
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut out: Vec<Option<T>> = vec![None; edges.ids.len()];
    while let Some(row) = f.next_row(&names, 25, 25)? {
        let id: i64 = row.parse(0)?;
        let &k = edges
            .index
            .get(&id)
            .ok_or_else(|| row.error(0, format!("unknown edge id {id}")))?;
        if out[k].is_some() {
            return Err(row.error(0, format!("duplicate edge id {id}")).into());
        }
        out[k] = Some(value(&row)?);
    }
    out.into_iter()
        .enumerate()
        .map(|(k, v)| {
            v.ok_or_else(|| {
                InputError::file(
                    times,
                    format!("no travel times for edge id {}", edges.ids[k]),
                )
                .into()
            })
        })
        .collect()
}
