//! The report of a one-factor-at-a-time `[sweep]` (see [`crate::grid`]): for every factor, a
//! table of each metric at each value beside the base point, the spread a factor causes in
//! each setting (which factors matter), and a figure of every metric against the factor's
//! value with one line per setting.
//!
//! A factor's line joins the cells that vary it with the setting's base point, placed at the
//! base's value of that factor (read from the base cell's scenario, defaults included), so a
//! default that is not written in the grid file still appears on the axis.

use crate::error::ReportError;
use crate::grid::CellOutcome;
use crate::plot::{figure_keyed, Panel, Series};
use crate::report::opt;
use ridepool_sim::Summary;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// A metric of a cell: name, unit for the axis, value, decimals in tables.
struct Metric {
    name: &'static str,
    axis: &'static str,
    value: fn(&Summary) -> Option<f64>,
    decimals: usize,
}

const METRICS: [Metric; 7] = [
    Metric {
        name: "service rate",
        axis: "service rate",
        value: |s| Some(s.service_rate),
        decimals: 4,
    },
    Metric {
        name: "mean wait (s)",
        axis: "seconds",
        value: |s| s.mean_wait_s,
        decimals: 1,
    },
    Metric {
        name: "mean total delay (s)",
        axis: "seconds",
        value: |s| s.mean_total_delay_s,
        decimals: 1,
    },
    Metric {
        name: "rebalancing km",
        axis: "km",
        value: |s| Some(s.rebalancing_km),
        decimals: 0,
    },
    Metric {
        name: "empty km",
        axis: "km",
        value: |s| Some(s.empty_km),
        decimals: 0,
    },
    Metric {
        name: "epoch mean (s)",
        axis: "seconds",
        value: |s| s.mean_epoch_s,
        decimals: 4,
    },
    Metric {
        name: "search nodes (M)",
        axis: "millions",
        value: |s| Some(s.search_nodes as f64 / 1e6),
        decimals: 2,
    },
];

/// One point of a factor's line: the value as written, its number if it is one, the cell.
struct Point<'a> {
    shown: String,
    x: Option<f64>,
    outcome: &'a CellOutcome,
    is_base: bool,
}

/// factor → setting → points (base point first, then the cells in grid order).
type Lines<'a> = BTreeMap<String, BTreeMap<String, Vec<Point<'a>>>>;

fn lines(outcomes: &[CellOutcome]) -> Lines<'_> {
    let mut bases: BTreeMap<&str, &CellOutcome> = BTreeMap::new();
    for o in outcomes {
        if let Some(p) = &o.cell.sweep {
            if p.factor.is_none() {
                bases.insert(p.setting.as_str(), o);
            }
        }
    }
    let mut out: Lines = BTreeMap::new();
    for o in outcomes {
        let Some(p) = &o.cell.sweep else { continue };
        let Some((factor, value)) = &p.factor else {
            continue;
        };
        let line = out
            .entry(factor.clone())
            .or_default()
            .entry(p.setting.clone())
            .or_default();
        if line.is_empty() {
            if let Some(b) = bases.get(p.setting.as_str()) {
                let shown = base_value(b, factor);
                line.push(Point {
                    x: shown.parse().ok(),
                    shown,
                    outcome: b,
                    is_base: true,
                });
            }
        }
        line.push(Point {
            shown: value.clone(),
            x: value.parse().ok(),
            outcome: o,
            is_base: false,
        });
    }
    out
}

/// The base cell's value of a factor (paired factors `a,b` give `x,y`).
fn base_value(base: &CellOutcome, factor: &str) -> String {
    let Some(p) = &base.cell.sweep else {
        return String::new();
    };
    let shown = factor
        .split(',')
        .map(|k| {
            p.at.iter()
                .find(|(key, _)| key == k)
                .map_or("", |(_, v)| v.as_str())
        })
        .collect::<Vec<_>>()
        .join(",");
    // A key the scenario leaves to its method's preset (e.g. `techniques.rebalancer`).
    if shown.is_empty() {
        "(method's own)".to_string()
    } else {
        shown
    }
}

/// The Markdown section (and the figures `sensitivity_<factor>.svg/png` in `out`); empty when
/// no cell belongs to a sweep.
pub fn section(out: &Path, outcomes: &[CellOutcome]) -> String {
    let lines = lines(outcomes);
    if lines.is_empty() {
        return String::new();
    }
    let mut md = String::from("\n## Sensitivity (one factor at a time)\n\n");
    md.push_str(&spread_table(&lines));
    for (factor, settings) in &lines {
        let _ = writeln!(md, "\n### `{factor}`\n");
        md.push_str(&factor_table(settings));
        match factor_figure(out, factor, settings) {
            Ok(Some(fig)) => {
                let _ = writeln!(md, "\n![{factor}]({fig}.svg)");
            }
            Ok(None) => {}
            Err(e) => {
                let _ = writeln!(md, "\n({factor}: {e})");
            }
        }
    }
    md
}

