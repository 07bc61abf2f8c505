//! Reports: Markdown with tables and figures, for one simulation and for a grid, and the
//! comparison against a reference table.

use crate::error::ReportError;
use crate::grid::CellOutcome;
use crate::plot::{figure, Panel, Series};
use crate::reference::{method_key, RefRow};
use ridepool_sim::{SimResult, Summary};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Writes `bytes` under a temporary name and renames it, so a file that exists is complete.
fn write(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(|e| ReportError::file(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ReportError::file(path, e))
}

/// `x` with `p` decimals, or `–` when there is no value (e.g. a mean over no served request).
pub fn opt(x: Option<f64>, p: usize) -> String {
    x.map_or_else(|| "–".to_string(), |v| format!("{v:.p$}"))
}

/// The summary as (metric, value) rows, shared by the Markdown report and the CLI table.
pub fn summary_rows(s: &Summary) -> Vec<(&'static str, String)> {
    vec![
        ("method", s.method.clone()),
        (
            "vehicles x capacity",
            format!("{} x {}", s.vehicles, s.capacity),
        ),
        (
            "max wait / max delay (s)",
            format!("{} / {}", s.max_wait_s, s.max_delay_s),
        ),
        ("requests", s.n_requests.to_string()),
        (
            "served / rejected",
            if s.n_declined > 0 {
                format!(
                    "{} / {} (and {} declined on arrival)",
                    s.n_served, s.n_rejected, s.n_declined
                )
            } else {
                format!("{} / {}", s.n_served, s.n_rejected)
            },
        ),
        ("service rate", format!("{:.4}", s.service_rate)),
        ("mean wait (s)", opt(s.mean_wait_s, 2)),
        (
            "mean in-vehicle delay (s)",
            opt(s.mean_in_vehicle_delay_s, 2),
        ),
        ("mean total delay (s)", opt(s.mean_total_delay_s, 2)),
        ("epochs", s.n_epochs.to_string()),
        (
            "epoch time mean / p95 / max (s)",
            format!(
                "{} / {} / {}",
                opt(s.mean_epoch_s, 4),
                opt(s.p95_epoch_s, 4),
                opt(s.max_epoch_s, 4)
            ),
        ),
        (
            "vehicle km (empty, rebalancing)",
            format!(
                "{:.1} ({:.1}, {:.1})",
                s.vehicle_km, s.empty_km, s.rebalancing_km
            ),
        ),
        ("mean occupancy", format!("{:.3}", s.mean_occupancy)),
        ("ILP fallbacks", s.ilp_fallbacks.to_string()),
        (
            "audit violations",
            if s.audited {
                s.audit_violations.to_string()
            } else {
                "not audited".into()
            },
        ),
        (
            "wall time (s)",
            format!(
                "{:.2} (start-up {:.2} incl. oracle {:.2} {}, run {:.2}{})",
                s.startup_s + s.wall_s,
                s.startup_s,
                s.oracle_build_s,
                s.oracle,
                s.wall_s,
                if s.hourly_oracle_builds > 0 {
                    format!(
                        " incl. {} hourly oracles {:.2}",
                        s.hourly_oracle_builds, s.hourly_oracle_build_s
                    )
                } else {
                    String::new()
                }
            ),
        ),
    ]
}

/// Summary as a Markdown table.
pub fn summary_table(s: &Summary) -> String {
    let mut t = String::from("| metric | value |\n|---|---|\n");
    for (k, v) in summary_rows(s) {
        let _ = writeln!(t, "| {k} | {v} |");
    }
    t
}

/// `report.md` and `timeseries.{svg,png}` for one simulation's folder.
pub fn simulation_report(dir: &Path, res: &SimResult) -> Result<(), ReportError> {
    report_from_parts(dir, &res.summary, &res.epochs)
}

/// Rebuilds `report.md` and the time series of a finished simulation from its
/// `summary.json` and `epochs.csv`.
pub fn rebuild_simulation_report(dir: &Path) -> Result<(), ReportError> {
    let sp = dir.join("summary.json");
    let bytes = std::fs::read(&sp).map_err(|e| ReportError::file(&sp, e))?;
    let summary: Summary = serde_json::from_slice(&bytes).map_err(|e| ReportError::file(&sp, e))?;
    let ep = dir.join("epochs.csv");
    let mut rd = csv::Reader::from_path(&ep).map_err(|e| ReportError::file(&ep, e))?;
    let mut epochs = Vec::new();
    for (i, row) in rd.deserialize().enumerate() {
        epochs.push(row.map_err(|e| ReportError::Line {
            path: ep.clone(),
            line: i + 2,
            problem: e.to_string(),
        })?);
    }
    report_from_parts(dir, &summary, &epochs)
}

fn report_from_parts(
    dir: &Path,
    summary: &Summary,
    epochs: &[ridepool_sim::metrics::EpochRecord],
) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|e| ReportError::file(dir, e))?;
    let hours = |e: &ridepool_sim::metrics::EpochRecord| e.time_s / 3600.0;
    let series = |label: &str, f: &dyn Fn(&ridepool_sim::metrics::EpochRecord) -> f64| Series {
        label: label.into(),
        points: epochs.iter().map(|e| (hours(e), f(e))).collect(),
    };
    let panels = vec![
        Panel {
            title: "Requests in the pool".into(),
            x_label: "time of day".into(),
            clock: true,
            y_label: "requests".into(),
            series: vec![series("pool", &|e| e.pool as f64)],
        },
        Panel {
            title: "Idle and rebalancing vehicles".into(),
            x_label: "time of day".into(),
            clock: true,
            y_label: "vehicles".into(),
            series: vec![
                series("idle", &|e| e.idle_vehicles as f64),
                series("rebalancing", &|e| e.rebalancing_vehicles as f64),
            ],
        },
        Panel {
            title: "Computation time per epoch".into(),
            x_label: "time of day".into(),
            clock: true,
            y_label: "seconds".into(),
            series: vec![series("epoch", &|e| e.epoch_s)],
        },
    ];
    let mut md = format!("# Simulation report\n\n{}\n", summary_table(summary));
    match figure(&dir.join("timeseries"), "Per-epoch time series", &panels, 3) {
        Ok(_) => md.push_str("\n![per-epoch time series](timeseries.svg)\n"),
        Err(e) => {
            let _ = writeln!(md, "\n(figures not drawn: {e})");
        }
    }
    write(&dir.join("report.md"), md.as_bytes())
}

