//! `ridepool network …` subcommands.

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use ridepool_network::import::{DayProfile, LoadOptions};
use ridepool_network::snap::Snapper;
use ridepool_network::{
    export, import, oracle, stats, LatLon, NodeId, RoadNetwork, TravelTimeOracle, Warning,
};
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
        /// Also build this travel-time oracle (auto, matrix, cch, ch, dijkstra) and report its
        /// build time and memory.
        #[arg(long)]
        oracle: Option<oracle::Backend>,
        /// Print the statistics as JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The shortest travel time, length and node path between two nodes or two points.
    Route {
        #[command(flatten)]
        net: NetworkArgs,
        /// Start: a node id of the network, or `LAT,LON` (snapped to the nearest node).
        #[arg(long, allow_hyphen_values = true)]
        from: String,
        /// End: a node id, or `LAT,LON`.
        #[arg(long, allow_hyphen_values = true)]
        to: String,
        /// Snapping limit for `LAT,LON` ends, metres.
        #[arg(long, default_value_t = 250.0)]
        max_snap_m: f64,
        /// Print as JSON.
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
    /// Treat plausibility warnings (speeds, lengths, directedness, coordinates) as errors.
    #[arg(long)]
    pub strict: bool,
}

impl NetworkArgs {
    /// Loads and cleans the network, printing the cleaning report (unless `quiet`) and the
    /// plausibility warnings to stderr; with `--strict` a warning is an error.
    pub fn load(&self, quiet: bool) -> Result<(RoadNetwork, Vec<Warning>)> {
        let opts = LoadOptions {
            profile: self.profile,
            hour: self.hour,
        };
        let (net, report, warnings) = import::load_checked(&self.path, &opts)?;
        if self.strict && !warnings.is_empty() {
            // One error line, nothing else.
            anyhow::bail!(
                "{} plausibility warning(s) and --strict: {}",
                warnings.len(),
                warnings[0]
            );
        }
        if !quiet {
            eprintln!("{report}");
        }
        crate::print_warnings(&warnings);
        Ok((net, warnings))
    }
}

/// Runs a network subcommand.
pub fn run(cmd: NetworkCmd) -> Result<()> {
    match cmd {
        NetworkCmd::Info {
            net,
            matrix,
            oracle,
            json,
        } => info(&net, matrix, oracle, json),
        NetworkCmd::Route {
            net,
            from,
            to,
            max_snap_m,
            json,
        } => route(&net, &from, &to, max_snap_m, json),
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

fn info(
    args: &NetworkArgs,
    matrix: bool,
    backend: Option<oracle::Backend>,
    json: bool,
) -> Result<()> {
    let t0 = Instant::now();
    let (net, warnings) = args.load(json)?;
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
    let auto = oracle::resolve(
        net.num_nodes(),
        oracle::Backend::Auto,
        oracle::DEFAULT_MEMORY_BUDGET,
    )?;
    let mut built = None;
    if let Some(b) = backend {
        let t = Instant::now();
        let o = oracle::build_within(Arc::new(net.clone()), b, oracle::DEFAULT_MEMORY_BUDGET)?;
        built = Some((o.backend(), t.elapsed().as_secs_f64(), o.memory_bytes()));
    }
    if json {
        let mut v = serde_json::to_value(&s)?;
        v["oracle_auto"] = auto.to_string().into();
        if let Some((name, secs, bytes)) = built {
            v["oracle"] = name.into();
            v["oracle_build_s"] = secs.into();
            v["oracle_bytes"] = bytes.into();
        }
        v["load_s"] = load_s.into();
        v["warnings"] = warnings
            .iter()
            .map(|w| w.to_string())
            .collect::<Vec<_>>()
            .into();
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
        (
            "oracle `auto` picks",
            format!(
                "{auto} (table: {:.2} GB; budget {:.1} GB)",
                oracle::matrix_bytes(s.nodes) as f64 / 1e9,
                oracle::DEFAULT_MEMORY_BUDGET as f64 / 1e9
            ),
        ),
        (
            "plausibility warnings",
            if warnings.is_empty() {
                "none".to_string()
            } else {
                warnings.len().to_string()
            },
        ),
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
    if let Some((name, secs, bytes)) = built {
        println!(
            "{:<w$}  {name}: built in {secs:.3} s, {:.1} MB",
            "oracle",
            bytes as f64 / 1e6
        );
    }
    Ok(())
}

/// One end of `network route`: a node id or a snapped `LAT,LON`.
fn resolve_end(net: &RoadNetwork, spec: &str, flag: &str, max_snap_m: f64) -> Result<NodeId> {
    if let Some((a, b)) = spec.split_once(',') {
        let (lat, lon): (f64, f64) = match (a.trim().parse(), b.trim().parse()) {
            (Ok(lat), Ok(lon)) => (lat, lon),
            _ => anyhow::bail!("--{flag} `{spec}`: expected a node id or LAT,LON in degrees"),
        };
        let p = LatLon { lat, lon };
        anyhow::ensure!(
            p.is_valid(),
            "--{flag} `{spec}`: latitude must be in -90..90 and longitude in -180..180"
        );
        let snapper = Snapper::new(net, max_snap_m);
        return snapper.snap(p).map(|s| s.node).map_err(|_| {
            anyhow::anyhow!(
                "--{flag} `{spec}`: no node within {max_snap_m} m (give --max-snap-m, or check \
                 the order: LAT,LON)"
            )
        });
    }
    let id: i64 = spec
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("--{flag} `{spec}`: expected a node id or LAT,LON"))?;
    net.node_by_external(id).ok_or_else(|| {
        anyhow::anyhow!("--{flag}: node {id} is not in the network (after cleaning)")
    })
}

fn route(args: &NetworkArgs, from: &str, to: &str, max_snap_m: f64, json: bool) -> Result<()> {
    let (net, _) = args.load(true)?;
    let a = resolve_end(&net, from, "from", max_snap_m)?;
    let b = resolve_end(&net, to, "to", max_snap_m)?;
    let net = Arc::new(net);
    let o = oracle::DijkstraOracle::new(net.clone());
    let path = o.path(a, b);
    let time = o.tt(a, b);
    let length_m: f64 = path
        .windows(2)
        .filter_map(|w| net.edge_length_m(w[0], w[1]))
        .sum();
    let ids: Vec<i64> = path.iter().map(|&n| net.external_id(n)).collect();
    if json {
        let v = serde_json::json!({
            "from": net.external_id(a),
            "to": net.external_id(b),
            "time_s": time.as_secs_f64(),
            "length_m": length_m,
            "nodes": ids,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    let c = |n: NodeId| net.coord(n);
    println!(
        "from      node {} ({:.6}, {:.6})",
        net.external_id(a),
        c(a).lat,
        c(a).lon
    );
    println!(
        "to        node {} ({:.6}, {:.6})",
        net.external_id(b),
        c(b).lat,
        c(b).lon
    );
    println!(
        "time      {:.3} s ({:.1} min)",
        time.as_secs_f64(),
        time.as_secs_f64() / 60.0
    );
    println!(
        "length    {:.0} m{}",
        length_m,
        if net.has_lengths() {
            ""
        } else {
            " (great-circle estimates per edge)"
        }
    );
    println!("edges     {}", path.len().saturating_sub(1));
    println!(
        "nodes     {}",
        ids.iter().map(i64::to_string).collect::<Vec<_>>().join(" ")
    );
    Ok(())
}
