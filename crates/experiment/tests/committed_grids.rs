//! Every grid file committed under `experiments/` parses into valid cells (so the commands in
//! docs/results.md keep working), and the paper grid has the 36 cells; every scenario
//! under `experiments/scenarios/` parses.

use ridepool_experiment::grid;
use std::path::{Path, PathBuf};

/// The `.toml` files directly in `experiments/<sub>`.
fn toml_files(sub: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../experiments")
        .join(sub);
    std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect()
}

#[test]
fn committed_grid_files_parse() {
    let files = toml_files("");
    for path in &files {
        let cells = grid::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(!cells.is_empty(), "{}: no cells", path.display());
    }
    let n = files.len();
    assert!(n >= 4, "only {n} grid files found");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments");
    let paper = grid::read(&dir.join("paper-table1.toml")).expect("paper grid");
    assert_eq!(paper.len(), 36);
}

#[test]
fn committed_scenarios_parse() {
    let files = toml_files("scenarios");
    for path in &files {
        let s = ridepool_sim::Scenario::from_file(path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(s.vehicles > 0, "{}", path.display());
    }
    let n = files.len();
    assert!(n >= 4, "only {n} scenario files found");
}
