//! The generic CSV directory format (headers required):
//! `nodes.csv` `id,lat,lon`; `edges.csv` `from,to,travel_time_s[,length_m]`; optionally
//! `edge_times.csv` `from,to,t0,…,t23` (seconds per hour of the day, for hourly link times).

use super::IdMap;
use crate::clean::{RawEdge, RawNetwork, RawNode};
use crate::error::Result;
use crate::input::{CsvFile, InputError};
use crate::types::LatLon;
use std::collections::HashMap;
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

/// The optional per-hour times file of a generic CSV directory.
pub const HOURLY_FILE: &str = "edge_times.csv";

/// Per edge of `raw` (read from `dir`), its 24 hourly times from `edge_times.csv`: one row
/// per directed edge of `edges.csv` (`from,to,t0,…,t23`, seconds; parallel duplicates share
/// it); an edge without a row, a row without an edge and a pair given twice are errors naming
/// the line. Bad times are not fatal here: cleaning drops them, and that hour then fails the
/// topology check against the daily network, which names the hour.
pub fn read_hourly(dir: &Path, raw: &RawNetwork) -> Result<Vec<[f64; 24]>> {
    let path = dir.join(HOURLY_FILE);
    let mut f = CsvFile::open(&path, true)?;
    let names = crate::input::hour_columns(&["from", "to"], 't');
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    f.expect_headers(&names)?;
    let ext = |i: u32| raw.nodes[i as usize].ext_id;
    let mut index: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, e) in raw.edges.iter().enumerate() {
        index.entry((ext(e.from), ext(e.to))).or_default().push(i);
    }
    let mut times = vec![[f64::NAN; 24]; raw.edges.len()];
    let mut filled = vec![false; raw.edges.len()];
    while let Some(row) = f.next_row(&names, 26, 26)? {
        let key: (i64, i64) = (row.parse(0)?, row.parse(1)?);
        let Some(edges) = index.get(&key) else {
            return Err(row
                .error(0, format!("no edge {} -> {} in edges.csv", key.0, key.1))
                .into());
        };
        if filled[edges[0]] {
            return Err(row
                .error(0, format!("edge {} -> {} given twice", key.0, key.1))
                .into());
        }
        let mut t = [0.0; 24];
        for (h, x) in t.iter_mut().enumerate() {
            *x = row.parse(2 + h)?;
        }
        for &e in edges {
            times[e] = t;
            filled[e] = true;
        }
    }
    if let Some(e) = filled.iter().position(|f| !f) {
        let e = &raw.edges[e];
        return Err(InputError::file(
            &path,
            format!("no hourly times for edge {} -> {}", ext(e.from), ext(e.to)),
        )
        .into());
    }
    Ok(times)
}

#[cfg(test)]
mod tests {
    use crate::import::{load, load_hourly};
    use std::fs;

    /// Three nodes, a two-way street and a one-way one; hour 8 is slower.
    fn city(times: &str) -> tempfile::TempDir {
        let d = tempfile::tempdir().expect("tmp");
        fs::write(
            d.path().join("nodes.csv"),
            "id,lat,lon\n1,60.17,24.94\n2,60.17,24.9427\n3,60.1713,24.9427\n",
        )
        .expect("nodes");
        fs::write(
            d.path().join("edges.csv"),
            "from,to,travel_time_s\n1,2,20\n2,1,20\n2,3,20\n3,1,30\n",
        )
        .expect("edges");
        fs::write(d.path().join("edge_times.csv"), times).expect("times");
        d
    }

    fn row(from: u32, to: u32, off: u32, peak: u32) -> String {
        let t: Vec<String> = (0..24)
            .map(|h| if h == 8 { peak } else { off }.to_string())
            .collect();
        format!("{from},{to},{}\n", t.join(","))
    }

    fn header() -> String {
        let t: Vec<String> = (0..24).map(|h| format!("t{h}")).collect();
        format!("from,to,{}\n", t.join(","))
    }

    #[test]
    fn edge_times_give_each_hour_its_times() {
        let body = [
            row(1, 2, 20, 40),
            row(2, 1, 20, 40),
            row(2, 3, 20, 60),
            row(3, 1, 30, 30),
        ];
        let d = city(&(header() + &body.concat()));
        let spec = d.path().to_string_lossy().into_owned();
        let (base, _) = load(&spec, &Default::default()).expect("daily");
        let hours = load_hourly(&spec, &Default::default(), &base, None).expect("hourly");
        assert_eq!(hours.len(), 24);
        let (a, b) = (
            base.node_by_external(2).expect("2"),
            base.node_by_external(3).expect("3"),
        );
        assert_eq!(hours[7].edge_time(a, b).map(|t| t.millis()), Some(20_000));
        assert_eq!(hours[8].edge_time(a, b).map(|t| t.millis()), Some(60_000));
    }

    #[test]
    fn edge_times_errors_name_the_line_or_the_edge() {
        let err = |body: String| {
            let d = city(&(header() + &body));
            let spec = d.path().to_string_lossy().into_owned();
            let (base, _) = load(&spec, &Default::default()).expect("daily");
            load_hourly(&spec, &Default::default(), &base, None)
                .expect_err("must fail")
                .to_string()
        };
        let ok = [row(1, 2, 20, 40), row(2, 1, 20, 40), row(2, 3, 20, 60)];
        let missing = err(ok.concat());
        assert!(
            missing.contains("no hourly times for edge 3 -> 1"),
            "{missing}"
        );
        let unknown = err(ok.concat() + &row(3, 1, 30, 30) + &row(1, 3, 5, 5));
        assert!(
            unknown.contains("edge_times.csv:6:") && unknown.contains("no edge 1 -> 3"),
            "{unknown}"
        );
        let twice = err(ok.concat() + &row(3, 1, 30, 30) + &row(2, 3, 1, 1));
        assert!(
            twice.contains("edge_times.csv:6:") && twice.contains("given twice"),
            "{twice}"
        );
        let bad = err(ok.concat() + &row(3, 1, 30, 30).replace(",30,", ",x,"));
        assert!(bad.contains("edge_times.csv:5:"), "{bad}");
        let dropped = err(ok.concat() + &row(3, 1, 30, 30).replacen(",30", ",-1", 1));
        assert!(dropped.contains("hour 0"), "{dropped}");
    }
}
