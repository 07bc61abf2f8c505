//! Running the cells of a grid: one after another or `jobs` at a time, each in its own folder,
//! skipping finished cells with `resume`. A cell's files appear atomically, so an interrupted
//! run loses at most the cells that were running.

use crate::error::{CellError, ExperimentError};
use crate::grid::{Cell, CellOutcome};
use crate::report;
use ridepool_sim::{load, output, Summary};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// How to run a grid.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Cells at a time.
    pub jobs: usize,
    /// Skip cells whose complete `summary.json` exists.
    pub resume: bool,
    /// Threads in all (split among jobs; 0 = one per core).
    pub threads: usize,
}

/// Progress notifications.
#[derive(Clone, Debug)]
pub enum Note {
    /// A cell started (index, name).
    Started(usize, String),
    /// A cell's simulated progress (index, fraction of its window done).
    Epoch(usize, f64),
    /// A cell finished (index, name, summary).
    Finished(usize, String, Box<Summary>),
    /// A cell was skipped by `resume`.
    Skipped(usize, String),
}

/// The folder of a cell.
pub fn cell_dir(out: &Path, cell: &Cell) -> PathBuf {
    out.join("cells").join(&cell.name)
}

fn finished_summary(dir: &Path) -> Option<Summary> {
    let s: Summary = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).ok()?).ok()?;
    s.complete.then_some(s)
}

fn scenario_text(cell: &Cell) -> String {
    crate::grid::scenario_toml(&cell.scenario)
}

/// A finished cell `resume` may reuse: its summary, if its stored scenario is this cell's.
fn reusable(cell: &Cell, dir: &Path) -> Result<Option<Summary>, ExperimentError> {
    let Some(s) = finished_summary(dir) else {
        return Ok(None);
    };
    match std::fs::read_to_string(dir.join("scenario.toml")) {
        Ok(text) if text == scenario_text(cell) => Ok(Some(s)),
        _ => Err(ExperimentError::Stale {
            cell: cell.name.clone(),
            dir: dir.into(),
        }),
    }
}

fn run_cell(
    cell: &Cell,
    dir: &Path,
    stop: &AtomicBool,
    on_epoch: &mut dyn FnMut(f64),
) -> Result<Summary, CellError> {
    let inputs = load::load(&cell.scenario)?;
    let span = inputs.window.len().as_secs_f64().max(1.0);
    let start = inputs.window.start.as_secs_f64();
    let res = ridepool_sim::simulate(&cell.scenario, &inputs, stop, &mut |p| {
        on_epoch(((p.time.as_secs_f64() - start) / span).clamp(0.0, 1.0));
    })?;
    std::fs::create_dir_all(dir).map_err(|e| ridepool_sim::SimError::Output {
        path: dir.into(),
        problem: e.to_string(),
    })?;
    let scen = scenario_text(cell);
    std::fs::write(dir.join("scenario.toml"), scen).map_err(|e| {
        ridepool_sim::SimError::Output {
            path: dir.join("scenario.toml"),
            problem: e.to_string(),
        }
    })?;
    report::simulation_report(dir, &res)?;
    output::write(dir, &res)?;
    Ok(res.summary)
}

/// Runs every cell (see [`RunOptions`]); `note` is called from worker threads.
pub fn run(
    cells: &[Cell],
    opts: &RunOptions,
    stop: &AtomicBool,
    note: &(dyn Fn(Note) + Sync),
) -> Result<Vec<CellOutcome>, ExperimentError> {
    let jobs = opts.jobs.clamp(1, cells.len().max(1));
    let total_threads = if opts.threads > 0 {
        opts.threads
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    };
    let inner = (total_threads / jobs).max(1);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<CellOutcome, ExperimentError>>>> = Mutex::new(Vec::new());
    if let Ok(mut r) = results.lock() {
        r.resize_with(cells.len(), || None);
    }
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(inner).build();
                loop {
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= cells.len() {
                        break;
                    }
                    let cell = &cells[i];
                    let dir = cell_dir(&opts.out, cell);
                    let previous = if opts.resume {
                        reusable(cell, &dir)
                    } else {
                        Ok(None)
                    };
                    let outcome = match previous {
                        Err(e) => Err(e),
                        Ok(Some(s)) => {
                            note(Note::Skipped(i, cell.name.clone()));
                            Ok(CellOutcome {
                                cell: cell.clone(),
                                summary: s,
                                resumed: true,
                            })
                        }
                        Ok(None) => {
                            note(Note::Started(i, cell.name.clone()));
                            let mut on_epoch = |f: f64| note(Note::Epoch(i, f));
                            let r = match &pool {
                                Ok(p) => p.install(|| run_cell(cell, &dir, stop, &mut on_epoch)),
                                Err(_) => run_cell(cell, &dir, stop, &mut on_epoch),
                            };
                            match r {
                                Ok(s) => {
                                    note(Note::Finished(i, cell.name.clone(), Box::new(s.clone())));
                                    Ok(CellOutcome {
                                        cell: cell.clone(),
                                        summary: s,
                                        resumed: false,
                                    })
                                }
                                Err(e) => Err(ExperimentError::Cell {
                                    cell: cell.name.clone(),
                                    source: e,
                                }),
                            }
                        }
                    };
                    let failed = outcome.is_err();
                    if let Ok(mut r) = results.lock() {
                        r[i] = Some(outcome);
                    }
                    if failed {
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_default();
    let mut out = Vec::new();
    for r in results.into_iter().flatten() {
        out.push(r?);
    }
    Ok(out)
}