/// One results row.
#[derive(serde::Serialize)]
struct Row<'a> {
    cell: &'a str,
    method: &'a str,
    vehicles: usize,
    capacity: u8,
    max_wait_s: f64,
    max_delay_s: f64,
    seed: u64,
    window: &'a str,
    n_requests: usize,
    n_served: usize,
    service_rate: f64,
    mean_wait_s: Option<f64>,
    mean_in_vehicle_delay_s: Option<f64>,
    mean_total_delay_s: Option<f64>,
    n_epochs: usize,
    mean_epoch_s: Option<f64>,
    p95_epoch_s: Option<f64>,
    max_epoch_s: Option<f64>,
    vehicle_km: f64,
    empty_km: f64,
    rebalancing_km: f64,
    mean_occupancy: f64,
    ilp_fallbacks: usize,
    audit_violations: u64,
    search_nodes: u64,
    rv_checks: u64,
    shipped_kmeans: u64,
    shipped_round_robin: u64,
    rtv_truncated: u64,
    unserviceable: u64,
    infeasible_base: u64,
    lost_assigned: u64,
    lost_trips: u64,
    rv_s: f64,
    rtv_s: f64,
    ilp_s: f64,
    rebalance_s: f64,
    wall_s: f64,
    startup_s: f64,
}

