//! A cheap, exact lower bound on travel times, for backends whose point queries are costly.
//!
//! Every node is placed at its 3-D point on the sphere (metres); the straight chord between two
//! points is a metric, so along any path the chords of the edges sum to at least the chord
//! between its ends. With `v = max over edges of chord / time`, every path from `a` to `b`
//! therefore takes at least `chord(a, b) / v`. The bound is rounded down (with a relative
//! margin of 1e-9 and one millisecond) so floating-point error can never make it exceed the
//! true shortest time. It costs a few multiplications, against tens of microseconds for a
//! contraction-hierarchy query.

use crate::graph::RoadNetwork;
use crate::types::{NodeId, Seconds};

/// Chord lower bound of one network.
#[derive(Clone, Debug)]
pub struct ChordBound {
    xyz: Vec<[f64; 3]>,
    /// Milliseconds per metre of chord at the fastest edge's chord speed.
    ms_per_m: f64,
}

fn point(lat: f64, lon: f64) -> [f64; 3] {
    const R: f64 = 6_371_008.8;
    let (p, l) = (lat.to_radians(), lon.to_radians());
    [R * p.cos() * l.cos(), R * p.cos() * l.sin(), R * p.sin()]
}

/// Straight-line distance between two chord points, metres.
pub(super) fn chord(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl ChordBound {
    /// The bound of `net`.
    pub fn new(net: &RoadNetwork) -> Self {
        let xyz: Vec<[f64; 3]> = net.coords().iter().map(|c| point(c.lat, c.lon)).collect();
        let (fo, head, w) = net.csr();
        let mut m_per_ms: f64 = 0.0;
        for u in 0..net.num_nodes() {
            for i in fo[u] as usize..fo[u + 1] as usize {
                let c = chord(&xyz[u], &xyz[head[i] as usize]);
                m_per_ms = m_per_ms.max(c / w[i] as f64);
            }
        }
        ChordBound {
            xyz,
            ms_per_m: if m_per_ms > 0.0 { 1.0 / m_per_ms } else { 0.0 },
        }
    }

    /// [`super::TravelTimeOracle::tt_within`] for a backend whose exact query is `tt`: `None`
    /// without a query when the bound already exceeds `limit`.
    #[inline]
    pub fn tt_within(
        &self,
        a: NodeId,
        b: NodeId,
        limit: Seconds,
        tt: impl FnOnce() -> Seconds,
    ) -> Option<Seconds> {
        if self.lower(a, b) > limit {
            return None;
        }
        let t = tt();
        (t <= limit).then_some(t)
    }

    /// The node's point in chord space (metres from the sphere's centre).
    #[inline]
    pub(crate) fn point(&self, v: NodeId) -> [f64; 3] {
        self.xyz[v.idx()]
    }

    /// A chord length beyond which [`ChordBound::lower`] exceeds `limit_ms` (infinite when the
    /// network has no moving edge to bound by): `lower` rounds `chord × ms_per_m × (1 − 1e-9)`
    /// down and takes a millisecond off, so a chord of `(limit + 2) / (ms_per_m × (1 − 1e-9))`
    /// or more gives at least `limit + 1`; one metre more covers floating-point error.
    pub(crate) fn radius_m(&self, limit_ms: i64) -> f64 {
        if self.ms_per_m <= 0.0 {
            return f64::INFINITY;
        }
        (limit_ms.max(0) as f64 + 2.0) / (self.ms_per_m * (1.0 - 1e-9)) + 1.0
    }

    /// A lower bound on the shortest travel time from `a` to `b`.
    #[inline]
    pub fn lower(&self, a: NodeId, b: NodeId) -> Seconds {
        let c = chord(&self.xyz[a.idx()], &self.xyz[b.idx()]);
        let ms = (c * self.ms_per_m * (1.0 - 1e-9)).floor() as i64 - 1;
        Seconds::from_millis(ms.max(0))
    }
}
