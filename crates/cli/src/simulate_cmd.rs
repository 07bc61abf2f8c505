//! `ridepool simulate`: one scenario, with a progress bar, a summary table and output files.

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ridepool_demand::TimeWindow;
use ridepool_dispatch::config::{Partition, Pruning, RebalancerKind};
use ridepool_sim::config::HistorySpec;
use ridepool_sim::{load, output, Method, Scenario, Summary};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Options of `simulate`; every flag overrides the scenario file's value.
#[derive(Args, Clone, Default)]
pub struct SimulateArgs {
    /// Scenario TOML file (absent keys: the embedded default scenario).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Network (as for `network info`).
    #[arg(long)]
    pub network: Option<String>,
    /// Trip file (nyc2016, TLC, or time_s,origin,destination).
    #[arg(long)]
    pub requests: Option<PathBuf>,
    /// Simulated window, HH:MM-HH:MM.
    #[arg(long)]
    pub window: Option<TimeWindow>,
    /// Fleet size.
    #[arg(long)]
    pub vehicles: Option<usize>,
    /// Seats per vehicle.
    #[arg(long)]
    pub capacity: Option<u8>,
    /// Ω, maximum wait in seconds.
    #[arg(long)]
    pub max_wait: Option<f64>,
    /// Δ, maximum total delay in seconds (wait included).
    #[arg(long)]
    pub max_delay: Option<f64>,
    /// Travel-time oracle: auto, matrix, cch, ch, dijkstra.
    #[arg(long)]
    pub oracle: Option<ridepool_network::oracle::Backend>,
    /// Memory budget of the oracle in GB (default 4): `auto` picks the table only below it,
    /// and an explicit `matrix` above it is an error.
    #[arg(long)]
    pub oracle_memory_gb: Option<f64>,
    /// Link times: daily (one time per link, the daily mean) or hourly (each leg with the
    /// times of the hour it starts in; PNAS networks with a day profile).
    #[arg(long)]
    pub link_times: Option<ridepool_sim::config::LinkTimes>,
    /// OSM networks with --link-times hourly: hourly factors per road class
    /// (`highway,f0,…,f23`).
    #[arg(long)]
    pub hourly_factors: Option<PathBuf>,
    /// PNAS networks: day profile of the link times (weekday, saturday, sunday).
    #[arg(long)]
    pub profile: Option<ridepool_network::import::DayProfile>,
    /// Epoch length in seconds.
    #[arg(long)]
    pub epoch: Option<f64>,
    /// Dispatch method: original (PNAS), speedup (the paper's speed-ups and one-to-one
    /// rebalancing), proactive (speedup + proactive rebalancing; needs --history).
    #[arg(long)]
    pub method: Option<Method>,
    /// Override the method's rebalancer: none, pnas, one-to-one, proactive.
    #[arg(long)]
    pub rebalancer: Option<RebalancerKind>,
    /// Override the feasibility cache: on or off.
    #[arg(long, value_parser = parse_on_off)]
    pub cache: Option<bool>,
    /// Override the route search's deadline checks: at-arrival (PNAS) or look-ahead (the
    /// paper's proactive constraint checks).
    #[arg(long)]
    pub pruning: Option<Pruning>,
    /// Override the RV partition: none, kmeans, round-robin.
    #[arg(long)]
    pub partition: Option<Partition>,
    /// History for proactive rebalancing: comma-separated trip files (one day each) or synth:N.
    #[arg(long)]
    pub history: Option<String>,
    /// Remove from the history every request that is also in this file.
    #[arg(long)]
    pub history_minus: Option<PathBuf>,
    /// Split history files into days by their date column.
    #[arg(long)]
    pub history_by_date: bool,
    /// Seed for fleet placement, synthetic demand and sampling.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Column names of a coordinate trip file in another layout:
    /// `time=COL,plon=COL,plat=COL,dlon=COL,dlat=COL[,date=COL][,id=COL]`.
    #[arg(long)]
    pub columns: Option<String>,
    /// Keep each request of the trip file with this probability.
    #[arg(long)]
    pub sample: Option<f64>,
    /// Turn the per-epoch auditor off.
    #[arg(long)]
    pub no_audit: bool,
    /// Write trajectories.csv.gz, plans.csv.gz and vehicles.csv (what `ridepool replay` shows): on or off.
    #[arg(long, value_parser = parse_on_off)]
    pub trajectories: Option<bool>,
    /// Treat plausibility warnings (network units and directedness, coordinates, trips that
    /// mostly fail to snap) as errors.
    #[arg(long)]
    pub strict: bool,
    /// Output directory (summary.json, requests.csv, epochs.csv, report.md, figures; with
    /// --trajectories on also trajectories.csv.gz, plans.csv.gz and vehicles.csv).
    #[arg(long, default_value = "out/simulate")]
    pub out: PathBuf,
    /// Drive a `ridepool serve --clock driven` service at this URL instead of dispatching in
    /// this process: vehicles and requests go over HTTP, epoch by epoch; writes the service's
    /// requests.csv (equal to an in-process run's) to --out.
    #[arg(long, requires = "via_tokens")]
    pub via: Option<String>,
    /// With --via: the service's tokens file (its first fleet, requests and read tokens are used).
    #[arg(long)]
    pub via_tokens: Option<PathBuf>,
}

