//! `ridepool`: command-line entry point. Parses arguments and calls the library crates;
//! no algorithm lives here.

mod demand_cmd;
mod experiment_cmd;
mod network_cmd;
mod replay_cmd;
mod serve_cmd;
mod simulate_cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// mimalloc instead of the system allocator: the dispatch allocates many small short-lived
/// vectors per epoch (candidate trips, routes), and glibc's malloc/free were about a tenth of
/// the samples in a profile of the full day's peak (docs/results.md, "A full NYC day").
/// The crate's `override` feature (Cargo.toml) makes it `malloc` and `free` for the C++ of
/// HiGHS too, whose LP runs allocate and zero buffers of the model's size each time.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// mimalloc's `mi_option_purge_delay`: its index in the option enum of `mimalloc.h` in the
/// v3 sources that libmimalloc-sys 0.1.49 (Cargo.lock) builds, which names no constant for
/// it (`options.c` there lists the options in the same order, with their defaults). The test
/// below checks it holds that option's default.
const PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

/// Tells mimalloc to keep the memory it frees instead of returning it to the system a second
/// later (its default). The epochs allocate and free the same large buffers again and again
/// (HiGHS's per-run vectors among them), and each return meant the kernel faulting and
/// zeroing fresh pages (huge ones) for the next epoch: about 4 % of a profile of the full
/// day's evening peak (`clear_page_erms`, the page faults). Paired whole runs of its
/// 17:30–18:00 (six pairs, medians): 0.958 of the wall time, system time 0.43 → 0.30 s, peak
/// RSS 291 → 311 MB (0.965 with `MIMALLOC_PURGE_DELAY=-1` set outside instead).
fn keep_freed_memory() {
    // SAFETY: sets one integer option of the allocator, which mimalloc allows at any time;
    // called first in `main`, before any other thread exists.
    #[allow(unsafe_code)]
    unsafe {
        libmimalloc_sys::mi_option_set(PURGE_DELAY, -1)
    }
}

/// Ride-pooling dispatch (RTV with exact speed-ups and proactive rebalancing) and city-scale
/// simulation.
#[derive(Parser)]
#[command(name = "ridepool", version)]
struct Cli {
    /// Worker threads for parallel phases (0 = one per core).
    #[arg(long, global = true, default_value_t = 0)]
    threads: usize,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect, import and convert road networks.
    #[command(subcommand)]
    Network(network_cmd::NetworkCmd),
    /// Read, inspect and synthesize ride requests.
    #[command(subcommand)]
    Demand(demand_cmd::DemandCmd),
    /// Simulate a fleet over a window (no arguments: the embedded default scenario).
    Simulate(Box<simulate_cmd::SimulateArgs>),
    /// Run a grid of scenarios and write combined results, tables and figures.
    Experiment(experiment_cmd::ExperimentArgs),
    /// Rebuild the tables and figures of a finished experiment.
    Report(experiment_cmd::ReportArgs),
    /// See a run: an offline HTML replay on the network (or a PNG of one instant); needs a
    /// run made with --trajectories on.
    Replay(replay_cmd::ReplayArgs),
    /// Live dispatch: the dispatcher as an authenticated HTTP service with a durable event
    /// log (wall-clock epochs, or a driven clock for tests and co-simulation).
    Serve(Box<serve_cmd::ServeArgs>),
    /// Re-run a service's event log offline through the same dispatcher and the auditor,
    /// writing the outputs of a simulation.
    ServeReplay(serve_cmd::ServeReplayArgs),
}

/// Prints each plausibility warning as one `warning:` line.
pub(crate) fn print_warnings<W: std::fmt::Display>(warnings: &[W]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

fn main() -> ExitCode {
    keep_freed_memory();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                let _ = e.print();
                return ExitCode::from(2);
            }
            // One line, like every other error.
            // (clap's first paragraph, e.g. "required arguments were not provided: --png").
            let text = e.to_string();
            let first: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            let first = if first.is_empty() {
                "invalid arguments".to_string()
            } else {
                first.join(" ")
            };
            eprintln!("error: {}", first.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
    };
    if cli.threads > 0 {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(cli.threads)
            .build_global()
        {
            eprintln!("error: cannot start {} threads: {e}", cli.threads);
            return ExitCode::from(2);
        }
    }
    let result = match cli.command {
        Command::Network(cmd) => network_cmd::run(cmd),
        Command::Demand(cmd) => demand_cmd::run(cmd),
        Command::Simulate(args) => simulate_cmd::run(*args, cli.threads),
        Command::Experiment(args) => experiment_cmd::run(args, cli.threads),
        Command::Report(args) => experiment_cmd::report(args),
        Command::Replay(args) => replay_cmd::run(args),
        Command::Serve(args) => serve_cmd::run(*args, cli.threads),
        Command::ServeReplay(args) => serve_cmd::replay(args, cli.threads),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line: the chain of causes joined (a cause its parent already quotes is
            // left out).
            let mut msg: Vec<String> = Vec::new();
            for c in e.chain() {
                let text = c.to_string();
                if !msg.last().is_some_and(|m| m.contains(&text)) {
                    msg.push(text);
                }
            }
            eprintln!("error: {}", msg.join(": "));
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    /// [`super::PURGE_DELAY`] is the purge delay: it holds that option's default, 1,000 ms
    /// (no other option before the guarded-allocation ones defaults to 1,000), unless the
    /// environment set it.
    #[test]
    fn the_purge_delay_option_is_the_one_set() {
        if std::env::var_os("MIMALLOC_PURGE_DELAY").is_some() {
            return;
        }
        #[allow(unsafe_code)]
        // SAFETY: reads one integer option of the allocator.
        let v = unsafe { libmimalloc_sys::mi_option_get(super::PURGE_DELAY) };
        assert_eq!(v, 1000);
    }
}
