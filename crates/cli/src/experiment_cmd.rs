//! `ridepool experiment` (a grid of scenarios) and `ridepool report` (figures and tables from
//! finished outputs).

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use ridepool_experiment::{grid, reference, report, runner, Note, RunOptions};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Options of `experiment`.
#[derive(Args, Clone)]
pub struct ExperimentArgs {
    /// Grid file: `[base]` (scenario keys) and `[grid]` (keys with lists of values).
    #[arg(long)]
    pub grid: PathBuf,
    /// Output directory (cells/<name>/, results.csv, results.md, figures).
    #[arg(long)]
    pub out: PathBuf,
    /// Cells run at the same time (threads are shared among them).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Skip cells whose complete summary.json exists (refused if the cell ran another scenario).
    #[arg(long)]
    pub resume: bool,
    /// Reference table to compare against (e.g. ../shared/data/reference/liu_samaranayake_table1.csv).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Only list the cells.
    #[arg(long)]
    pub dry_run: bool,
}

/// Options of `report`.
#[derive(Args, Clone)]
pub struct ReportArgs {
    /// An experiment output directory (with cells/) or a simulation output directory.
    pub dir: PathBuf,
    /// Grid file the experiment ran (needed for an experiment directory).
    #[arg(long)]
    pub grid: Option<PathBuf>,
    /// Reference table to compare against.
    #[arg(long)]
    pub reference: Option<PathBuf>,
}

fn install_ctrlc() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let _ = ctrlc::set_handler(move || {
        if s.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    stop
}

/// Runs `experiment`.
pub fn run(args: ExperimentArgs, threads: usize) -> Result<()> {
    let cells = grid::read(&args.grid)?;
    let refs = match &args.reference {
        Some(p) => Some(reference::read(p).map_err(anyhow::Error::msg)?),
        None => None,
    };
    if args.dry_run {
        for c in &cells {
            println!("{}", c.name);
        }
        println!("{} cells", cells.len());
        return Ok(());
    }
    let stop = install_ctrlc();
    let multi = MultiProgress::new();
    let overall = multi.add(ProgressBar::new(cells.len() as u64));
    overall.set_style(
        ProgressStyle::with_template("cells {bar:30} {pos}/{len} [{elapsed_precise}] {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let bars: Mutex<HashMap<usize, ProgressBar>> = Mutex::new(HashMap::new());
    let style = ProgressStyle::with_template("  {bar:30} {percent:>3}% {msg}")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    let note = |n: Note| match n {
        Note::Started(i, name) => {
            let b = multi.add(ProgressBar::new(1000));
            b.set_style(style.clone());
            b.set_message(name);
            if let Ok(mut m) = bars.lock() {
                m.insert(i, b);
            }
        }
        Note::Epoch(i, f) => {
            if let Some(b) = bars.lock().ok().and_then(|m| m.get(&i).cloned()) {
                b.set_position((f * 1000.0) as u64);
            }
        }
        Note::Finished(i, name, s) => {
            if let Some(b) = bars.lock().ok().and_then(|mut m| m.remove(&i)) {
                b.finish_and_clear();
            }
            overall.inc(1);
            overall.set_message(format!(
                "last: {name}: service {:.3}, epoch {} s",
                s.service_rate,
                ridepool_experiment::report::opt(s.mean_epoch_s, 3)
            ));
        }
        Note::Skipped(_, _) => overall.inc(1),
    };
    let opts = RunOptions {
        out: args.out.clone(),
        jobs: args.jobs,
        resume: args.resume,
        threads,
    };
    let outcomes = runner::run(&cells, &opts, &stop, &note)?;
    overall.finish_and_clear();
    report::grid_report(&args.out, &outcomes, refs.as_deref()).map_err(anyhow::Error::msg)?;
    println!(
        "{} of {} cells done ({} resumed); results in {}",
        outcomes.len(),
        cells.len(),
        outcomes.iter().filter(|o| o.resumed).count(),
        args.out.join("results.md").display()
    );
    if outcomes.len() < cells.len() {
        anyhow::bail!(
            "interrupted: {} cells not run (rerun with --resume)",
            cells.len() - outcomes.len()
        );
    }
    Ok(())
}

/// Runs `report`.
pub fn report(args: ReportArgs) -> Result<()> {
    let refs = match &args.reference {
        Some(p) => Some(reference::read(p).map_err(anyhow::Error::msg)?),
        None => None,
    };
    if args.dir.join("cells").is_dir() {
        let g = args
            .grid
            .as_ref()
            .context("an experiment directory needs --grid GRID.toml")?;
        let cells = grid::read(g)?;
        let mut outcomes = Vec::new();
        for c in cells {
            let p = runner::cell_dir(&args.dir, &c).join("summary.json");
            if let Ok(bytes) = std::fs::read(&p) {
                let summary =
                    serde_json::from_slice(&bytes).with_context(|| p.display().to_string())?;
                outcomes.push(ridepool_experiment::CellOutcome {
                    cell: c,
                    summary,
                    resumed: true,
                });
            }
        }
        report::grid_report(&args.dir, &outcomes, refs.as_deref()).map_err(anyhow::Error::msg)?;
        println!(
            "{} cells; wrote {}",
            outcomes.len(),
            args.dir.join("results.md").display()
        );
    } else if args.dir.join("summary.json").is_file() {
        report::rebuild_simulation_report(&args.dir).map_err(anyhow::Error::msg)?;
        println!("wrote {}", args.dir.join("report.md").display());
    } else {
        anyhow::bail!(
            "{}: neither an experiment directory (cells/) nor a simulation output (summary.json)",
            args.dir.display()
        );
    }
    Ok(())
}
