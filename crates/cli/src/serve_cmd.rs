//! `ridepool serve`: the dispatcher as a live HTTP service (see the `ridepool-serve` crate),
//! and `ridepool simulate --via URL`, the simulator driving such a service epoch by epoch.

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use ridepool_network::Seconds;
use ridepool_serve::api::{self, ClockMode, Limits};
use ridepool_serve::core::Setup;
use ridepool_serve::tokens::Tokens;
use ridepool_sim::{load, Scenario};
use std::path::{Path, PathBuf};

/// How the service's epochs are timed.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Clock {
    /// An epoch every `epoch_s` seconds of real time (service time = UTC time of day at start).
    Wall,
    /// Epochs run when a client advances the clock (`POST /v1/clock`): tests, co-simulation.
    Driven,
}

/// Options of `serve`.
#[derive(Args, Debug)]
pub struct ServeArgs {
    /// Road network (as for `simulate`; overrides the scenario's).
    #[arg(long)]
    pub network: Option<String>,
    /// Scenario file: method, Ω/Δ, epoch length, techniques, history, tuning (its demand and
    /// window are not used).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Address to listen on (loopback unless told otherwise; port 0 picks a free port).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub listen: String,
    /// Data directory: the event log (`events.log`); restarting on it restores the state.
    #[arg(long)]
    pub data: PathBuf,
    /// Tokens file: one `ROLE TOKEN` per line (roles fleet, requests, read; `#` comments).
    #[arg(long)]
    pub tokens: PathBuf,
    /// Clock: wall or driven.
    #[arg(long, value_enum, default_value = "wall")]
    pub clock: Clock,
    /// Driven clock: the first epoch's time (default: the scenario window's start).
    #[arg(long)]
    pub start: Option<String>,
    /// Largest capacity a vehicle may declare (default: the scenario's capacity).
    #[arg(long)]
    pub max_capacity: Option<u8>,
    /// Largest request body, bytes.
    #[arg(long, default_value_t = 16 * 1024)]
    pub max_body: usize,
    /// Calls per second allowed per token (bursts of twice that).
    #[arg(long, default_value_t = 500.0)]
    pub rate: f64,
}

fn scenario(config: Option<&Path>, network: Option<&String>) -> Result<Scenario> {
    let mut s = match config {
        Some(p) => Scenario::from_file(p)?,
        None => Scenario::default(),
    };
    if let Some(n) = network {
        s.network = n.clone();
    }
    s.validate()?;
    Ok(s)
}

/// The service's own messages (a torn log record cut, a failed epoch) go to standard error
/// through `tracing`; `RIDEPOOL_LOG` filters them (default `info`, e.g. `ridepool_serve=debug`).
fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_env("RIDEPOOL_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    // A second call (never made) would find a subscriber set and change nothing.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
}

