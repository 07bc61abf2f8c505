//! OpenStreetMap `.osm.pbf` import: drivable highways, one-way rules, speeds.
//!
//! * Kept ways: `highway` in [`default_speed_kmh`]'s classes, unless `area=yes`,
//!   `access`/`motor_vehicle`/`motorcar` is `no`/`private`, or the way is
//!   `oneway=reversible|alternating` (those are counted and skipped).
//! * Direction: `oneway=yes|true|1` forward, `-1|reverse` backward, `no` both;
//!   `junction=roundabout|circular` and `highway=motorway` imply forward.
//! * Speed: `maxspeed` in km/h, `N mph`, `walk`, `none`, or country zones such as
//!   `FI:urban`; anything unparsable falls back to the class default (counted).
//! * Every consecutive pair of way nodes becomes an edge; length is the great-circle
//!   distance, travel time is length / speed. Node ids are OSM node ids.

use crate::clean::{RawEdge, RawNetwork, RawNode};
use crate::error::{NetworkError, Result};
use crate::input::CsvFile;
use crate::types::LatLon;
use osmpbf::{Element, ElementReader};
use std::collections::HashMap;
use std::path::Path;

/// Default speed for a highway class in km/h, or `None` if the class is not drivable.
pub fn default_speed_kmh(highway: &str) -> Option<f64> {
    Some(match highway {
        "motorway" => 100.0,
        "trunk" => 80.0,
        "primary" => 60.0,
        "secondary" => 50.0,
        "tertiary" => 40.0,
        "motorway_link" => 60.0,
        "trunk_link" => 50.0,
        "primary_link" | "secondary_link" => 40.0,
        "tertiary_link" => 30.0,
        "unclassified" | "residential" | "road" => 30.0,
        "living_street" => 10.0,
        "service" => 15.0,
        _ => return None,
    })
}

/// Parses an OSM `maxspeed` value to km/h; `None` if not understood.
pub fn parse_maxspeed(v: &str, class_default: f64) -> Option<f64> {
    let v = v.trim();
    // Several values (lanes, conditions): take the first.
    let v = v.split([';', '|']).next().unwrap_or(v).trim();
    if let Some(n) = v.strip_suffix("mph") {
        return n
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|x| *x > 0.0)
            .map(|x| x * 1.609_344);
    }
    if let Some(n) = v.strip_suffix("km/h").or_else(|| v.strip_suffix("kmh")) {
        return n.trim().parse::<f64>().ok().filter(|x| *x > 0.0);
    }
    if let Ok(x) = v.parse::<f64>() {
        return (x > 0.0 && x.is_finite()).then_some(x);
    }
    match v {
        "walk" => Some(7.0),
        "none" | "signals" | "variable" => Some(class_default),
        _ => match v.split_once(':').map(|(_, z)| z) {
            Some("urban") => Some(50.0),
            Some("rural") => Some(80.0),
            Some("living_street") => Some(20.0),
            Some("motorway") => Some(120.0),
            Some("trunk") => Some(100.0),
            Some("zone30") | Some("zone:30") => Some(30.0),
            _ => None,
        },
    }
}

struct Way {
    refs: Vec<i64>,
    forward: bool,
    backward: bool,
    speed_mps: f64,
    /// Index into the classes list.
    class: u16,
}

#[derive(Default)]
struct Counts {
    ways_read: u64,
    ways_not_drivable: u64,
    ways_no_access: u64,
    ways_reversible: u64,
    maxspeed_unparsed: u64,
    refs_missing: u64,
}

/// Reads an OSM PBF file.
pub fn read(path: &Path) -> Result<RawNetwork> {
    read_with_classes(path).map(|(raw, _)| raw)
}

/// The `highway` class of every raw edge of an OSM read.
#[derive(Clone, Debug, Default)]
pub struct EdgeClasses {
    names: Vec<String>,
    of_edge: Vec<u16>,
}

