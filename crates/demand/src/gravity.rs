//! Demand for any city: a gravity model over weighted zones, spread over the day by an
//! hourly profile, when there are no trip records and no OD counts.
//!
//! **Zones** come from either
//! * a CSV of points with weights (`id,lat,lon,weight`: population, jobs, …): every network
//!   node belongs to its nearest point (a Voronoi partition of the network), or
//! * GeoJSON polygons ([`ZoneMap`]), with the weight of each zone read from a numeric feature
//!   property (`weight_property`), or, without one, the number of network nodes in the zone.
//!
//! **Masses.** Zone `i` has a representative node (the node nearest the mean position of its
//! nodes); `t_ij` is the shortest travel time between representatives. The mass of the
//! ordered pair is `m_ij = w_i · w_j · exp(−β · t_ij / 60 s)` for `i ≠ j` (β per minute,
//! default 0.1: the attraction falls by half every ~7 minutes of travel); trips inside one zone
//! are left out. An OD matrix (`origin,destination,count`, zone ids and a daily count per
//! ordered pair) can replace the gravity masses.
//!
//! **Times.** The expected number of requests in the window is `total`. It is split over the
//! hours by the profile (24 shares: [`WEEKDAY_PROFILE`] by default, a typical weekday with
//! morning and evening peaks, or a CSV `hour,share`), weighted by how much of each hour lies in
//! the window. For each hour a Poisson number of requests is drawn; each picks an ordered
//! zone pair with probability proportional to its mass, a time uniform in the hour's part of
//! the window, and nodes uniform among the zones' nodes (a destination equal to the origin is
//! redrawn up to 16 times, then the request is counted as dropped). One seeded ChaCha stream
//! drives everything: same inputs and seed, same requests.

use crate::error::{DemandError, Result};
use crate::request::{Demand, DemandReport, DropReason};
use crate::synth::draw_request;
use crate::window::TimeWindow;
use crate::zones::ZoneMap;
use rand::distr::weighted::WeightedIndex;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};
use ridepool_network::input::CsvFile;
use ridepool_network::oracle::dijkstra::{Search, UNREACHED};
use ridepool_network::{LatLon, NodeId, RoadNetwork, Seconds};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Share of a typical weekday's trips in each hour, 00:00 first (sums to 1). A smoothed
/// weekday curve of urban taxi and ride-hailing demand: a night low around 04:00, a morning
/// peak at 08:00–09:00, a broad midday, and the evening peak at 18:00–19:00.
pub const WEEKDAY_PROFILE: [f64; 24] = [
    0.016, 0.011, 0.008, 0.006, 0.006, 0.010, 0.024, 0.046, 0.060, 0.056, 0.050, 0.050, 0.053,
    0.053, 0.055, 0.058, 0.060, 0.064, 0.068, 0.066, 0.058, 0.048, 0.040, 0.034,
];

/// Zones with weights and their nodes.
#[derive(Clone, Debug)]
pub struct WeightedZones {
    /// Zone ids (file order).
    pub ids: Vec<i64>,
    /// Weights.
    pub weights: Vec<f64>,
    /// Network nodes of each zone.
    pub nodes: Vec<Vec<NodeId>>,
}

impl WeightedZones {
    /// Reads `id,lat,lon,weight` points; each network node joins its nearest point.
    pub fn from_points(path: &Path, net: &RoadNetwork) -> Result<Self> {
        let mut f = CsvFile::open(path, true)?;
        const N: [&str; 4] = ["id", "lat", "lon", "weight"];
        f.expect_headers(&N)?;
        let (mut ids, mut weights, mut at) = (Vec::new(), Vec::new(), Vec::new());
        while let Some(row) = f.next_row(&N, 4, 4)? {
            let id: i64 = row.parse(0)?;
            let p = LatLon {
                lat: row.finite(1)?,
                lon: row.finite(2)?,
            };
            if !p.is_valid() {
                return Err(row
                    .error(1, "latitude must be in -90..90 and longitude in -180..180")
                    .into());
            }
            let w: f64 = row.finite(3)?;
            if w < 0.0 {
                return Err(row.error(3, "negative weight").into());
            }
            if ids.contains(&id) {
                return Err(row.error(0, format!("duplicate id {id}")).into());
            }
            ids.push(id);
            weights.push(w);
            at.push(p);
        }
        if ids.is_empty() {
            return Err(DemandError::Zones {
                path: path.into(),
                problem: "no points".into(),
            });
        }
        let mut nodes = vec![Vec::new(); ids.len()];
        for n in net.nodes() {
            let c = net.coord(n);
            let nearest = at
                .iter()
                .enumerate()
                .map(|(i, p)| (c.haversine_m(*p), i))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                .map_or(0, |x| x.1);
            nodes[nearest].push(n);
        }
        Ok(WeightedZones {
            ids,
            weights,
            nodes,
        })
    }

