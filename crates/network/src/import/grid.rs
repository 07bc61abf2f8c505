//! A synthetic grid city: `rows × cols` intersections `block` metres apart.
//!
//! Spec syntax: `grid` or `grid:ROWSxCOLS[,block=M][,speed=MPS][,oneway=two-way|alternating]
//! [,jitter=F][,seed=S]`. With `oneway=alternating` (the default), interior streets alternate
//! direction like Manhattan's while the border is two-way, so the city is strongly connected.
//! Each edge's time is `block / speed` scaled by a seeded factor in `1 ± jitter`, which breaks
//! the ties that make a perfect grid unrealistic. Node ids are `row * cols + col`.

use crate::clean::{RawEdge, RawNetwork, RawNode};
use crate::error::{NetworkError, Result};
use crate::types::LatLon;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Street direction pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OneWay {
    /// Every street both ways.
    TwoWay,
    /// Interior streets alternate direction; the border is two-way.
    Alternating,
}

/// Parameters of a synthetic grid city.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Intersections north–south.
    pub rows: u32,
    /// Intersections east–west.
    pub cols: u32,
    /// Block length in metres.
    pub block_m: f64,
    /// Free-flow speed, m/s.
    pub speed_mps: f64,
    /// Direction pattern.
    pub oneway: OneWay,
    /// Relative random variation of edge times, in `[0, 0.9]`.
    pub jitter: f64,
    /// Seed for the variation.
    pub seed: u64,
    /// South-west corner.
    pub origin: LatLon,
    /// Every `arterial`-th street and avenue (rows and columns 0, K, 2K, …) is a two-way
    /// arterial at `arterial_speed_mps`, giving the road hierarchy real cities have (0 = a flat
    /// grid, the worst case for hierarchy-based methods).
    #[serde(default)]
    pub arterial: u32,
    /// Arterial speed, m/s.
    #[serde(default = "default_arterial_speed")]
    pub arterial_speed_mps: f64,
}

fn default_arterial_speed() -> f64 {
    14.0
}

impl Default for GridSpec {
    fn default() -> Self {
        GridSpec {
            rows: 20,
            cols: 20,
            block_m: 150.0,
            speed_mps: 8.0,
            oneway: OneWay::Alternating,
            jitter: 0.25,
            seed: 1,
            origin: LatLon {
                lat: 40.75,
                lon: -73.99,
            },
            arterial: 0,
            arterial_speed_mps: default_arterial_speed(),
        }
    }
}

impl GridSpec {
    /// Parses `grid[:RxC][,key=value…]`.
    pub fn parse(spec: &str) -> Result<Self> {
        let err = |p: String| NetworkError::Spec {
            spec: spec.to_string(),
            problem: p,
        };
        let mut g = GridSpec::default();
        let rest = spec
            .strip_prefix("grid")
            .ok_or_else(|| err("must start with `grid`".into()))?;
        let rest = rest.strip_prefix(':').unwrap_or(rest);
        if rest.is_empty() {
            return Ok(g);
        }
        for (i, part) in rest.split(',').enumerate() {
            if i == 0 && !part.contains('=') {
                let (r, c) = part
                    .split_once('x')
                    .ok_or_else(|| err(format!("size `{part}` is not RxC")))?;
                g.rows = r
                    .parse()
                    .map_err(|_| err(format!("rows `{r}` is not a number")))?;
                g.cols = c
                    .parse()
                    .map_err(|_| err(format!("cols `{c}` is not a number")))?;
                continue;
            }
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| err(format!("`{part}` is not key=value")))?;
            let num = |v: &str| -> Result<f64> {
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| err(format!("{k}: `{v}` is not a number")))
            };
            match k {
                "block" => g.block_m = num(v)?,
                "speed" => g.speed_mps = num(v)?,
                "jitter" => g.jitter = num(v)?,
                "arterial" => {
                    g.arterial = v
                        .parse()
                        .map_err(|_| err(format!("arterial `{v}` is not a whole number")))?
                }
                "arterial_speed" => g.arterial_speed_mps = num(v)?,
                "seed" => {
                    g.seed = v
                        .parse()
                        .map_err(|_| err(format!("seed `{v}` is not u64")))?
                }
                "oneway" => {
                    g.oneway = match v {
                        "two-way" | "no" => OneWay::TwoWay,
                        "alternating" | "yes" => OneWay::Alternating,
                        _ => return Err(err(format!("oneway `{v}`: use two-way or alternating"))),
                    }
                }
                _ => {
                    return Err(err(format!(
                        "unknown key `{k}` (block, speed, oneway, jitter, seed, arterial, arterial_speed)"
                    )))
                }
            }
        }
        g.validate().map_err(err)?;
        Ok(g)
    }

    /// Checks the parameters are usable.
    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.rows < 2 || self.cols < 2 {
            return Err("needs at least 2x2 intersections".into());
        }
        if (self.rows as u64) * (self.cols as u64) > 4_000_000 {
            return Err("more than 4 million intersections".into());
        }
        if self.block_m <= 0.0 || self.speed_mps <= 0.0 {
            return Err("block and speed must be positive".into());
        }
        if self.arterial_speed_mps <= 0.0 {
            return Err("arterial_speed must be positive".into());
        }
        if !(0.0..=0.9).contains(&self.jitter) {
            return Err("jitter must be in [0, 0.9]".into());
        }
        Ok(())
    }
}