impl<'a> Row<'a> {
    /// The row of one cell. The summary is destructured without `..`, so a field added to
    /// [`Summary`] does not compile until it is either carried here or named as left out.
    fn new(o: &'a CellOutcome) -> Self {
        let Summary {
            method,
            vehicles,
            capacity,
            max_wait_s,
            max_delay_s,
            seed,
            n_requests,
            n_served,
            n_rejected: _,
            n_declined: _,
            service_rate,
            mean_wait_s,
            mean_in_vehicle_delay_s,
            mean_total_delay_s,
            n_epochs,
            mean_epoch_s,
            p95_epoch_s,
            max_epoch_s,
            vehicle_km,
            empty_km,
            rebalancing_km,
            mean_occupancy,
            audit_violations,
            audit_by_kind: _,
            audited: _,
            ilp_fallbacks,
            search_nodes,
            rv_checks,
            shipped_kmeans,
            shipped_round_robin,
            rtv_truncated,
            unserviceable,
            infeasible_base,
            lost_assigned,
            lost_trips,
            phase_s: [rv_s, rtv_s, ilp_s, rebalance_s],
            wall_s,
            startup_s,
            complete: _,
            warnings: _,
            version: _,
            oracle: _,
            oracle_build_s: _,
            oracle_bytes: _,
            hourly_oracle_builds: _,
            hourly_oracle_build_s: _,
            scenario: _,
        } = &o.summary;
        Row {
            cell: &o.cell.name,
            method,
            vehicles: *vehicles,
            capacity: *capacity,
            max_wait_s: *max_wait_s,
            max_delay_s: *max_delay_s,
            seed: *seed,
            window: &o.cell.scenario.window,
            n_requests: *n_requests,
            n_served: *n_served,
            service_rate: *service_rate,
            mean_wait_s: *mean_wait_s,
            mean_in_vehicle_delay_s: *mean_in_vehicle_delay_s,
            mean_total_delay_s: *mean_total_delay_s,
            n_epochs: *n_epochs,
            mean_epoch_s: *mean_epoch_s,
            p95_epoch_s: *p95_epoch_s,
            max_epoch_s: *max_epoch_s,
            vehicle_km: *vehicle_km,
            empty_km: *empty_km,
            rebalancing_km: *rebalancing_km,
            mean_occupancy: *mean_occupancy,
            ilp_fallbacks: *ilp_fallbacks,
            audit_violations: *audit_violations,
            search_nodes: *search_nodes,
            rv_checks: *rv_checks,
            shipped_kmeans: *shipped_kmeans,
            shipped_round_robin: *shipped_round_robin,
            rtv_truncated: *rtv_truncated,
            unserviceable: *unserviceable,
            infeasible_base: *infeasible_base,
            lost_assigned: *lost_assigned,
            lost_trips: *lost_trips,
            rv_s: *rv_s,
            rtv_s: *rtv_s,
            ilp_s: *ilp_s,
            rebalance_s: *rebalance_s,
            wall_s: *wall_s,
            startup_s: *startup_s,
        }
    }
}

type Group = (u8, u64, u64);

fn group_key(s: &Summary) -> Group {
    (s.capacity, s.max_wait_s.to_bits(), s.max_delay_s.to_bits())
}