    /// Polygons with weights from `property` (or node counts when `None`).
    pub fn from_polygons(path: &Path, net: &RoadNetwork, property: Option<&str>) -> Result<Self> {
        let zones = ZoneMap::read(path, net)?;
        let weights = match property {
            None => zones.nodes.iter().map(|n| n.len() as f64).collect(),
            Some(p) => zones.weights(path, p)?,
        };
        Ok(WeightedZones {
            ids: zones.zone_ids.clone(),
            weights,
            nodes: zones.nodes,
        })
    }
}

/// An hourly profile from a CSV `hour,share` (24 rows, any positive scale; normalised).
pub fn read_profile(path: &Path) -> Result<[f64; 24]> {
    let mut f = CsvFile::open(path, true)?;
    const N: [&str; 2] = ["hour", "share"];
    f.expect_headers(&N)?;
    let mut out = [f64::NAN; 24];
    while let Some(row) = f.next_row(&N, 2, 2)? {
        let h: usize = row.parse(0)?;
        if h > 23 {
            return Err(row.error(0, format!("hour {h} is not in 0..=23")).into());
        }
        let s: f64 = row.finite(1)?;
        if s < 0.0 {
            return Err(row.error(1, "negative share").into());
        }
        if !out[h].is_nan() {
            return Err(row.error(0, format!("hour {h} given twice")).into());
        }
        out[h] = s;
    }
    if let Some(h) = out.iter().position(|s| s.is_nan()) {
        return Err(DemandError::Zones {
            path: path.into(),
            problem: format!("hour {h} missing (give all 24 hours)"),
        });
    }
    let sum: f64 = out.iter().sum();
    if sum <= 0.0 {
        return Err(DemandError::Zones {
            path: path.into(),
            problem: "shares sum to 0".into(),
        });
    }
    Ok(out.map(|s| s / sum))
}

/// Reads an OD matrix `origin,destination,count` (zone ids, daily counts).
pub fn read_od_matrix(path: &Path) -> Result<BTreeMap<(i64, i64), f64>> {
    let mut f = CsvFile::open(path, true)?;
    const N: [&str; 3] = ["origin", "destination", "count"];
    f.expect_headers(&N)?;
    let mut out = BTreeMap::new();
    while let Some(row) = f.next_row(&N, 3, 3)? {
        let c: f64 = row.finite(2)?;
        if c < 0.0 {
            return Err(row.error(2, "negative count").into());
        }
        *out.entry((row.parse(0)?, row.parse(1)?)).or_insert(0.0) += c;
    }
    Ok(out)
}

/// Gravity-model parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct GravityOptions {
    /// Window.
    pub window: TimeWindow,
    /// Expected requests in the window.
    pub total: f64,
    /// Deterrence β per minute of travel.
    pub beta_per_min: f64,
    /// Hourly shares (normalised).
    pub profile: [f64; 24],
    /// Seed.
    pub seed: u64,
}

/// What the gravity synthesis did.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct GravityReport {
    /// Zones.
    pub zones: usize,
    /// Zones without a network node (or without weight), left out.
    pub unusable_zones: Vec<i64>,
    /// Ordered zone pairs with positive mass.
    pub pairs: usize,
    /// Expected requests in the window.
    pub expected: f64,
    /// Requests drawn (before same-node drops).
    pub generated: u64,
    /// OD-matrix rows naming a zone that is unknown or unusable (OD-matrix mode).
    pub unusable_od_rows: u64,
}