/// Runs `serve` until Ctrl-C.
pub fn run(args: ServeArgs, threads: usize) -> Result<()> {
    init_logging();
    let mut s = scenario(args.config.as_deref(), args.network.as_ref())?;
    s.threads = threads;
    let tokens = Tokens::read(&args.tokens)?;
    if !(args.rate.is_finite() && args.rate > 0.0) {
        bail!("--rate: must be positive");
    }
    for (key, on) in [
        (
            "dispatch.solver.time_limit_s",
            s.dispatch.solver.time_limit_s > 0.0,
        ),
        ("dispatch.rtv_budget_ms", s.dispatch.rtv_budget_ms > 0),
    ] {
        if on {
            eprintln!(
                "warning: {key} is a wall-clock budget: where it binds, a restart and serve-replay will not reproduce the assignments (use solver.node_limit and the candidate caps for budgets that do)"
            );
        }
    }
    eprintln!("loading {} ...", s.network);
    let loaded = load::load(&s)?;
    crate::print_warnings(&loaded.warnings);
    let window_start = loaded.window.start;
    let setup: &'static Setup = Box::leak(Box::new(Setup::build(
        &s,
        loaded,
        args.max_capacity.unwrap_or(s.capacity),
    )?));
    let (mode, start) = match args.clock {
        Clock::Driven => {
            let start = match &args.start {
                Some(t) => ridepool_demand::window::parse_time_of_day(t)
                    .with_context(|| format!("--start: `{t}` is not H:MM[:SS]"))?,
                None => window_start,
            };
            (ClockMode::Driven, start)
        }
        Clock::Wall => {
            if args.start.is_some() {
                bail!("--start is for --clock driven (the wall clock starts now)");
            }
            let unix = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs() as i64);
            (ClockMode::Wall, Seconds::new(unix % 86_400))
        }
    };
    let limits = Limits {
        body_bytes: args.max_body,
        rate_per_s: args.rate,
        burst: 2.0 * args.rate,
    };
    let app = api::open(setup, &args.data, tokens, limits, mode, start)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(&args.listen)
            .await
            .with_context(|| format!("--listen {}", args.listen))?;
        let addr = listener.local_addr()?;
        if !addr.ip().is_loopback() {
            eprintln!("warning: listening on {addr}, reachable beyond this machine");
        }
        println!("ridepool serve: listening on http://{addr}");
        use std::io::Write as _;
        let _ = std::io::stdout().flush();
        api::serve(app, listener, async {
            let _ = tokio::signal::ctrl_c().await;
        })
        .await?;
        Ok(())
    })
}

/// The first token of each role in a tokens file (plain text: the client side).
/// A JSON call; a 4xx/5xx answer becomes an error with the service's message.
fn call(
    method: &str,
    url: &str,
    token: &str,
    body: Option<serde_json::Value>,
) -> Result<serde_json::Value> {
    let req = ureq::request(method, url).set("Authorization", &format!("Bearer {token}"));
    let resp = match body {
        Some(b) => req.send_json(b),
        None => req.call(),
    };
    match resp {
        Ok(r) => Ok(r.into_json()?),
        Err(ureq::Error::Status(code, r)) => {
            let text = r.into_string().unwrap_or_default();
            bail!("{method} {url}: HTTP {code}: {text}")
        }
        Err(e) => bail!("{method} {url}: {e}"),
    }
}

