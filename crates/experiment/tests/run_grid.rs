//! A small grid end to end: cells run in parallel, outputs per cell, combined results and
//! figures, `resume` skips finished cells
//! and refuses cells that were run with another scenario.

use ridepool_experiment::{grid, report, runner, RunOptions};
use std::sync::atomic::AtomicBool;

#[test]
fn grid_runs_resumes_and_reports() {
    let dir = tempfile::tempdir().expect("tmp");
    let g = dir.path().join("g.toml");
    std::fs::write(&g, "[base]\nwindow = \"08:00-08:05\"\n[grid]\nmethod = [\"original\", \"speedup\"]\nvehicles = [15, 30]\n")
        .expect("write");
    let cells = grid::read(&g).expect("cells");
    assert_eq!(cells.len(), 4);
    let out = dir.path().join("out");
    let opts = RunOptions {
        out: out.clone(),
        jobs: 2,
        resume: false,
        threads: 2,
    };
    let stop = AtomicBool::new(false);
    let first = runner::run(&cells, &opts, &stop, &|_| {}).expect("run");
    assert_eq!(first.len(), 4);
    assert!(first
        .iter()
        .all(|o| !o.resumed && o.summary.complete && o.summary.audit_violations == 0));
    for c in &cells {
        let d = runner::cell_dir(&out, c);
        for f in [
            "summary.json",
            "requests.csv",
            "epochs.csv",
            "scenario.toml",
            "report.md",
        ] {
            assert!(d.join(f).is_file(), "{} missing {f}", c.name);
        }
    }
    report::grid_report(&out, &first, None).expect("report");
    let csv = std::fs::read_to_string(out.join("results.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 5);
    assert!(std::fs::read_to_string(out.join("results.md"))
        .expect("md")
        .contains("| original |"));
    // A cell's report can be rebuilt from its summary.json and epochs.csv alone.
    let d = runner::cell_dir(&out, &cells[0]);
    std::fs::remove_file(d.join("report.md")).expect("rm");
    report::rebuild_simulation_report(&d).expect("rebuild");
    assert!(std::fs::read_to_string(d.join("report.md"))
        .expect("report")
        .contains("service rate"));
    // Resume: nothing is re-run, summaries are read back.
    let resume = RunOptions {
        resume: true,
        ..opts
    };
    let again = runner::run(&cells, &resume, &stop, &|_| {}).expect("resume");
    assert!(again.iter().all(|o| o.resumed));
    assert_eq!(
        again.iter().map(|o| o.summary.n_served).collect::<Vec<_>>(),
        first.iter().map(|o| o.summary.n_served).collect::<Vec<_>>()
    );
    // A changed grid (another seed) must not silently reuse the old cells.
    std::fs::write(&g, "[base]\nwindow = \"08:00-08:05\"\nseed = 7\n[grid]\nmethod = [\"original\", \"speedup\"]\nvehicles = [15, 30]\n")
        .expect("write");
    let changed = grid::read(&g).expect("cells");
    let err = runner::run(&changed, &resume, &stop, &|_| {}).expect_err("stale cells");
    assert!(
        matches!(err, ridepool_experiment::ExperimentError::Stale { .. }),
        "{err}"
    );
}

/// A one-factor-at-a-time sweep: the base point and one cell per changed value, and the
/// report's sensitivity section with a table per factor and a figure for a numeric one.
#[test]
fn a_sweep_runs_and_reports_each_factor() {
    let dir = tempfile::tempdir().expect("tmp");
    let g = dir.path().join("g.toml");
    std::fs::write(
        &g,
        "[base]\nwindow = \"08:00-08:05\"\nmethod = \"speedup\"\nvehicles = 15\n\
         [grid]\nmax_wait_s = [300]\n\
         [sweep]\n\"dispatch.one_to_one.gamma\" = [1.0, 3.0]\n\"techniques.rebalancer\" = [\"none\"]\n",
    )
    .expect("write");
    let cells = grid::read(&g).expect("cells");
    // gamma 3.0 is the default: the base point, not run twice.
    assert_eq!(cells.len(), 3);
    let out = dir.path().join("out");
    let opts = RunOptions {
        out: out.clone(),
        jobs: 1,
        resume: false,
        threads: 1,
    };
    let done = runner::run(&cells, &opts, &AtomicBool::new(false), &|_| {}).expect("run");
    report::grid_report(&out, &done, None).expect("report");
    let md = std::fs::read_to_string(out.join("results.md")).expect("md");
    assert!(md.contains("## Sensitivity (one factor at a time)"), "{md}");
    assert!(md.contains("### `dispatch.one_to_one.gamma`"));
    assert!(md.contains("### `techniques.rebalancer`"));
    assert!(md.contains("| Ω 300 | 3.0 (base) |"), "{md}");
    assert!(md.contains("| Ω 300 | none |"), "{md}");
    if ridepool_experiment::plot::fonts_ready() {
        assert!(out
            .join("sensitivity_dispatch_one_to_one_gamma.svg")
            .is_file());
        assert!(!out.join("sensitivity_techniques_rebalancer.svg").exists());
    }
}