impl EdgeClasses {
    /// The class of raw edge `e`.
    pub fn of(&self, e: usize) -> &str {
        &self.names[self.of_edge[e] as usize]
    }
}

/// [`read`], with the `highway` class of every raw edge.
pub fn read_with_classes(path: &Path) -> Result<(RawNetwork, EdgeClasses)> {
    let osm_err = |e: osmpbf::Error| NetworkError::Osm {
        path: path.to_path_buf(),
        problem: e.to_string().replace('\n', " "),
    };
    let mut ways: Vec<Way> = Vec::new();
    let mut classes: Vec<String> = Vec::new();
    let mut c = Counts::default();
    ElementReader::from_path(path)
        .map_err(osm_err)?
        .for_each(|el| {
            if let Element::Way(w) = el {
                c.ways_read += 1;
                let tags: HashMap<&str, &str> = w.tags().collect();
                let Some(hw) = tags.get("highway") else {
                    c.ways_not_drivable += 1;
                    return;
                };
                let Some(default_kmh) = default_speed_kmh(hw) else {
                    c.ways_not_drivable += 1;
                    return;
                };
                if tags.get("area") == Some(&"yes") {
                    c.ways_not_drivable += 1;
                    return;
                }
                let denied = |k: &str| matches!(tags.get(k), Some(&"no") | Some(&"private"));
                if denied("access") || denied("motor_vehicle") || denied("motorcar") {
                    c.ways_no_access += 1;
                    return;
                }
                let implied = *hw == "motorway"
                    || matches!(
                        tags.get("junction"),
                        Some(&"roundabout") | Some(&"circular")
                    );
                let (forward, backward) = match tags.get("oneway").copied() {
                    Some("yes") | Some("true") | Some("1") => (true, false),
                    Some("-1") | Some("reverse") => (false, true),
                    Some("no") | Some("false") | Some("0") => (true, true),
                    Some("reversible") | Some("alternating") => {
                        c.ways_reversible += 1;
                        return;
                    }
                    _ => (true, !implied),
                };
                let kmh = match tags.get("maxspeed") {
                    Some(v) => parse_maxspeed(v, default_kmh).unwrap_or_else(|| {
                        c.maxspeed_unparsed += 1;
                        default_kmh
                    }),
                    None => default_kmh,
                };
                let refs: Vec<i64> = w.refs().collect();
                if refs.len() >= 2 {
                    let class = match classes.iter().position(|k| k == hw) {
                        Some(k) => k,
                        None => {
                            classes.push(hw.to_string());
                            classes.len() - 1
                        }
                    } as u16;
                    ways.push(Way {
                        refs,
                        forward,
                        backward,
                        speed_mps: kmh / 3.6,
                        class,
                    });
                }
            }
        })
        .map_err(osm_err)?;
    // Second pass: coordinates of the referenced nodes only.
    let mut wanted: HashMap<i64, u32> = HashMap::new();
    for w in &ways {
        for &r in &w.refs {
            let next = wanted.len() as u32;
            wanted.entry(r).or_insert(next);
        }
    }
    let mut coords: Vec<Option<LatLon>> = vec![None; wanted.len()];
    ElementReader::from_path(path)
        .map_err(osm_err)?
        .for_each(|el| {
            let (id, lat, lon) = match el {
                Element::Node(n) => (n.id(), n.lat(), n.lon()),
                Element::DenseNode(n) => (n.id(), n.lat(), n.lon()),
                _ => return,
            };
            if let Some(&i) = wanted.get(&id) {
                coords[i as usize] = Some(LatLon { lat, lon });
            }
        })
        .map_err(osm_err)?;
    // Dense node list in first-seen order (deterministic), skipping ids without coordinates.
    let mut order: Vec<(u32, i64)> = wanted.iter().map(|(&id, &i)| (i, id)).collect();
    order.sort_unstable();
    let mut raw = RawNetwork::default();
    let mut edge_class: Vec<u16> = Vec::new();
    let mut index = vec![u32::MAX; order.len()];
    for &(i, id) in &order {
        if let Some(coord) = coords[i as usize].filter(|c| c.is_valid()) {
            index[i as usize] = raw.nodes.len() as u32;
            raw.nodes.push(RawNode { ext_id: id, coord });
        }
    }
    for w in &ways {
        for pair in w.refs.windows(2) {
            let (a, b) = (
                index[wanted[&pair[0]] as usize],
                index[wanted[&pair[1]] as usize],
            );
            if a == u32::MAX || b == u32::MAX {
                c.refs_missing += 1;
                continue;
            }
            let len = raw.nodes[a as usize]
                .coord
                .haversine_m(raw.nodes[b as usize].coord);
            let t = len / w.speed_mps;
            if w.forward {
                edge_class.push(w.class);
                raw.edges.push(RawEdge {
                    from: a,
                    to: b,
                    time_s: t,
                    length_m: Some(len),
                });
            }
            if w.backward {
                edge_class.push(w.class);
                raw.edges.push(RawEdge {
                    from: b,
                    to: a,
                    time_s: t,
                    length_m: Some(len),
                });
            }
        }
    }
    raw.notes = vec![
        ("OSM ways read".into(), c.ways_read),
        (
            "OSM ways skipped, not drivable highways".into(),
            c.ways_not_drivable,
        ),
        (
            "OSM ways skipped, no motor-vehicle access".into(),
            c.ways_no_access,
        ),
        (
            "OSM ways skipped, reversible one-way".into(),
            c.ways_reversible,
        ),
        (
            "OSM maxspeed values not understood (class default used)".into(),
            c.maxspeed_unparsed,
        ),
        (
            "OSM way segments skipped, node missing from file".into(),
            c.refs_missing,
        ),
    ];
    if raw.edges.is_empty() {
        return Err(NetworkError::Osm {
            path: path.to_path_buf(),
            problem: "no drivable highway found".into(),
        });
    }
    Ok((
        raw,
        EdgeClasses {
            names: classes,
            of_edge: edge_class,
        },
    ))
}

