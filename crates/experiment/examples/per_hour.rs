//! Per-hour service rate and mean wait of several runs, as a Markdown table and a figure
//! (docs/results.md, "Time-of-day link times"):
//!
//! ```sh
//! cargo run --release -p ridepool-experiment --example per_hour -- docs/figures/hourly/per_hour \
//!   "daily=out/hourly-vs-daily/cells/…daily…" "hourly=out/hourly-vs-daily/cells/…hourly…"
//! ```
//!
//! A request counts in the hour it was made; wait is over served requests.

use ridepool_experiment::plot::{figure_keyed, Panel, Series};
use std::collections::BTreeMap;
use std::path::Path;

/// Per hour of request: (requests, served, Σ wait of the served).
type Hours = BTreeMap<u32, (u64, u64, f64)>;

/// A run's [`Hours`].
fn per_hour(run: &Path) -> Hours {
    let path = run.join("requests.csv");
    let mut rd =
        csv::Reader::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let h = rd.headers().expect("header").clone();
    let col = |name: &str| {
        h.iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no {name}"))
    };
    let (t, st, w) = (col("request_time_s"), col("status"), col("wait_s"));
    let mut out = Hours::new();
    for row in rd.records() {
        let row = row.expect("row");
        let hour = (row[t].parse::<f64>().expect("time") / 3600.0) as u32;
        let e = out.entry(hour).or_default();
        e.0 += 1;
        if &row[st] == "served" {
            e.1 += 1;
            e.2 += row[w].parse::<f64>().expect("wait");
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (stem, runs) = args
        .split_first()
        .expect("usage: per_hour STEM LABEL=RUN_DIR...");
    let runs: Vec<(String, Hours)> = runs
        .iter()
        .map(|a| {
            let (label, dir) = a.split_once('=').expect("LABEL=RUN_DIR");
            (label.to_string(), per_hour(Path::new(dir)))
        })
        .collect();
    print!("| hour |");
    for (l, _) in &runs {
        print!(" {l}: requests | served | service rate | mean wait (s) |");
    }
    println!();
    println!("|---|{}", "---|---|---|---|".repeat(runs.len()));
    let hours: Vec<u32> = runs[0].1.keys().copied().collect();
    for h in &hours {
        print!("| {h:02}:00 |");
        for (_, m) in &runs {
            let (n, s, w) = m.get(h).copied().unwrap_or_default();
            print!(
                " {n} | {s} | {:.4} | {:.1} |",
                s as f64 / n.max(1) as f64,
                w / s.max(1) as f64
            );
        }
        println!();
    }
    let series = |f: &dyn Fn(&(u64, u64, f64)) -> f64| -> Vec<Series> {
        runs.iter()
            .map(|(l, m)| Series {
                label: l.clone(),
                points: m.iter().map(|(&h, v)| (h as f64 + 0.5, f(v))).collect(),
            })
            .collect()
    };
    let panels = [
        Panel {
            title: "service rate by hour of request".into(),
            x_label: "hour".into(),
            y_label: "service rate".into(),
            clock: true,
            series: series(&|v| v.1 as f64 / v.0.max(1) as f64),
        },
        Panel {
            title: "mean wait by hour of request".into(),
            x_label: "hour".into(),
            y_label: "mean wait (s)".into(),
            clock: true,
            series: series(&|v| v.2 / v.1.max(1) as f64),
        },
    ];
    let key: Vec<String> = runs.iter().map(|r| r.0.clone()).collect();
    let files = figure_keyed(
        Path::new(stem),
        "Daily-mean against hourly link times",
        &panels,
        2,
        Some(&key),
    )
    .expect("figure");
    eprintln!("wrote {files:?}");
}