/// `results.csv`, `results.md` (with the reference comparison when given) and the figures.
pub fn grid_report(
    out: &Path,
    outcomes: &[CellOutcome],
    reference: Option<&[RefRow]>,
) -> Result<(), ReportError> {
    std::fs::create_dir_all(out).map_err(|e| ReportError::file(out, e))?;
    let csv_path = out.join("results.csv");
    let mut w = csv::Writer::from_writer(Vec::new());
    for o in outcomes {
        w.serialize(Row::new(o))
            .map_err(|e| ReportError::file(&csv_path, e))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| ReportError::file(&csv_path, e))?;
    write(&csv_path, &bytes)?;

    let mut md = String::from("# Experiment results\n\n");
    md.push_str("| cell | method | vehicles | cap | Ω/Δ (s) | requests | service rate | mean wait (s) | mean total delay (s) | epoch mean / p95 (s) | audit |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    for o in outcomes {
        let s = &o.summary;
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {}/{} | {} | {:.4} | {} | {} | {} / {} | {} |",
            o.cell.name,
            s.method,
            s.vehicles,
            s.capacity,
            s.max_wait_s,
            s.max_delay_s,
            s.n_requests,
            s.service_rate,
            opt(s.mean_wait_s, 2),
            opt(s.mean_total_delay_s, 2),
            opt(s.mean_epoch_s, 4),
            opt(s.p95_epoch_s, 4),
            s.audit_violations
        );
    }
    if let Some(rows) = reference {
        md.push_str(&comparison_table(outcomes, rows));
    }
    md.push_str(&speedup_table(outcomes));
    md.push_str(&crate::sensitivity::section(out, outcomes));
    // Figures: per (capacity, Ω/Δ) panel, x = fleet size, one series per method.
    let mut groups: BTreeMap<Group, BTreeMap<String, Vec<&Summary>>> = BTreeMap::new();
    for o in outcomes {
        groups
            .entry(group_key(&o.summary))
            .or_default()
            .entry(o.summary.method.clone())
            .or_default()
            .push(&o.summary);
    }
    let metric_panels = |f: &dyn Fn(&Summary) -> f64, y: &str| -> Vec<Panel> {
        groups
            .iter()
            .map(|(&(cap, w, d), by_method)| Panel {
                title: format!(
                    "capacity {cap}, Ω/Δ {}/{} s",
                    f64::from_bits(w),
                    f64::from_bits(d)
                ),
                x_label: "vehicles".into(),
                clock: false,
                y_label: y.into(),
                series: by_method
                    .iter()
                    .map(|(m, v)| {
                        let mut pts: Vec<(f64, f64)> =
                            v.iter().map(|s| (s.vehicles as f64, f(s))).collect();
                        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                        Series {
                            label: m.clone(),
                            points: pts,
                        }
                    })
                    .collect(),
            })
            .collect()
    };
    let cols = groups.len().clamp(1, 2);
    type Metric = fn(&Summary) -> f64;
    let figs: [(&str, &str, Metric, &str); 5] = [
        (
            "service_rate",
            "Service rate",
            |s| s.service_rate,
            "service rate",
        ),
        (
            "mean_wait",
            "Mean waiting time",
            |s| s.mean_wait_s.unwrap_or(f64::NAN),
            "seconds",
        ),
        (
            "mean_total_delay",
            "Mean total delay",
            |s| s.mean_total_delay_s.unwrap_or(f64::NAN),
            "seconds",
        ),
        (
            "epoch_time_mean",
            "Computation time per epoch (mean)",
            |s| s.mean_epoch_s.unwrap_or(f64::NAN),
            "seconds",
        ),
        (
            "epoch_time_p95",
            "Computation time per epoch (p95)",
            |s| s.p95_epoch_s.unwrap_or(f64::NAN),
            "seconds",
        ),
    ];
    md.push_str("\n## Figures\n\n");
    for (stem, title, f, y) in figs.iter() {
        match figure(&out.join(stem), title, &metric_panels(f, y), cols) {
            Ok(_) => {
                let _ = writeln!(md, "![{title}]({stem}.svg)\n");
            }
            Err(e) => {
                let _ = writeln!(md, "({title}: {e})\n");
                break;
            }
        }
    }
    write(&out.join("results.md"), md.as_bytes())
}

