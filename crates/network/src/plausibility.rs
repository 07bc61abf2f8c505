//! Plausibility checks of an imported network: figures that are legal input but almost
//! certainly a mistake (times in minutes or milliseconds, lengths in km, two-way streets
//! written once, coordinates all alike or spread over a continent, many zero-time links).
//!
//! Each check gives at most one [`Warning`], naming the file it concerns and the figure that
//! tripped it, with the likely cause. The thresholds are wide on purpose: real road networks
//! (Manhattan's taxi network, OSM extracts, synthetic grids) pass all of them, and the
//! mistakes they target are off by factors of 60 to 1000.
//!
//! | check | warns when | likely cause |
//! |---|---|---|
//! | edge speeds | median speed outside 1–40 m/s | times in minutes (too fast) or milliseconds (too slow) |
//! | lengths | median `length / straight-line distance` below 0.5 or above 5 | lengths in km, or in feet |
//! | cleaning | more than 10 % of the nodes outside the largest strongly connected component | two-way links written once (edges are directed) |
//! | coordinates | every node at one point; a bounding box under 50 m or over 500 km across | swapped or placeholder coordinates |
//! | zero times | more than 5 % of the edges had a time of 0 s | a missing time column read as 0 |

use crate::clean::CleanReport;
use crate::graph::RoadNetwork;
use crate::import::Source;
use crate::stats::{bbox, sorted_speeds};
use serde::{Deserialize, Serialize};
use std::fmt;

/// One implausible figure.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Warning {
    /// The file (or network spec) the figure comes from.
    pub file: String,
    /// The figure and its likely cause.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file, self.message)
    }
}

/// The files of a source that hold edges and nodes (the spec itself for grids and PBF).
fn files(source: &Source, spec: &str) -> (String, String) {
    match source {
        Source::Pnas(d) => (
            d.join("edges.csv").display().to_string(),
            d.join("points.csv").display().to_string(),
        ),
        Source::CsvDir(d) => (
            d.join("edges.csv").display().to_string(),
            d.join("nodes.csv").display().to_string(),
        ),
        Source::OsmPbf(_) | Source::Grid(_) => (spec.to_string(), spec.to_string()),
    }
}