/// Hourly factors per road class (`highway,f0,…,f23`): each multiplies the class's
/// free-flow (speed-limit) time in that hour. A `*` row covers every class without its own.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HourlyFactors {
    by_class: HashMap<String, [f64; 24]>,
    other: Option<[f64; 24]>,
}

impl HourlyFactors {
    /// Reads a factors file: header `highway,f0,…,f23`; a class must be a drivable highway
    /// class (or `*`) and appear once; factors finite and positive. Errors name line and field.
    pub fn read(path: &Path) -> Result<Self> {
        let mut f = CsvFile::open(path, true)?;
        let names = crate::input::hour_columns(&["highway"], 'f');
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        f.expect_headers(&names)?;
        let mut out = HourlyFactors::default();
        while let Some(row) = f.next_row(&names, 25, 25)? {
            let class: String = row.parse(0)?;
            if class != "*" && default_speed_kmh(&class).is_none() {
                return Err(row
                    .error(
                        0,
                        format!("`{class}` is not a drivable highway class (or `*`)"),
                    )
                    .into());
            }
            let mut x = [0.0; 24];
            for (h, v) in x.iter_mut().enumerate() {
                *v = row.finite(h + 1)?;
                if *v <= 0.0 {
                    return Err(row.error(h + 1, "a factor must be positive").into());
                }
            }
            let taken = if class == "*" {
                out.other.replace(x).is_some()
            } else {
                out.by_class.insert(class.clone(), x).is_some()
            };
            if taken {
                return Err(row.error(0, format!("class `{class}` given twice")).into());
            }
        }
        Ok(out)
    }