/// The representative node of each usable zone (nearest the mean of its nodes' positions).
fn representatives(net: &RoadNetwork, z: &WeightedZones) -> Vec<Option<NodeId>> {
    z.nodes
        .iter()
        .map(|ns| {
            if ns.is_empty() {
                return None;
            }
            let k = ns.len() as f64;
            let mean = LatLon {
                lat: ns.iter().map(|&n| net.coord(n).lat).sum::<f64>() / k,
                lon: ns.iter().map(|&n| net.coord(n).lon).sum::<f64>() / k,
            };
            ns.iter().copied().min_by(|&a, &b| {
                net.coord(a)
                    .haversine_m(mean)
                    .total_cmp(&net.coord(b).haversine_m(mean))
                    .then(a.cmp(&b))
            })
        })
        .collect()
}

/// The masses of the ordered zone pairs: gravity, or the OD matrix when given.
fn masses(
    net: &RoadNetwork,
    z: &WeightedZones,
    beta_per_min: f64,
    od: Option<&BTreeMap<(i64, i64), f64>>,
    rep: &[Option<NodeId>],
    report: &mut GravityReport,
) -> Vec<((usize, usize), f64)> {
    let usable = |i: usize| rep[i].is_some() && z.weights[i] > 0.0;
    let mut out = Vec::new();
    if let Some(od) = od {
        let index: BTreeMap<i64, usize> =
            z.ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
        for (&(a, b), &c) in od {
            match (index.get(&a), index.get(&b)) {
                (Some(&i), Some(&j)) if rep[i].is_some() && rep[j].is_some() && c > 0.0 => {
                    out.push(((i, j), c))
                }
                (Some(_), Some(_)) if c == 0.0 => {}
                _ => report.unusable_od_rows += 1,
            }
        }
        return out;
    }
    let n = net.num_nodes();
    let mut search = Search::new(n);
    let mut row = vec![UNREACHED; n];
    for i in (0..z.ids.len()).filter(|&i| usable(i)) {
        let Some(src) = rep[i] else { continue };
        search.one_to_all(net.csr(), src.0, &mut row);
        for j in (0..z.ids.len()).filter(|&j| j != i && usable(j)) {
            let Some(dst) = rep[j] else { continue };
            let t = row[dst.idx()];
            if t == UNREACHED {
                continue;
            }
            let minutes = t as f64 / 60_000.0;
            let m = z.weights[i] * z.weights[j] * (-beta_per_min * minutes).exp();
            if m > 0.0 {
                out.push(((i, j), m));
            }
        }
    }
    out
}

/// Draws the requests of the window.
pub fn synthesize(
    net: &RoadNetwork,
    zones: &WeightedZones,
    od: Option<&BTreeMap<(i64, i64), f64>>,
    opts: &GravityOptions,
) -> Result<(Demand, GravityReport)> {
    if !(opts.total.is_finite() && opts.total > 0.0) {
        return Err(DemandError::option("--total", "must be positive"));
    }
    if !(opts.beta_per_min.is_finite() && opts.beta_per_min >= 0.0) {
        return Err(DemandError::option("--beta", "must be ≥ 0"));
    }
    let mut report = GravityReport {
        zones: zones.ids.len(),
        ..Default::default()
    };
    let rep = representatives(net, zones);
    report.unusable_zones = zones
        .ids
        .iter()
        .zip(&rep)
        .zip(&zones.weights)
        .filter(|((_, r), &w)| r.is_none() || (od.is_none() && w <= 0.0))
        .map(|((&id, _), _)| id)
        .collect();
    let pairs = masses(net, zones, opts.beta_per_min, od, &rep, &mut report);
    report.pairs = pairs.len();
    if pairs.is_empty() {
        return Err(DemandError::option(
            "zones",
            "no pair of zones with nodes, weight and a route between them",
        ));
    }
    let pick = WeightedIndex::new(pairs.iter().map(|p| p.1))
        .map_err(|e| DemandError::option("zones", e.to_string()))?;
    // Expected requests per hour: the profile, weighted by the hour's overlap with the window.
    let w = opts.window;
    let hours: Vec<(Seconds, Seconds, f64)> = (0..48)
        .filter_map(|h| {
            let (a, b) = (Seconds::new(h * 3600), Seconds::new((h + 1) * 3600));
            let (lo, hi) = (a.max(w.start), b.min(w.end));
            (lo < hi).then(|| {
                let frac = (hi - lo).as_secs_f64() / 3600.0;
                (lo, hi, opts.profile[(h % 24) as usize] * frac)
            })
        })
        .collect();
    let mass: f64 = hours.iter().map(|h| h.2).sum();
    if mass <= 0.0 {
        return Err(DemandError::option(
            "--window",
            "the profile gives this window no demand",
        ));
    }
    report.expected = opts.total;
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut dreport = DemandReport::default();
    let mut out = Vec::new();
    for &(lo, hi, share) in &hours {
        let mean = opts.total * share / mass;
        let count = if mean > 0.0 {
            Poisson::new(mean).map_or(0.0, |p| p.sample(&mut rng)) as u64
        } else {
            0
        };
        report.generated += count;
        for _ in 0..count {
            let ((i, j), _) = pairs[pick.sample(&mut rng)];
            let t = Seconds::from_millis(rng.random_range(lo.millis()..hi.millis()));
            dreport.rows_read += 1;
            dreport.observe_time(t);
            match draw_request(
                &mut rng,
                &zones.nodes[i],
                &zones.nodes[j],
                t,
                dreport.rows_read,
            ) {
                Some(r) => out.push(r),
                None => dreport.drop_row(DropReason::SameNode),
            }
        }
    }
    dreport.kept = out.len() as u64;
    Ok((Demand::from_unsorted(out, dreport), report))
}