fn push(out: &mut Vec<Warning>, file: &str, message: String) {
    out.push(Warning {
        file: file.to_string(),
        message,
    });
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Runs every check.
pub fn check(net: &RoadNetwork, report: &CleanReport, source: &Source, spec: &str) -> Vec<Warning> {
    let (edges_file, nodes_file) = files(source, spec);
    let mut out = Vec::new();
    let coords = net.coords();
    let straight: Vec<f64> = net
        .edges()
        .map(|(a, b, _, _)| net.coord(a).haversine_m(net.coord(b)))
        .collect();
    let positioned = straight.iter().any(|&d| d > 0.0);

    // Coordinates.
    let (lo, hi) = bbox(net);
    if coords.len() > 1 {
        let diag = lo.haversine_m(hi);
        if diag == 0.0 {
            push(
                &mut out,
                &nodes_file,
                format!(
                    "all {} nodes are at one point ({}, {}); coordinates are needed to snap \
                     trips and to measure distances",
                    coords.len(),
                    lo.lat,
                    lo.lon
                ),
            );
        } else if diag < 50.0 && coords.len() > 10 {
            push(
                &mut out,
                &nodes_file,
                format!(
                    "the {} nodes lie within {diag:.1} m of each other: coordinates in another \
                     unit, or placeholders?",
                    coords.len()
                ),
            );
        } else if diag > 500_000.0 {
            push(
                &mut out,
                &nodes_file,
                format!(
                    "the bounding box ({:.4}, {:.4}) – ({:.4}, {:.4}) is {:.0} km across, more \
                     than a city: latitude and longitude swapped for some nodes, or stray \
                     nodes?",
                    lo.lat,
                    lo.lon,
                    hi.lat,
                    hi.lon,
                    diag / 1000.0
                ),
            );
        }
    }

    // Lengths against the straight line between the end points.
    if net.has_lengths() && positioned {
        let mut ratios: Vec<f64> = net
            .edges()
            .zip(&straight)
            .filter(|(_, &d)| d > 1.0)
            .map(|((_, _, _, len), &d)| len / d)
            .filter(|r| r.is_finite())
            .collect();
        ratios.sort_by(f64::total_cmp);
        if !ratios.is_empty() {
            let med = quantile(&ratios, 0.5);
            if med < 0.5 {
                push(
                    &mut out,
                    &edges_file,
                    format!(
                        "edge lengths are a median {med:.3}× the straight-line distance between \
                         their end points; length_m must be metres: lengths in km?"
                    ),
                );
            } else if med > 5.0 {
                push(
                    &mut out,
                    &edges_file,
                    format!(
                        "edge lengths are a median {med:.1}× the straight-line distance between \
                         their end points; length_m must be metres: lengths in feet, or wrong \
                         coordinates?"
                    ),
                );
            }
        }
    }

    // Speeds: length (input, or straight-line) over time.
    let speeds: Vec<f64> = sorted_speeds(net)
        .into_iter()
        .filter(|&v| v > 0.0)
        .collect();
    // Speeds are only meaningful when coordinates and lengths are.
    if positioned && out.is_empty() && !speeds.is_empty() {
        let (p5, med, p95) = (
            quantile(&speeds, 0.05),
            quantile(&speeds, 0.5),
            quantile(&speeds, 0.95),
        );
        let hint = if med < 1.0 {
            Some("travel times must be seconds: times in milliseconds?")
        } else if med > 40.0 {
            Some("travel times must be seconds: times in minutes or hours?")
        } else {
            None
        };
        if let Some(hint) = hint {
            push(
                &mut out,
                &edges_file,
                format!(
                    "median edge speed {med:.2} m/s (5th–95th percentile {p5:.2}–{p95:.2}) is \
                     outside 1–40 m/s; {hint}"
                ),
            );
        }
    }

    // Strongly connected component cleaning.
    if report.input_nodes > 0 {
        let share = report.dropped_unreachable_nodes as f64 / report.input_nodes as f64;
        if share > 0.10 {
            push(
                &mut out,
                &edges_file,
                format!(
                    "{:.0} % of the nodes ({} of {}) are outside the largest strongly connected \
                     component and were dropped; edges are directed: a two-way street needs one \
                     row per direction",
                    100.0 * share,
                    report.dropped_unreachable_nodes,
                    report.input_nodes
                ),
            );
        }
    }

    // Zero-time edges.
    if report.edges > 0 {
        let share = report.zero_time_raised as f64 / report.edges as f64;
        if share > 0.05 {
            push(
                &mut out,
                &edges_file,
                format!(
                    "{:.0} % of the edges ({} of {}) have a travel time of 0 s (raised to 1 ms); \
                     is the time column missing or in another unit?",
                    100.0 * share,
                    report.zero_time_raised,
                    report.edges
                ),
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import;

    #[test]
    fn synthetic_grids_pass_every_check() {
        for spec in [
            "grid:20x20",
            "grid:10x30,oneway=two-way,speed=15",
            "grid:5x5,jitter=0",
        ] {
            let source = import::detect(spec).expect("spec");
            let (net, rep) = import::load(spec, &Default::default()).expect("grid");
            assert_eq!(check(&net, &rep, &source, spec), vec![], "{spec}");
        }
    }

    #[test]
    fn slow_and_fast_grids_are_flagged() {
        for (spec, word) in [
            ("grid:5x5,speed=0.2", "milliseconds"),
            ("grid:5x5,speed=200", "minutes"),
        ] {
            let source = import::detect(spec).expect("spec");
            let (net, rep) = import::load(spec, &Default::default()).expect("grid");
            let w = check(&net, &rep, &source, spec);
            assert_eq!(w.len(), 1, "{w:?}");
            assert!(w[0].message.contains(word), "{}", w[0]);
        }
    }
}

/// Warnings for an hourly profile: an hour whose median edge time is below a quarter or above
/// four times the daily network's (Manhattan's weekday hours lie within 0.66–1.13), as a
/// column in other units or a shifted column would give. `source` names the profile's file.
pub fn check_hours(base: &RoadNetwork, hours: &[RoadNetwork], source: &str) -> Vec<Warning> {
    let daily = base.edge_times_ms();
    hours
        .iter()
        .enumerate()
        .filter_map(|(h, net)| {
            let mut ratios: Vec<f64> = net
                .edge_times_ms()
                .iter()
                .zip(daily)
                .map(|(&t, &d)| f64::from(t) / f64::from(d.max(1)))
                .collect();
            if ratios.is_empty() {
                return None;
            }
            let mid = ratios.len() / 2;
            let median = *ratios.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1;
            (!(0.25..=4.0).contains(&median)).then(|| Warning {
                file: source.to_string(),
                message: format!(
                    "hour {h}'s median edge time is {median:.2}× the daily network's \
                     (expected within 0.25–4): that hour's times in other units, or columns \
                     shifted?"
                ),
            })
        })
        .collect()
}

#[cfg(test)]
mod hour_tests {
    use super::check_hours;
    use crate::import;

    #[test]
    fn an_hour_in_other_units_is_flagged() {
        let (net, _) = import::load("grid:4x4", &Default::default()).expect("grid");
        let same = net.clone();
        let ms: Vec<u32> = net.edge_times_ms().iter().map(|&t| t * 60).collect();
        let minutes_as_seconds = net.with_edge_times(ms).expect("scaled");
        let mut hours = vec![same; 24];
        hours[9] = minutes_as_seconds;
        let w = check_hours(&net, &hours, "week.csv");
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].to_string().contains("hour 9") && w[0].to_string().contains("60.00×"));
    }
}