/// Per factor and setting: how far each metric moves across the factor's values.
fn spread_table(lines: &Lines<'_>) -> String {
    let mut md = String::from(
        "How far each metric moves when one factor varies over its values (max − min, base \
         point included):\n\n| factor | setting | values | service rate | mean wait (s) | \
         mean total delay (s) | rebalancing km | epoch mean (s) | search nodes (M) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for (factor, settings) in lines {
        for (setting, points) in settings {
            let spread = |m: &Metric| {
                let v: Vec<f64> = points
                    .iter()
                    .filter_map(|p| (m.value)(&p.outcome.summary))
                    .collect();
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                opt((!v.is_empty()).then_some(hi - lo), m.decimals)
            };
            let _ = writeln!(
                md,
                "| `{factor}` | {} | {} | {} | {} | {} | {} | {} | {} |",
                short_label(setting),
                sorted(points)
                    .iter()
                    .map(|p| p.shown.clone())
                    .collect::<Vec<_>>()
                    .join(", "),
                spread(&METRICS[0]),
                spread(&METRICS[1]),
                spread(&METRICS[2]),
                spread(&METRICS[3]),
                spread(&METRICS[5]),
                spread(&METRICS[6]),
            );
        }
    }
    md
}

fn sorted<'a, 'b>(points: &'b [Point<'a>]) -> Vec<&'b Point<'a>> {
    let mut v: Vec<&Point> = points.iter().collect();
    if v.iter().all(|p| p.x.is_some()) {
        v.sort_by(|a, b| a.x.unwrap_or(0.0).total_cmp(&b.x.unwrap_or(0.0)));
    }
    v
}

/// Every metric at every value, with the change against the base point.
fn factor_table(settings: &BTreeMap<String, Vec<Point<'_>>>) -> String {
    let mut md = String::from("| setting | value | audit |");
    for m in &METRICS {
        let _ = write!(md, " {} |", m.name);
    }
    md.push_str("\n|---|---|---|");
    md.push_str(&"---|".repeat(METRICS.len()));
    md.push('\n');
    for (setting, points) in settings {
        let base = points.iter().find(|p| p.is_base);
        for p in sorted(points) {
            let s = &p.outcome.summary;
            let mark = if p.is_base { " (base)" } else { "" };
            let _ = write!(
                md,
                "| {} | {}{mark} | {} |",
                short_label(setting),
                p.shown,
                s.audit_violations
            );
            for m in &METRICS {
                let v = (m.value)(s);
                let delta = match (base, v) {
                    (Some(b), Some(v)) if !p.is_base => (m.value)(&b.outcome.summary)
                        .map(|bv| format!(" ({:+.*})", m.decimals, v - bv))
                        .unwrap_or_default(),
                    _ => String::new(),
                };
                let _ = write!(md, " {}{delta} |", opt(v, m.decimals));
            }
            md.push('\n');
        }
    }
    md
}

/// A setting's label for a figure key: `07:00-08:30, 3000 veh, Ω/Δ 300/600` for
/// `window=07:00-08:30 vehicles=3000 max_wait_s=300 max_delay_s=600` (other keys as written).
fn short_label(setting: &str) -> String {
    let mut parts = Vec::new();
    let mut wait = None;
    for kv in setting.split(' ') {
        match kv.split_once('=') {
            Some(("window", v)) => parts.push(v.to_string()),
            Some(("vehicles", v)) => parts.push(format!("{v} veh")),
            Some(("capacity", v)) => parts.push(format!("cap {v}")),
            Some(("method", v)) => parts.push(v.to_string()),
            Some(("max_wait_s", v)) => wait = Some(v.to_string()),
            Some(("max_delay_s", v)) => {
                parts.push(format!("Ω/Δ {}/{v}", wait.take().unwrap_or_default()))
            }
            _ => parts.push(kv.to_string()),
        }
    }
    if let Some(w) = wait {
        parts.push(format!("Ω {w}"));
    }
    parts.join(", ")
}

/// `sensitivity_<factor>`: one panel per metric, x = the factor's value, y = the change
/// against the setting's base point (so settings of very different levels share an axis and
/// every line passes through 0 at the paper's value), one line per setting; `None` if the
/// factor's values are not numbers.
fn factor_figure(
    out: &Path,
    factor: &str,
    settings: &BTreeMap<String, Vec<Point<'_>>>,
) -> Result<Option<String>, ReportError> {
    if !settings.values().flatten().all(|p| p.x.is_some()) {
        return Ok(None);
    }
    let short = factor.rsplit('.').next().unwrap_or(factor);
    let panels: Vec<Panel> = METRICS
        .iter()
        .map(|m| Panel {
            title: format!("{} − base", m.name),
            x_label: short.to_string(),
            y_label: format!("change, {}", m.axis),
            clock: false,
            series: settings
                .iter()
                .map(|(setting, points)| {
                    let base = points
                        .iter()
                        .find(|p| p.is_base)
                        .and_then(|p| (m.value)(&p.outcome.summary));
                    Series {
                        label: setting.clone(),
                        points: sorted(points)
                            .iter()
                            .filter_map(|p| Some((p.x?, (m.value)(&p.outcome.summary)? - base?)))
                            .collect(),
                    }
                })
                .collect(),
        })
        .collect();
    let key: Vec<String> = settings.keys().map(|s| short_label(s)).collect();
    let stem = format!("sensitivity_{}", factor.replace(['.', ','], "_"));
    figure_keyed(
        &out.join(&stem),
        &format!("Sensitivity to {factor} (change against each setting's base point)"),
        &panels,
        4,
        Some(&key),
    )?;
    Ok(Some(stem))
}

#[cfg(test)]
mod tests {
    #[test]
    fn settings_get_short_labels() {
        assert_eq!(
            super::short_label("window=07:00-08:30 vehicles=3000 max_wait_s=300 max_delay_s=600"),
            "07:00-08:30, 3000 veh, Ω/Δ 300/600"
        );
        assert_eq!(super::short_label("base"), "base");
        assert_eq!(super::short_label("seed=2 max_wait_s=60"), "seed=2, Ω 60");
    }
}
