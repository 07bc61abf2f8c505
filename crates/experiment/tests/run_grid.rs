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
