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
    let osm_err = |e: osmpbf::Error| NetworkError::Osm {
        path: path.to_path_buf(),
        problem: e.to_string().replace('\n', " "),
    };
    let mut ways: Vec<Way> = Vec::new();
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
                    ways.push(Way {
                        refs,
                        forward,
                        backward,
                        speed_mps: kmh / 3.6,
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
                raw.edges.push(RawEdge {
                    from: a,
                    to: b,
                    time_s: t,
                    length_m: Some(len),
                });
            }
            if w.backward {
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
    Ok(raw)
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