impl SimulateArgs {
    /// The scenario: file (or default) with flags applied.
    pub fn scenario(&self) -> Result<Scenario> {
        let mut s = match &self.config {
            Some(p) => Scenario::from_file(p)?,
            None => Scenario::default(),
        };
        if let Some(v) = &self.network {
            s.network = v.clone();
        }
        if let Some(v) = &self.requests {
            s.requests = Some(v.clone());
        }
        if let Some(v) = &self.hourly_factors {
            s.hourly_factors = Some(v.clone());
        }
        if let Some(v) = self.window {
            s.window = v.to_string();
        }
        macro_rules! set {
            ($($f:ident => $g:ident),*) => { $( if let Some(v) = self.$f { s.$g = v; } )* };
        }
        set!(vehicles => vehicles, capacity => capacity, max_wait => max_wait_s, max_delay => max_delay_s,
             epoch => epoch_s, method => method, seed => seed, oracle => oracle,
             oracle_memory_gb => oracle_memory_gb, link_times => link_times,
             profile => network_profile);
        let t = &mut s.techniques;
        if self.rebalancer.is_some() {
            t.rebalancer = self.rebalancer;
        }
        if self.cache.is_some() {
            t.cache = self.cache;
        }
        if self.pruning.is_some() {
            t.pruning = self.pruning;
        }
        if self.partition.is_some() {
            t.partition = self.partition;
        }
        if let Some(h) = &self.history {
            let mut spec = HistorySpec::parse(h).map_err(anyhow::Error::msg)?;
            spec.minus = self.history_minus.clone();
            spec.split_by_date = self.history_by_date;
            s.history = Some(spec);
        } else if let Some(h) = s.history.as_mut() {
            if self.history_minus.is_some() {
                h.minus = self.history_minus.clone();
            }
            h.split_by_date |= self.history_by_date;
        }
        if self.sample.is_some() {
            s.sample = self.sample;
        }
        if let Some(c) = &self.columns {
            s.columns = Some(ridepool_demand::trips::ColumnMap::parse(c)?);
        }
        if self.no_audit {
            s.audit = false;
        }
        if let Some(t) = self.trajectories {
            s.trajectories = t;
        }
        if self.strict {
            s.strict = true;
        }
        s.validate()?;
        Ok(s)
    }
}

fn parse_on_off(s: &str) -> Result<bool, String> {
    match s {
        "on" | "true" | "yes" => Ok(true),
        "off" | "false" | "no" => Ok(false),
        _ => Err(format!("`{s}`: use on or off")),
    }
}

