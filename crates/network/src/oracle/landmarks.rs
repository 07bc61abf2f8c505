//! Landmark lower bounds ("ALT": A*, landmarks, triangle inequality), tighter than the chord.
//!
//! For a landmark `L` with exact distances `d(L, ·)` and `d(·, L)`, the triangle inequality
//! gives `d(a, b) ≥ d(L, b) − d(L, a)` and `d(a, b) ≥ d(a, L) − d(b, L)`; the bound is the
//! largest of these over the landmarks (terms with an unreachable end are left out). It is
//! exact integer arithmetic on exact distances, so it never exceeds the true time.
//!
//! Why: the CCH backend's canonical paths ([`super::CchOracle`]) come, when a tie test would
//! need a label not at hand, from a search backwards from the target that keeps only nodes
//! whose distance plus a lower bound to the source fits the path's time. With the chord bound
//! alone, the path code and its heap were 44 % of the samples of a 250,000-node grid run
//! (`perf`): on a street grid the chord underestimates by up to √2 and so keeps a wide
//! ellipse. Landmarks on the network's outline bound grid-like distances far more closely:
//! `cch_probe`'s paths on that grid took 1.6 ms each with them against 7.1 ms without, and
//! the run's epoch loop about half as long (docs/results.md).
//!
//! The landmarks are the nodes furthest out in [`LANDMARKS`] compass directions (by projected
//! coordinates, ties to the lower id), so the choice is deterministic; each needs one search
//! forwards and one backwards, run in parallel. Memory: `8 × LANDMARKS` bytes per node.

use super::dijkstra::{Search, UNREACHED};
use crate::graph::RoadNetwork;
use crate::types::NodeId;
use rayon::prelude::*;

/// Number of landmarks.
pub const LANDMARKS: usize = 8;

/// Distances from and to each landmark, node-major (`[node * k + i]`).
#[derive(Clone, Debug, Default)]
pub struct Landmarks {
    k: usize,
    from: Vec<u32>,
    to: Vec<u32>,
}

impl Landmarks {
    /// The landmarks of `net` and their distances.
    pub fn new(net: &RoadNetwork) -> Self {
        let n = net.num_nodes();
        let chosen = choose(net, LANDMARKS);
        let k = chosen.len();
        // Per landmark: distances from it (forward graph) and to it (reverse graph).
        let rows: Vec<(Vec<u32>, Vec<u32>)> = chosen
            .par_iter()
            .map_init(
                || Search::new(n),
                |search, &l| {
                    let mut from = vec![UNREACHED; n];
                    search.one_to_all(net.csr(), l, &mut from);
                    let mut to = vec![UNREACHED; n];
                    search.one_to_all(net.reverse_csr(), l, &mut to);
                    (from, to)
                },
            )
            .collect();
        let mut from = vec![UNREACHED; n * k];
        let mut to = vec![UNREACHED; n * k];
        for (i, (f, t)) in rows.iter().enumerate() {
            for x in 0..n {
                from[x * k + i] = f[x];
                to[x * k + i] = t[x];
            }
        }
        Landmarks { k, from, to }
    }

    /// A lower bound on the shortest time from `a` to `b`, ms.
    #[inline]
    pub fn lower_ms(&self, a: NodeId, b: NodeId) -> i64 {
        let k = self.k;
        let (fa, fb) = (
            &self.from[a.idx() * k..][..k],
            &self.from[b.idx() * k..][..k],
        );
        let (ta, tb) = (&self.to[a.idx() * k..][..k], &self.to[b.idx() * k..][..k]);
        let mut best = 0i64;
        for i in 0..k {
            if fa[i] != UNREACHED && fb[i] != UNREACHED {
                best = best.max(i64::from(fb[i]) - i64::from(fa[i]));
            }
            if ta[i] != UNREACHED && tb[i] != UNREACHED {
                best = best.max(i64::from(ta[i]) - i64::from(tb[i]));
            }
        }
        best
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        4 * (self.from.len() + self.to.len())
    }
}

/// Up to `k` distinct nodes furthest out in `k` evenly spaced directions (longitude scaled by
/// the cosine of the mean latitude), ties to the lower id.
fn choose(net: &RoadNetwork, k: usize) -> Vec<u32> {
    let coords = net.coords();
    if coords.is_empty() {
        return Vec::new();
    }
    let lat0 = coords.iter().map(|c| c.lat).sum::<f64>() / coords.len() as f64;
    let scale = lat0.to_radians().cos();
    let mut out: Vec<u32> = Vec::with_capacity(k);
    for i in 0..k {
        let theta = i as f64 * std::f64::consts::TAU / k as f64;
        let (cx, cy) = (theta.cos() * scale, theta.sin());
        let mut best = (f64::NEG_INFINITY, 0u32);
        for (v, c) in coords.iter().enumerate() {
            let s = c.lon * cx + c.lat * cy;
            if s > best.0 {
                best = (s, v as u32);
            }
        }
        if !out.contains(&best.1) {
            out.push(best.1);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import;

    #[test]
    fn never_exceeds_the_true_time_and_is_tight_on_a_grid() {
        let spec = "grid:12x12,block=150,speed=8,oneway=alternating,jitter=0.2,seed=3";
        let (net, _) = import::load(spec, &Default::default()).expect("grid");
        let lm = Landmarks::new(&net);
        assert!(lm.k >= 4, "{} landmarks", lm.k);
        let n = net.num_nodes();
        let mut search = Search::new(n);
        let mut dist = vec![0; n];
        let (mut sum_lower, mut sum_true) = (0i64, 0i64);
        for a in 0..n {
            search.one_to_all(net.csr(), a as u32, &mut dist);
            for (b, &d) in dist.iter().enumerate() {
                let l = lm.lower_ms(NodeId(a as u32), NodeId(b as u32));
                assert!(l >= 0 && l <= i64::from(d), "{a}->{b}: {l} > {d}");
                sum_lower += l;
                sum_true += i64::from(d);
            }
        }
        // On a grid the outline's landmarks bound most of the distance.
        assert!(sum_lower * 10 > sum_true * 7, "{sum_lower} vs {sum_true}");
    }
}
