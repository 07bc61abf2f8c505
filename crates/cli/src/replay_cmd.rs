//! `ridepool replay`: one self-contained HTML replay of a run (or a PNG of one instant).

use anyhow::{Context, Result};
use clap::Args;
use ridepool_demand::window::parse_time_of_day;
use ridepool_network::Seconds;
use ridepool_replay::{figure, html, Run};
use std::path::PathBuf;
use std::time::Instant;

/// Options of `replay`.
#[derive(Args)]
pub struct ReplayArgs {
    /// A `simulate` output folder written with `--trajectories on`.
    pub run: PathBuf,
    /// Output file (default: RUN/replay.html, or RUN/replay-HHMMSS.png with --png).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// First time replayed, H:MM[:SS] (default: the window's start).
    #[arg(long, value_parser = time_of_day)]
    pub from: Option<Seconds>,
    /// Last time replayed, H:MM[:SS] (default: the run's last event).
    #[arg(long, value_parser = time_of_day)]
    pub to: Option<Seconds>,
    /// Write a PNG of the instant --at instead of the HTML page.
    #[arg(long, requires = "at")]
    pub png: bool,
    /// The instant of --png, H:MM[:SS].
    #[arg(long, value_parser = time_of_day, requires = "png")]
    pub at: Option<Seconds>,
    /// Width of the PNG in pixels.
    #[arg(long, default_value_t = 1600)]
    pub width: u32,
    /// The run's network, if its path in summary.json does not resolve from here.
    #[arg(long)]
    pub network: Option<String>,
}

fn time_of_day(s: &str) -> Result<Seconds, String> {
    parse_time_of_day(s).ok_or_else(|| format!("`{s}` is not a time of day H:MM[:SS]"))
}

/// Runs `replay`.
pub fn run(a: ReplayArgs) -> Result<()> {
    let t0 = Instant::now();
    let run = Run::read(&a.run, a.network.as_deref())?;
    if a.png {
        let at = a.at.context("--png needs --at")?;
        let (at, _) = ridepool_replay::range(&run, Some(at), Some(at))?;
        let out = a.out.unwrap_or_else(|| {
            a.run
                .join(format!("replay-{}.png", figure::clock(at).replace(':', "")))
        });
        figure::write_png(&run, at, a.width, &out)?;
        println!(
            "{} at {} in {:.1} s",
            out.display(),
            figure::clock(at),
            t0.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    if a.width != 1600 {
        anyhow::bail!("--width is for --png");
    }
    let (from, to) = ridepool_replay::range(&run, a.from, a.to)?;
    let (page, stats) = html::page(&run, from, to);
    let out = a.out.unwrap_or_else(|| a.run.join("replay.html"));
    std::fs::write(&out, page).with_context(|| format!("writing {}", out.display()))?;
    let mb = |b: usize| b as f64 / 1e6;
    println!(
        "{}: {}-{}, {} vehicles, {} legs; data {:.1} MB ({:.1} MB compressed), page {:.1} MB; {:.1} s",
        out.display(),
        figure::clock(from),
        figure::clock(to),
        run.traj.start.len(),
        stats.legs,
        mb(stats.data_bytes),
        mb(stats.gzip_bytes),
        mb(stats.page_bytes),
        t0.elapsed().as_secs_f64()
    );
    println!("open it in a browser (works offline, from file://)");
    if stats.page_bytes > 150_000_000 {
        println!(
            "note: a page this large takes long to open; --from/--to replays a part of the run"
        );
    }
    Ok(())
}