/// A gravity demand as configured (the scenario's `[demand] kind = "gravity"`, and
/// `demand synthesize --points/--zones` without NYC-style OD counts).
#[derive(Clone, Debug, PartialEq, serde::Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GravitySpec {
    /// Weighted points `id,lat,lon,weight` (nodes join their nearest point) …
    #[serde(default)]
    pub points: Option<std::path::PathBuf>,
    /// … or GeoJSON zone polygons (property `zone_id`).
    #[serde(default)]
    pub zones: Option<std::path::PathBuf>,
    /// Polygons: the numeric property holding each zone's weight (default: its node count).
    #[serde(default)]
    pub weight_property: Option<String>,
    /// An OD matrix `origin,destination,count` replacing the gravity masses.
    #[serde(default)]
    pub od: Option<std::path::PathBuf>,
    /// Deterrence β per minute of travel time.
    #[serde(default = "default_beta")]
    pub beta_per_min: f64,
    /// Hourly profile CSV `hour,share` (default: [`WEEKDAY_PROFILE`]).
    #[serde(default)]
    pub profile: Option<std::path::PathBuf>,
    /// Expected requests in the window.
    pub total: f64,
    /// The window `total` refers to, `HH:MM-HH:MM` (default: the simulated window). The day is
    /// drawn over it and the simulated window cut from it.
    #[serde(default)]
    pub day_window: Option<String>,
}

fn default_beta() -> f64 {
    0.1
}

impl GravitySpec {
    /// Checks the values that do not need files.
    pub fn validate(&self) -> std::result::Result<(), String> {
        match (&self.points, &self.zones) {
            (Some(_), Some(_)) => return Err("give points or zones, not both".into()),
            (None, None) => {
                return Err("give points (CSV id,lat,lon,weight) or zones (GeoJSON)".into())
            }
            _ => {}
        }
        if self.points.is_some() && self.weight_property.is_some() {
            return Err(
                "weight_property is for zone polygons; points carry a weight column".into(),
            );
        }
        if !(self.total.is_finite() && self.total > 0.0) {
            return Err(format!("total = {} must be positive", self.total));
        }
        if !(self.beta_per_min.is_finite() && self.beta_per_min >= 0.0) {
            return Err(format!("beta_per_min = {} must be ≥ 0", self.beta_per_min));
        }
        Ok(())
    }