/// `simulate --via`: the scenario's fleet and requests sent to a driven service, the clock
/// advanced epoch by epoch exactly as the in-process loop steps, and the service's
/// `requests.csv` written to `out`.
pub fn drive(
    s: &Scenario,
    inputs: &load::Loaded,
    url: &str,
    tokens: &Path,
    out: &Path,
) -> Result<()> {
    let ridepool_serve::tokens::ClientTokens {
        fleet,
        requests,
        read,
    } = ridepool_serve::tokens::ClientTokens::read(tokens)?;
    let base = url.trim_end_matches('/');
    let health = call("GET", &format!("{base}/v1/health"), &read, None)?;
    if health["clock"] != "driven" {
        bail!("{base}: the service's clock is not driven (start it with --clock driven)");
    }
    let start = inputs.window.start.as_secs_f64();
    if health["next_epoch_s"].as_f64() != Some(start) || health["epochs"].as_u64() != Some(0) {
        bail!(
            "{base}: the service is at epoch {} (next at {} s); --via needs a fresh service whose first epoch is the window's start ({start} s): --start and a new --data",
            health["epochs"], health["next_epoch_s"]
        );
    }
    let net = &inputs.net;
    for (i, &n) in inputs.fleet.iter().enumerate() {
        call(
            "PUT",
            &format!("{base}/v1/vehicles/{i}"),
            &fleet,
            Some(
                serde_json::json!({"position": {"node": net.external_id(n)}, "capacity": s.capacity}),
            ),
        )?;
    }
    let reqs = &inputs.demand.requests;
    let bar = indicatif::ProgressBar::new(reqs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} via {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let epoch = Seconds::from_secs_f64(s.epoch_s);
    let mut t = inputs.window.start;
    let mut next = 0;
    let end = inputs.window.end;
    loop {
        while next < reqs.len() && reqs[next].time <= t {
            let r = &reqs[next];
            let answer = call(
                "POST",
                &format!("{base}/v1/requests"),
                &requests,
                Some(serde_json::json!({
                    "origin": {"node": net.external_id(r.origin)},
                    "destination": {"node": net.external_id(r.destination)},
                    "time": r.time.as_secs_f64(),
                    "external_id": r.source_id,
                    "seats": r.seats,
                })),
            )?;
            if answer["id"].as_u64() != Some(u64::from(r.id.0)) {
                bail!(
                    "the service numbered request {} as {}",
                    r.id.0,
                    answer["id"]
                );
            }
            next += 1;
        }
        let advanced = call(
            "POST",
            &format!("{base}/v1/clock"),
            &fleet,
            Some(serde_json::json!({"to": t.as_secs_f64()})),
        )?;
        let open = advanced["last_epoch"]["open"].as_u64().unwrap_or(0);
        bar.set_position(next as u64);
        bar.set_message(format!("{:.0} s, {open} open", t.as_secs_f64()));
        t += epoch;
        if next == reqs.len() && t >= end && open == 0 {
            break;
        }
        if t > end + Seconds::new(2 * 86_400) {
            bail!("the service still has open requests two days after the window");
        }
    }
    bar.finish_and_clear();
    let csv = ureq::get(&format!("{base}/v1/export/requests.csv"))
        .set("Authorization", &format!("Bearer {read}"))
        .call()
        .map_err(|e| anyhow::anyhow!("GET requests.csv: {e}"))?
        .into_string()?;
    std::fs::create_dir_all(out)?;
    let path = out.join("requests.csv");
    std::fs::write(&path, csv).with_context(|| format!("writing {}", path.display()))?;
    println!(
        "{} requests sent to {base} over {} epochs; the service's requests.csv is in {}",
        reqs.len(),
        ((t - inputs.window.start).millis() / epoch.millis().max(1)),
        path.display()
    );
    Ok(())
}

/// Options of `serve-replay`.
#[derive(Args, Debug)]
pub struct ServeReplayArgs {
    /// The service's data directory (its events.log is read, never changed).
    pub data: PathBuf,
    /// The network the service ran on (overrides the scenario's).
    #[arg(long)]
    pub network: Option<String>,
    /// The scenario file the service ran with.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The service's --max-capacity, if it was given.
    #[arg(long)]
    pub max_capacity: Option<u8>,
    /// Output directory (requests.csv, epochs.csv, summary.json, report.md as `simulate`).
    #[arg(long, default_value = "out/serve-replay")]
    pub out: PathBuf,
}

/// Runs `serve-replay`: the log re-dispatched offline through the same dispatcher and the
/// auditor, written like a simulation.
pub fn replay(args: ServeReplayArgs, threads: usize) -> Result<()> {
    let mut s = scenario(args.config.as_deref(), args.network.as_ref())?;
    s.threads = threads;
    let loaded = load::load(&s)?;
    let setup: &'static Setup = Box::leak(Box::new(Setup::build(
        &s,
        loaded,
        args.max_capacity.unwrap_or(s.capacity),
    )?));
    let (mut res, torn, records) = ridepool_serve::replay::offline(setup, &args.data)?;
    if let Some(t) = torn {
        eprintln!(
            "warning: {}: a torn last record ({} bytes at offset {}: {}) was not replayed",
            args.data.join("events.log").display(),
            t.bytes,
            t.offset,
            t.why
        );
    }
    ridepool_sim::fill_summary(&s, &setup.loaded, &mut res);
    ridepool_sim::output::write(&args.out, &res)
        .with_context(|| format!("writing {}", args.out.display()))?;
    if let Err(e) = ridepool_experiment::report::simulation_report(&args.out, &res) {
        eprintln!("report: {e}");
    }
    crate::simulate_cmd::print_summary(&res.summary);
    for m in &res.audit_messages {
        eprintln!("audit: {m}");
    }
    println!(
        "{records} log records replayed; outputs in {}",
        args.out.display()
    );
    Ok(())
}