    /// The factors of `class`, if the file gives them (its own row, else `*`).
    pub fn of(&self, class: &str) -> Option<&[f64; 24]> {
        self.by_class.get(class).or(self.other.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maxspeed_forms() {
        assert_eq!(parse_maxspeed("50", 30.0), Some(50.0));
        assert!((parse_maxspeed("30 mph", 30.0).unwrap_or(0.0) - 48.28).abs() < 0.01);
        assert_eq!(parse_maxspeed("FI:urban", 30.0), Some(50.0));
        assert_eq!(parse_maxspeed("none", 100.0), Some(100.0));
        assert_eq!(parse_maxspeed("40;60", 30.0), Some(40.0));
        assert_eq!(parse_maxspeed("fast", 30.0), None);
        assert_eq!(parse_maxspeed("-5", 30.0), None);
        assert_eq!(default_speed_kmh("footway"), None);
    }
}

#[cfg(test)]
mod hourly_tests {
    use super::HourlyFactors;
    use crate::import::{load, load_hourly};
    use std::path::PathBuf;

    fn factors(rows: &[String]) -> tempfile::NamedTempFile {
        let f = tempfile::NamedTempFile::new().expect("tmp");
        let head: Vec<String> = (0..24).map(|h| format!("f{h}")).collect();
        let text = format!("highway,{}\n{}", head.join(","), rows.join(""));
        std::fs::write(f.path(), text).expect("write");
        f
    }

    fn row(class: &str, peak: &str) -> String {
        let f: Vec<&str> = (0..24).map(|h| if h == 8 { peak } else { "1" }).collect();
        format!("{class},{}\n", f.join(","))
    }

    #[test]
    fn factor_files_are_validated() {
        let err = |rows: &[String]| {
            HourlyFactors::read(factors(rows).path())
                .expect_err("must fail")
                .to_string()
        };
        let e = err(&[row("footway", "2")]);
        assert!(e.contains(":2:") && e.contains("not a drivable"), "{e}");
        let e = err(&[row("primary", "0")]);
        assert!(
            e.contains(":2:") && e.contains("f8") && e.contains("positive"),
            "{e}"
        );
        let e = err(&[row("primary", "2"), row("primary", "3")]);
        assert!(e.contains(":3:") && e.contains("twice"), "{e}");
        let e = err(&[row("primary", "x")]);
        assert!(e.contains(":2:"), "{e}");
        let ok = HourlyFactors::read(factors(&[row("primary", "2"), row("*", "1.5")]).path())
            .expect("valid");
        assert_eq!(ok.of("primary").map(|f| f[8]), Some(2.0));
        assert_eq!(ok.of("residential").map(|f| f[8]), Some(1.5));
    }

    /// On the Helsinki extract: a `*` row doubling hour 8 doubles every edge's time at 08:00
    /// (to the millisecond of rounding); a table missing a class present is an error naming
    /// it.
    #[test]
    fn road_class_factors_time_each_hour() {
        let pbf = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/data/helsinki/Helsinki.osm.pbf");
        if !pbf.is_file() {
            eprintln!("skipped: {} not present", pbf.display());
            return;
        }
        let spec = pbf.to_string_lossy().into_owned();
        let (base, _) = load(&spec, &Default::default()).expect("osm");
        let table = factors(&[row("*", "2")]);
        let hours =
            load_hourly(&spec, &Default::default(), &base, Some(table.path())).expect("hourly");
        let (h7, h8) = (hours[7].edge_times_ms(), hours[8].edge_times_ms());
        assert_eq!(h7, base.edge_times_ms());
        assert!(h7
            .iter()
            .zip(h8)
            .all(|(&a, &b)| (i64::from(b) - 2 * i64::from(a)).abs() <= 1));
        let partial = factors(&[row("primary", "2")]);
        let e = load_hourly(&spec, &Default::default(), &base, Some(partial.path()))
            .expect_err("classes missing")
            .to_string();
        assert!(
            e.contains("no factors for") && e.contains("residential"),
            "{e}"
        );
    }
}
