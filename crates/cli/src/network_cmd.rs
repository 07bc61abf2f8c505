//! `ridepool network …` subcommands.

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use ridepool_network::import::{DayProfile, LoadOptions};
use ridepool_network::{export, import, oracle, stats, RoadNetwork};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// Network subcommands.
#[derive(Subcommand)]
pub enum NetworkCmd {
    /// Print nodes, edges, components, bounding box and travel-time statistics.
    Info {
        #[command(flatten)]
        net: NetworkArgs,
        /// Also build the all-pairs travel-time table and report how long it took.
        #[arg(long)]
        matrix: bool,
        /// Print the statistics as JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Import an OpenStreetMap .osm.pbf extract and write it as a generic CSV directory.
    ImportOsm {
        /// Input .osm.pbf file.
        input: PathBuf,
        /// Output directory (nodes.csv, edges.csv).
        #[arg(long)]
        out: PathBuf,
    },
}

/// How to find and read a network.
#[derive(Args, Clone)]
pub struct NetworkArgs {
    /// Network: a PNAS directory (points.csv, edges.csv, week.csv), a CSV directory (nodes.csv,
    /// edges.csv), an .osm.pbf file, or `grid[:RxC][,block=M,speed=MPS,oneway=alternating|two-way,
    /// jitter=F,seed=S]` for a synthetic city.
    pub path: String,
    /// PNAS format: use the times of this hour (0-23) instead of the daily mean.
    #[arg(long, value_parser = clap::value_parser!(u8).range(0..=23))]
    pub hour: Option<u8>,
    /// PNAS format: day profile (weekday, saturday, sunday).
    #[arg(long, default_value = "weekday")]
    pub profile: DayProfile,
}

impl NetworkArgs {
    /// Loads and cleans the network, printing the cleaning report to stderr.
    pub fn load(&self, quiet: bool) -> Result<RoadNetwork> {
        let opts = LoadOptions {
            profile: self.profile,
            hour: self.hour,
        };
        let (net, report) = import::load(&self.path, &opts)?;
        if !quiet {
            eprintln!("{report}");
        }
        Ok(net)
    }
}

/// Runs a network subcommand.
pub fn run(cmd: NetworkCmd) -> Result<()> {
    match cmd {
        NetworkCmd::Info { net, matrix, json } => info(&net, matrix, json),
        NetworkCmd::ImportOsm { input, out } => {
            let spec = input.to_string_lossy().into_owned();
            let source = import::detect(&spec)?;
            anyhow::ensure!(
                matches!(source, import::Source::OsmPbf(_)),
                "{spec}: not an .osm.pbf file"
            );
            let raw = import::read_raw(&source, &LoadOptions::default())?;
            let (net, report) = ridepool_network::clean::build(raw, &spec)?;
            eprintln!("{report}");
            export::write_csv_dir(&net, &out)
                .with_context(|| format!("writing {}", out.display()))?;
            println!(
                "wrote {} nodes, {} edges to {}",
                net.num_nodes(),
                net.num_edges(),
                out.display()
            );
            Ok(())
        }
    }
}

fn info(args: &NetworkArgs, matrix: bool, json: bool) -> Result<()> {
    let t0 = Instant::now();
    let net = args.load(json)?;
    let load_s = t0.elapsed().as_secs_f64();
    let s = stats::stats(&net);
    let mut matrix_s = None;
    if matrix {
        let net = Arc::new(net.clone());
        let t = Instant::now();
        let m = oracle::MatrixOracle::build(net);
        matrix_s = Some(t.elapsed().as_secs_f64());
        drop(m);
    }
    if json {
        let mut v = serde_json::to_value(&s)?;
        v["load_s"] = load_s.into();
        if let Some(m) = matrix_s {
            v["matrix_build_s"] = m.into();
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    let rows: Vec<(&str, String)> = vec![
        ("network", net.name().to_string()),
        ("nodes", s.nodes.to_string()),
        ("edges", s.edges.to_string()),
        ("strongly connected components", s.components.to_string()),
        (
            "bbox south-west (lat, lon)",
            format!("{:.6}, {:.6}", s.bbox_min.lat, s.bbox_min.lon),
        ),
        (
            "bbox north-east (lat, lon)",
            format!("{:.6}, {:.6}", s.bbox_max.lat, s.bbox_max.lon),
        ),
        (
            "edge time min / median / max (s)",
            format!(
                "{} / {} / {}",
                s.edge_time_min, s.edge_time_median, s.edge_time_max
            ),
        ),
        (
            "median edge speed (m/s)",
            format!(
                "{:.2}{}",
                s.median_speed_mps,
                if s.lengths_from_input {
                    ""
                } else {
                    " (lengths: great-circle estimates)"
                }
            ),
        ),
        ("load time (s)", format!("{load_s:.3}")),
    ];
    let w = rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
    for (k, v) in rows {
        println!("{k:<w$}  {v}");
    }
    if let Some(m) = matrix_s {
        println!(
            "{:<w$}  {m:.3} ({} threads)",
            "all-pairs table build (s)",
            rayon::current_num_threads()
        );
    }
    Ok(())
}
