//! `ridepool demand …` subcommands.

use crate::network_cmd::NetworkArgs;
use anyhow::Result;
use clap::{Args, Subcommand};
use ridepool_demand::gravity::GravitySpec;
use ridepool_demand::synth::{parse_weekday, synthesize, OdTable, SynthOptions};
use ridepool_demand::trips::{read_trips, ColumnMap, ImportOptions, TripFormat};
use ridepool_demand::zones::ZoneMap;
use ridepool_demand::{write, Demand, TimeWindow};
use ridepool_network::oracle::{self, Backend};
use ridepool_network::snap::Snapper;
use ridepool_network::{RoadNetwork, Seconds};
use std::path::PathBuf;
use std::sync::Arc;

/// Demand subcommands.
#[derive(Subcommand)]
pub enum DemandCmd {
    /// Read a trip file onto a network: rows read, requests kept, dropped by reason, per-hour
    /// histogram and mean direct travel time.
    Info {
        /// Trip file (nyc2016, TLC, `time_s,origin,destination`, or any CSV with --columns).
        file: PathBuf,
        /// Network (same forms as `network info`).
        #[arg(long)]
        network: String,
        #[command(flatten)]
        import: ImportArgs,
    },
    /// Synthesize a day of requests and write it as `time_s,origin,destination`: from NYC-style
    /// 15-minute OD counts (`--zones` + `--od` with a `dow` column), or for any city from a
    /// gravity model over weighted points (`--points`) or zones (`--zones`), optionally with an
    /// OD matrix `origin,destination,count` (`--od`) instead of the gravity masses.
    Synthesize {
        /// Zone polygons (GeoJSON FeatureCollection with property `zone_id`).
        #[arg(long, conflicts_with = "points")]
        zones: Option<PathBuf>,
        /// Weighted points `id,lat,lon,weight` (population, jobs, …): gravity model.
        #[arg(long)]
        points: Option<PathBuf>,
        /// OD counts: `dow,t_15min,puzone,dozone,n_trips` (NYC style), or an OD matrix
        /// `origin,destination,count` (daily counts, spread by the profile).
        #[arg(long)]
        od: Option<PathBuf>,
        /// Gravity model with zone polygons: the numeric property holding each zone's weight
        /// (default: the number of network nodes in the zone).
        #[arg(long)]
        weight_property: Option<String>,
        /// Gravity model: deterrence β per minute of travel time.
        #[arg(long, default_value_t = 0.1)]
        beta: f64,
        /// Gravity model: hourly profile CSV `hour,share` (default: a typical weekday).
        #[arg(long)]
        profile: Option<PathBuf>,
        /// Network (same forms as `network info`).
        #[arg(long)]
        network: String,
        /// Weekday: mon, tue, wed, thu, fri.
        #[arg(long, default_value = "mon")]
        weekday: String,
        /// Window of the day, HH:MM-HH:MM.
        #[arg(long, default_value = "00:00-24:00")]
        window: TimeWindow,
        /// Expected number of requests in the window (sets the scale).
        #[arg(long)]
        total: Option<f64>,
        /// Multiplier on the counts (default 1/50: the source sums ~50 days per weekday).
        #[arg(long, conflicts_with = "total")]
        scale: Option<f64>,
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Options shared by every command that reads a trip file.
#[derive(Args, Clone)]
pub struct ImportArgs {
    /// Keep only requests in this window, HH:MM-HH:MM.
    #[arg(long)]
    pub window: Option<TimeWindow>,
    /// Keep each request with this probability (deterministic given --seed).
    #[arg(long)]
    pub sample: Option<f64>,
    /// Seed for --sample.
    #[arg(long, default_value_t = 0)]
    pub sample_seed: u64,
    /// Maximum snapping distance, metres; farther points are dropped and counted.
    #[arg(long, default_value_t = 250.0)]
    pub max_snap: f64,
    /// Force the layout: nyc2016, tlc, nodes (default: detect from the header).
    #[arg(long, value_parser = ["nyc2016", "tlc", "nodes"])]
    pub format: Option<String>,
    /// Column mapping for other layouts: time=COL,plon=COL,plat=COL,dlon=COL,dlat=COL[,date=COL][,id=COL].
    #[arg(long, conflicts_with = "format")]
    pub columns: Option<String>,
}

impl ImportArgs {
    /// The library options.
    pub fn options(&self) -> Result<ImportOptions> {
        let format = match (&self.format, &self.columns) {
            (_, Some(c)) => Some(TripFormat::Mapped(ColumnMap::parse(c)?)),
            (Some(f), None) => Some(match f.as_str() {
                "nyc2016" => TripFormat::Nyc2016,
                "tlc" => TripFormat::Tlc,
                _ => TripFormat::Nodes,
            }),
            (None, None) => None,
        };
        anyhow::ensure!(
            self.max_snap > 0.0 && self.max_snap.is_finite(),
            "--max-snap: {} must be positive",
            self.max_snap
        );
        Ok(ImportOptions {
            format,
            window: self.window,
            sample: self.sample,
            seed: self.sample_seed,
            max_snap_m: self.max_snap,
        })
    }
}

fn load_network(spec: &str) -> Result<RoadNetwork> {
    NetworkArgs {
        path: spec.to_string(),
        hour: None,
        profile: Default::default(),
        strict: false,
    }
    .load(true)
    .map(|(net, _)| net)
}

/// Runs a demand subcommand.
pub fn run(cmd: DemandCmd) -> Result<()> {
    match cmd {
        DemandCmd::Info {
            file,
            network,
            import,
        } => {
            let opts = import.options()?;
            let net = load_network(&network)?;
            let snapper = Snapper::new(&net, opts.max_snap_m);
            let demand = read_trips(&file, &net, &snapper, &opts)?;
            print_info(&demand, Arc::new(net));
            Ok(())
        }
        DemandCmd::Synthesize {
            zones,
            points,
            od,
            weight_property,
            beta,
            profile,
            network,
            weekday,
            window,
            total,
            scale,
            seed,
            out,
        } => {
            // An OD matrix starts `origin,`; anything else given as --od is read as 15-minute
            // counts (whose reader names a wrong header).
            let nyc_style = match &od {
                Some(p) => !first_line(p)?.trim_start().starts_with("origin"),
                None => false,
            };
            if !nyc_style {
                let Some(total) = total else {
                    anyhow::bail!(
                        "the gravity model needs --total (expected requests in the window)"
                    );
                };
                let spec = GravitySpec {
                    points,
                    zones,
                    weight_property,
                    od,
                    beta_per_min: beta,
                    profile,
                    total,
                    day_window: None,
                };
                spec.validate().map_err(anyhow::Error::msg)?;
                let net = load_network(&network)?;
                let (demand, rep) = spec.synthesize(&net, window, seed)?;
                println!(
                    "zones: {} ({} unusable: {:?}); zone pairs with demand: {}; OD rows on unusable zones: {}",
                    rep.zones,
                    rep.unusable_zones.len(),
                    rep.unusable_zones,
                    rep.pairs,
                    rep.unusable_od_rows
                );
                println!(
                    "expected {:.1} requests in {window}; drawn {}",
                    rep.expected, rep.generated
                );
                return write_demand(&out, &demand, &net);
            }
            let (Some(zones), Some(od)) = (zones, od) else {
                anyhow::bail!("15-minute OD counts need --zones (GeoJSON) and --od");
            };
            let dow = parse_weekday(&weekday)?;
            let net = load_network(&network)?;
            let zones = ZoneMap::read(&zones, &net)?;
            let od = OdTable::read(&od, dow)?;
            let (demand, rep) = synthesize(
                &od,
                &zones,
                &SynthOptions {
                    window,
                    total,
                    scale,
                    seed,
                },
            )?;
            println!(
                "zones: {} ({} without network nodes: {:?}); nodes in no zone: {}",
                zones.zone_ids.len(),
                rep.empty_zones.len(),
                rep.empty_zones,
                zones.nodes_outside()
            );
            println!(
                "scale {:.6}; expected {:.1} requests in {window}; expected {:.1} lost to {} OD rows on unusable zones",
                rep.scale, rep.expected, rep.expected_lost, rep.unusable_rows
            );
            write_demand(&out, &demand, &net)
        }
    }
}

/// The header line of a file (read no further).
fn first_line(path: &std::path::Path) -> Result<String> {
    use std::io::BufRead;
    let f = std::fs::File::open(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let mut line = String::new();
    std::io::BufReader::new(f)
        .read_line(&mut line)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(line)
}

/// Prints the demand's accounting and writes it as `time_s,origin,destination`.
fn write_demand(out: &std::path::Path, demand: &Demand, net: &RoadNetwork) -> Result<()> {
    println!("{}", demand.report);
    write::write_node_csv(out, &demand.requests, net)?;
    println!(
        "wrote {} requests to {}",
        demand.requests.len(),
        out.display()
    );
    Ok(())
}

fn print_info(d: &Demand, net: Arc<RoadNetwork>) {
    println!("{}", d.report);
    let mut hours = [0u64; 48];
    for r in &d.requests {
        let h = (r.time.millis() / 3_600_000).clamp(0, 47) as usize;
        hours[h] += 1;
    }
    let max = hours.iter().copied().max().unwrap_or(0).max(1);
    println!("requests per hour:");
    for (h, &n) in hours.iter().enumerate().filter(|(_, &n)| n > 0) {
        let bar = "#".repeat(((n * 50) / max) as usize);
        println!("  {h:02}:00  {n:>7}  {bar}");
    }
    if !d.requests.is_empty() {
        let o = oracle::build(net, Backend::Auto);
        let total: Seconds = d
            .requests
            .iter()
            .map(|r| o.tt(r.origin, r.destination))
            .sum();
        println!(
            "mean direct travel time: {:.1} s over {} requests",
            total.as_secs_f64() / d.requests.len() as f64,
            d.requests.len()
        );
    }
}