/// Runs `simulate`.
pub fn run(args: SimulateArgs, threads: usize) -> Result<()> {
    let mut s = args.scenario()?;
    s.threads = threads;
    let inputs = load_with_spinner(&s)?;
    print_header(&s, &inputs);
    if inputs.demand.report.total_dropped() > 0 {
        eprintln!("{}", inputs.demand.report);
    }
    crate::print_warnings(&inputs.warnings);
    if let (Some(url), Some(tokens)) = (&args.via, &args.via_tokens) {
        return crate::serve_cmd::drive(&s, &inputs, url, tokens, &args.out);
    }
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second Ctrl-C kills the process the usual way.
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    }
    let span = inputs.window.len().as_secs_f64();
    let bar = ProgressBar::new(span.ceil() as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} sim {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = inputs.window.start.as_secs_f64();
    let mut progress = |p: &ridepool_sim::Progress| {
        let t = p.time.as_secs_f64();
        bar.set_position(((t - start).max(0.0) as u64).min(span as u64));
        let s = t as u64;
        bar.set_message(format!(
            "{:02}:{:02}:{:02} | served {}/{} ({:.1} %) | epoch {:.3} s",
            s / 3600,
            (s % 3600) / 60,
            s % 60,
            p.served,
            p.total,
            100.0 * p.served as f64 / p.total.max(1) as f64,
            p.epoch_s
        ));
    };
    let res = ridepool_sim::simulate(&s, &inputs, &stop, &mut progress)?;
    bar.finish_and_clear();
    output::write(&args.out, &res).with_context(|| format!("writing {}", args.out.display()))?;
    if let Err(e) = ridepool_experiment::report::simulation_report(&args.out, &res) {
        eprintln!("report: {e}");
    }
    print_summary(&res.summary);
    for m in &res.audit_messages {
        eprintln!("audit: {m}");
    }
    println!("outputs in {}", args.out.display());
    if !res.summary.complete {
        anyhow::bail!(
            "interrupted: outputs are marked incomplete (summary.json: complete = false)"
        );
    }
    Ok(())
}

/// Loads the inputs behind a spinner that names the current stage; start-up that took more
/// than 2 s is reported with its stages' times.
fn load_with_spinner(s: &Scenario) -> Result<load::Loaded> {
    let spin = ProgressBar::new_spinner();
    spin.enable_steady_tick(std::time::Duration::from_millis(200));
    let mut stages: Vec<(String, std::time::Instant)> = Vec::new();
    let loaded = load::load_with(s, &mut |name| {
        spin.set_message(name.to_string());
        stages.push((name.to_string(), std::time::Instant::now()));
    });
    spin.finish_and_clear();
    let loaded = loaded?;
    if loaded.startup_s > 2.0 {
        stages.push((String::new(), std::time::Instant::now()));
        let parts: Vec<String> = stages
            .windows(2)
            .map(|w| format!("{}: {:.1} s", w[0].0, (w[1].1 - w[0].1).as_secs_f64()))
            .collect();
        eprintln!("start-up {:.1} s ({})", loaded.startup_s, parts.join("; "));
    }
    Ok(loaded)
}

/// The effective settings that matter, before the run starts.
fn print_header(s: &Scenario, inputs: &load::Loaded) {
    let t = s.techniques();
    let rows = [
        (
            "network",
            format!(
                "{} ({} nodes, {} edges)",
                s.network,
                inputs.net.num_nodes(),
                inputs.net.num_edges()
            ),
        ),
        (
            "oracle",
            format!(
                "{} (built in {:.2} s, {:.1} MB; scenario: {}; link times: {})",
                inputs.times.backend(),
                inputs.oracle_build_s,
                inputs.times.stats().bytes as f64 / 1e6,
                s.oracle,
                s.link_times
            ),
        ),
        (
            "demand",
            format!(
                "{}: {} requests",
                load::demand_source(s),
                inputs.demand.requests.len()
            ),
        ),
        (
            "window",
            format!("{} (epochs of {} s)", inputs.window, s.epoch_s),
        ),
        (
            "fleet",
            format!("{} vehicles x {} seats", s.vehicles, s.capacity),
        ),
        (
            "max wait / delay",
            format!("{} / {} s", s.max_wait_s, s.max_delay_s),
        ),
        (
            "method",
            format!(
                "{} (pruning {}, cache {}, partition {}, rebalancer {})",
                s.method,
                t.pruning,
                if t.cache { "on" } else { "off" },
                t.partition,
                t.rebalancer
            ),
        ),
        ("seed", s.seed.to_string()),
    ];
    for (k, v) in rows {
        eprintln!("{k:<17} {v}");
    }
}

/// Prints the summary as a two-column table.
pub fn print_summary(s: &Summary) {
    let rows = ridepool_experiment::report::summary_rows(s);
    let w = rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
    for (k, v) in rows {
        println!("{k:<w$}  {v}");
    }
}