    /// Reads the files and draws the requests of `window`.
    pub fn synthesize(
        &self,
        net: &RoadNetwork,
        window: TimeWindow,
        seed: u64,
    ) -> Result<(Demand, GravityReport)> {
        self.validate()
            .map_err(|p| DemandError::option("gravity demand", p))?;
        let zones = match (&self.points, &self.zones) {
            (Some(p), _) => WeightedZones::from_points(p, net)?,
            (None, Some(z)) => {
                WeightedZones::from_polygons(z, net, self.weight_property.as_deref())?
            }
            // `validate` above refuses a spec with neither.
            (None, None) => {
                return Err(DemandError::option(
                    "gravity demand",
                    "give points or zones",
                ))
            }
        };
        let od = self.od.as_deref().map(read_od_matrix).transpose()?;
        let profile = match &self.profile {
            Some(p) => read_profile(p)?,
            None => WEEKDAY_PROFILE,
        };
        synthesize(
            net,
            &zones,
            od.as_ref(),
            &GravityOptions {
                window,
                total: self.total,
                beta_per_min: self.beta_per_min,
                profile,
                seed,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ridepool_network::import;

    /// Three points on a 10×10 grid (150 m blocks from 40.75, −73.99): two close, one far.
    fn setup() -> (RoadNetwork, WeightedZones) {
        let (net, _) =
            import::load("grid:10x10,oneway=two-way,jitter=0", &Default::default()).expect("grid");
        let dir = tempfile::tempdir().expect("tmp");
        let p = dir.path().join("p.csv");
        let (dlat, dlon) = (
            150.0 / 111_195.0,
            150.0 / (111_195.0 * 40.75f64.to_radians().cos()),
        );
        let at = |r: f64, c: f64| (40.75 + r * dlat, -73.99 + c * dlon);
        let mut text = String::from("id,lat,lon,weight\n");
        for (i, (r, c)) in [(0.0, 0.0), (0.0, 2.0), (9.0, 9.0)].into_iter().enumerate() {
            let (lat, lon) = at(r, c);
            text.push_str(&format!("{},{lat},{lon},100\n", i + 1));
        }
        std::fs::write(&p, text).expect("write");
        let z = WeightedZones::from_points(&p, &net).expect("points");
        (net, z)
    }

    fn opts(beta: f64, seed: u64) -> GravityOptions {
        GravityOptions {
            window: TimeWindow {
                start: Seconds::new(8 * 3600),
                end: Seconds::new(10 * 3600),
            },
            total: 3000.0,
            beta_per_min: beta,
            profile: WEEKDAY_PROFILE,
            seed,
        }
    }

    fn zone_of(z: &WeightedZones, n: NodeId) -> usize {
        z.nodes.iter().position(|ns| ns.contains(&n)).expect("zone")
    }

    #[test]
    fn every_node_joins_one_zone_and_the_seed_fixes_the_day() {
        let (net, z) = setup();
        assert_eq!(z.nodes.iter().map(Vec::len).sum::<usize>(), net.num_nodes());
        let (a, _) = synthesize(&net, &z, None, &opts(0.1, 7)).expect("a");
        let (b, _) = synthesize(&net, &z, None, &opts(0.1, 7)).expect("b");
        let (c, _) = synthesize(&net, &z, None, &opts(0.1, 8)).expect("c");
        assert_eq!(a.requests, b.requests);
        assert_ne!(a.requests, c.requests);
        assert!(a.report.balanced());
    }

    #[test]
    fn deterrence_favours_near_pairs_and_beta_zero_does_not() {
        let (net, z) = setup();
        let near_share = |beta: f64| {
            let (d, _) = synthesize(&net, &z, None, &opts(beta, 1)).expect("synth");
            let near = d
                .requests
                .iter()
                .filter(|r| {
                    let (i, j) = (zone_of(&z, r.origin), zone_of(&z, r.destination));
                    i < 2 && j < 2
                })
                .count();
            near as f64 / d.requests.len() as f64
        };
        // Equal weights: with β = 0 the 6 ordered pairs are equally likely (2 of them near).
        assert!(
            (near_share(0.0) - 2.0 / 6.0).abs() < 0.04,
            "{}",
            near_share(0.0)
        );
        // Zones 0 and 1 lie next to each other in the south-west, zone 2 in the far corner.
        assert!(
            near_share(1.0) > near_share(0.0) + 0.15,
            "{}",
            near_share(1.0)
        );
    }

    #[test]
    fn an_od_matrix_replaces_the_masses() {
        let (net, z) = setup();
        let od: BTreeMap<(i64, i64), f64> = [((1, 3), 10.0), ((2, 2), 0.0)].into_iter().collect();
        let (d, rep) = synthesize(&net, &z, Some(&od), &opts(0.1, 1)).expect("synth");
        assert_eq!(rep.pairs, 1);
        assert!(d
            .requests
            .iter()
            .all(|r| zone_of(&z, r.origin) == 0 && zone_of(&z, r.destination) == 2));
        let unknown: BTreeMap<(i64, i64), f64> = [((1, 99), 5.0)].into_iter().collect();
        assert!(synthesize(&net, &z, Some(&unknown), &opts(0.1, 1)).is_err());
    }
}