/// Ours against theirs, cell by cell: value, reference, ratio.
pub fn comparison_table(outcomes: &[CellOutcome], rows: &[RefRow]) -> String {
    let mut md = String::from("\n## Against the reference\n\nEach cell: ours / theirs (ratio ours ÷ theirs).\n\n| vehicles | cap | Ω/Δ | method | epoch time (s) | service rate | mean wait (s) | mean total delay (s) |\n|---|---|---|---|---|---|---|---|\n");
    let mut unmatched = 0;
    for r in rows {
        let Some(m) = method_key(&r.method) else {
            continue;
        };
        let ours = outcomes.iter().find(|o| {
            let s = &o.summary;
            s.method == m
                && s.vehicles == r.vehicles
                && s.capacity == r.capacity
                && s.max_wait_s == r.max_wait_s
                && s.max_delay_s == r.max_delay_s
        });
        let cell = |a: Option<f64>, b: f64, p: usize| match a {
            Some(a) => format!("{a:.p$} / {b:.p$} ({:.3})", a / b),
            None => format!("– / {b:.p$}"),
        };
        match ours {
            Some(o) => {
                let s = &o.summary;
                let _ = writeln!(
                    md,
                    "| {} | {} | {}/{} | {} | {} | {} | {} | {} |",
                    r.vehicles,
                    r.capacity,
                    r.max_wait_s,
                    r.max_delay_s,
                    r.method,
                    cell(s.mean_epoch_s, r.mean_comp_time_s, 3),
                    cell(Some(s.service_rate), r.service_rate, 3),
                    cell(s.mean_wait_s, r.mean_wait_s, 1),
                    cell(s.mean_total_delay_s, r.mean_total_delay_s, 1)
                );
            }
            None => unmatched += 1,
        }
    }
    if unmatched > 0 {
        let _ = writeln!(
            md,
            "\n{unmatched} reference rows have no matching cell in this experiment."
        );
    }
    md
}

/// Mean epoch time of `speedup` (and `proactive`) relative to `original` on the same cell
/// parameters (every grid value but the method, and the seed), when both ran. Grid values
/// other than fleet, capacity and Ω/Δ (e.g. `link_times`) get a column of their own.
pub fn speedup_table(outcomes: &[CellOutcome]) -> String {
    const SHOWN: [&str; 4] = ["vehicles", "capacity", "max_wait_s", "max_delay_s"];
    fn key(o: &CellOutcome) -> (Vec<&(String, String)>, u64, usize, u8) {
        let values = o
            .cell
            .values
            .iter()
            .filter(|(k, _)| k != "method")
            .collect();
        (
            values,
            o.summary.seed,
            o.summary.vehicles,
            o.summary.capacity,
        )
    }
    let others = |o: &CellOutcome| {
        o.cell
            .values
            .iter()
            .filter(|(k, _)| k != "method" && !SHOWN.contains(&k.as_str()))
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut md = String::new();
    let mut reductions = Vec::new();
    for o in outcomes.iter().filter(|o| o.summary.method == "original") {
        for m in ["speedup", "proactive"] {
            if let Some(f) = outcomes
                .iter()
                .find(|x| x.summary.method == m && key(x) == key(o))
            {
                if let (Some(a), Some(b)) = (o.summary.mean_epoch_s, f.summary.mean_epoch_s) {
                    reductions.push((o.summary.clone(), others(o), m, a, b));
                }
            }
        }
    }
    if reductions.is_empty() {
        return md;
    }
    let with_others = reductions.iter().any(|r| !r.1.is_empty());
    md.push_str("\n## Computation time against `original` (same machine, same run)\n\n| vehicles | cap | Ω/Δ |");
    md.push_str(if with_others { " setting |" } else { "" });
    md.push_str(" method | original (s) | method (s) | reduction |\n|---|---|---|");
    md.push_str(if with_others { "---|" } else { "" });
    md.push_str("---|---|---|---|\n");
    let mut sum = BTreeMap::<&str, (f64, usize)>::new();
    for (s, other, m, a, b) in &reductions {
        let red = 1.0 - b / a;
        let e = sum.entry(m).or_default();
        e.0 += red;
        e.1 += 1;
        let setting = if with_others {
            format!(" {other} |")
        } else {
            String::new()
        };
        let _ = writeln!(
            md,
            "| {} | {} | {}/{} |{setting} {m} | {a:.4} | {b:.4} | {:.1} % |",
            s.vehicles,
            s.capacity,
            s.max_wait_s,
            s.max_delay_s,
            100.0 * red
        );
    }
    for (m, (t, n)) in sum {
        let _ = writeln!(md, "\nMean reduction, {m}: {:.1} % over {n} cells (the paper reports 87 % for Speed-up, 81 % for Speed-up+Proactive).", 100.0 * t / n as f64);
    }
    md
}