/// Generates the raw grid network.
pub fn generate(g: &GridSpec) -> RawNetwork {
    let mut rng = ChaCha8Rng::seed_from_u64(g.seed);
    let m_per_deg_lat = 111_195.0;
    let m_per_deg_lon = m_per_deg_lat * g.origin.lat.to_radians().cos();
    let id = |r: u32, c: u32| r * g.cols + c;
    let mut raw = RawNetwork::default();
    for r in 0..g.rows {
        for c in 0..g.cols {
            raw.nodes.push(RawNode {
                ext_id: id(r, c) as i64,
                coord: LatLon {
                    lat: g.origin.lat + r as f64 * g.block_m / m_per_deg_lat,
                    lon: g.origin.lon + c as f64 * g.block_m / m_per_deg_lon,
                },
            });
        }
    }
    let is_arterial = |line: u32| g.arterial > 0 && line % g.arterial == 0;
    let base = |line: u32| {
        g.block_m
            / if is_arterial(line) {
                g.arterial_speed_mps
            } else {
                g.speed_mps
            }
    };
    let mut push = |a: u32, b: u32, line: u32, rng: &mut ChaCha8Rng| {
        let f = 1.0 + g.jitter * (rng.random::<f64>() * 2.0 - 1.0);
        raw.edges.push(RawEdge {
            from: a,
            to: b,
            time_s: base(line) * f,
            length_m: Some(g.block_m),
        });
    };
    let two_way =
        |border: bool, line: u32| g.oneway == OneWay::TwoWay || border || is_arterial(line);
    // East–west streets (one per row).
    for r in 0..g.rows {
        let border = r == 0 || r == g.rows - 1;
        for c in 0..g.cols - 1 {
            let (a, b) = (id(r, c), id(r, c + 1));
            if two_way(border, r) || r % 2 == 0 {
                push(a, b, r, &mut rng);
            }
            if two_way(border, r) || r % 2 == 1 {
                push(b, a, r, &mut rng);
            }
        }
    }
    // North–south avenues (one per column).
    for c in 0..g.cols {
        let border = c == 0 || c == g.cols - 1;
        for r in 0..g.rows - 1 {
            let (a, b) = (id(r, c), id(r + 1, c));
            if two_way(border, c) || c % 2 == 0 {
                push(a, b, c, &mut rng);
            }
            if two_way(border, c) || c % 2 == 1 {
                push(b, a, c, &mut rng);
            }
        }
    }
    raw
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clean::build;

    #[test]
    fn parses_specs() {
        let g = GridSpec::parse("grid:5x7,block=100,speed=5,oneway=two-way,seed=3").expect("ok");
        assert_eq!((g.rows, g.cols, g.seed), (5, 7, 3));
        assert_eq!(g.oneway, OneWay::TwoWay);
        assert_eq!(GridSpec::parse("grid").expect("ok"), GridSpec::default());
        assert!(GridSpec::parse("grid:5").is_err());
        assert!(GridSpec::parse("grid:1x9").is_err());
        assert!(GridSpec::parse("grid:5x5,colour=red").is_err());
        assert!(GridSpec::parse("grid:5x5,speed=-1").is_err());
    }

    #[test]
    fn alternating_grid_is_strongly_connected() {
        for (r, c) in [(2, 2), (3, 4), (10, 10), (7, 3)] {
            let spec = GridSpec {
                rows: r,
                cols: c,
                ..Default::default()
            };
            let (net, rep) = build(generate(&spec), "grid").expect("builds");
            assert_eq!(rep.components, 1, "{r}x{c}");
            assert_eq!(net.num_nodes(), (r * c) as usize);
        }
    }

    #[test]
    fn arterials_are_faster_two_way_lines() {
        let flat = generate(&GridSpec::parse("grid:10x10,jitter=0").expect("flat"));
        let art = generate(
            &GridSpec::parse("grid:10x10,jitter=0,arterial=4,arterial_speed=15").expect("art"),
        );
        // Rows/columns 0, 4, 8 are arterials: two-way everywhere (border lines already were).
        assert!(art.edges.len() > flat.edges.len());
        let t = |r: &RawNetwork, a: u32, b: u32| {
            r.edges
                .iter()
                .find(|e| (e.from, e.to) == (a, b))
                .map(|e| e.time_s)
        };
        // Row 4 eastbound and westbound at 15 m/s; row 5 one-way at 8 m/s.
        assert_eq!(t(&art, 41, 42), Some(10.0));
        assert_eq!(t(&art, 42, 41), Some(10.0));
        assert_eq!(t(&art, 51, 52).or(t(&art, 52, 51)), Some(18.75));
        let (_, rep) = build(art, "grid").expect("builds");
        assert_eq!(rep.components, 1);
        assert!(GridSpec::parse("grid:5x5,arterial_speed=0").is_err());
    }

    #[test]
    fn same_seed_same_times() {
        let a = generate(&GridSpec::default());
        let b = generate(&GridSpec::default());
        let c = generate(&GridSpec {
            seed: 2,
            ..Default::default()
        });
        let t = |r: &RawNetwork| r.edges.iter().map(|e| e.time_s).collect::<Vec<_>>();
        assert_eq!(t(&a), t(&b));
        assert_ne!(t(&a), t(&c));
    }
}
