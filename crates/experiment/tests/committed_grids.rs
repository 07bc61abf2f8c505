//! Every grid file committed under `experiments/` parses into valid cells (so the commands in
//! docs/results.md keep working), and the paper grid has the 36 cells; every scenario
//! under `experiments/scenarios/` parses.

use ridepool_experiment::grid;
use std::path::Path;

#[test]
fn committed_grid_files_parse() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("experiments/") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            let cells = grid::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(!cells.is_empty(), "{}: no cells", path.display());
            n += 1;
        }
    }
    assert!(n >= 4, "only {n} grid files found");
    let paper = grid::read(&dir.join("paper-table1.toml")).expect("paper grid");
    assert_eq!(paper.len(), 36);
}

#[test]
fn committed_scenarios_parse() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("experiments/scenarios/") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            let s = ridepool_sim::Scenario::from_file(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(s.vehicles > 0, "{}", path.display());
            n += 1;
        }
    }
    assert!(n >= 4, "only {n} scenario files found");
}
