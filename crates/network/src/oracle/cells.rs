//! Targets bucketed on a plane, so that a bulk bounded query visits only the targets the chord
//! bound cannot rule out ([`super::TravelTimeOracle::tt_many_within`]).
//!
//! The candidate scan asks every vehicle about every new request's origin: on the 250,000-node
//! grid, 12,600 vehicles × ~640 origins = 8 M lower-bound tests an epoch, nearly all of them
//! far apart. Each node's chord point ([`ChordBound`]) is projected orthogonally onto the plane
//! through the points' centroid perpendicular to their mean direction; a projection never
//! lengthens a distance, so a target whose cell lies further from the origin's projection than
//! the chord radius of the origin's largest limit is further in chord distance too, and its
//! chord bound exceeds every limit ([`ChordBound::radius_m`]). Cells are skipped whole; the
//! targets left get the exact per-pair test, so the answers are those of asking every pair.

use super::bound::ChordBound;
use crate::types::NodeId;

/// Most cells along one side of the grid.
const MAX_SIDE: usize = 1024;

/// The plane: origin and two orthonormal axes, in chord coordinates (metres).
#[derive(Clone, Copy, Debug)]
struct Plane {
    origin: [f64; 3],
    u: [f64; 3],
    v: [f64; 3],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        [1.0, 0.0, 0.0]
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl Plane {
    /// The plane through the centroid of `points`, perpendicular to its direction from the
    /// sphere's centre.
    fn through(points: &[[f64; 3]]) -> Self {
        let n = points.len().max(1) as f64;
        let mut c = [0.0; 3];
        for p in points {
            for i in 0..3 {
                c[i] += p[i] / n;
            }
        }
        let w = unit(c);
        // Any vector not parallel to w gives the first axis.
        let helper = if w[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let u = unit(cross(w, helper));
        let v = cross(w, u);
        Plane { origin: c, u, v }
    }

    fn project(&self, p: [f64; 3]) -> (f64, f64) {
        let d = sub(p, self.origin);
        (dot(d, self.u), dot(d, self.v))
    }
}

/// Target indices bucketed in square cells of the plane.
pub(crate) struct Cells<'b> {
    bound: &'b ChordBound,
    plane: Plane,
    x0: f64,
    y0: f64,
    side: f64,
    nx: usize,
    ny: usize,
    /// Targets of cell `i` (row-major) at `members[first[i]..first[i + 1]]`, ascending.
    first: Vec<u32>,
    members: Vec<u32>,
}

impl<'b> Cells<'b> {
    /// `targets` bucketed in cells of about `side_m` metres (more where the grid would exceed
    /// [`MAX_SIDE`] cells a side).
    pub(crate) fn new(bound: &'b ChordBound, targets: &[NodeId], side_m: f64) -> Self {
        let pts: Vec<[f64; 3]> = targets.iter().map(|&t| bound.point(t)).collect();
        let plane = Plane::through(&pts);
        let xy: Vec<(f64, f64)> = pts.iter().map(|&p| plane.project(p)).collect();
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for &(x, y) in &xy {
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
        if xy.is_empty() {
            (x0, y0, x1, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        let extent = (x1 - x0).max(y1 - y0).max(1.0);
        let side = side_m.max(extent / MAX_SIDE as f64).max(1.0);
        let nx = ((x1 - x0) / side) as usize + 1;
        let ny = ((y1 - y0) / side) as usize + 1;
        let cell_of = |(x, y): (f64, f64)| {
            let cx = (((x - x0) / side) as usize).min(nx - 1);
            let cy = (((y - y0) / side) as usize).min(ny - 1);
            cy * nx + cx
        };
        let mut count = vec![0u32; nx * ny + 1];
        for &p in &xy {
            count[cell_of(p) + 1] += 1;
        }
        for i in 0..nx * ny {
            count[i + 1] += count[i];
        }
        let first = count.clone();
        let mut fill = count;
        let mut members = vec![0u32; xy.len()];
        for (k, &p) in xy.iter().enumerate() {
            let c = cell_of(p);
            members[fill[c] as usize] = k as u32;
            fill[c] += 1;
        }
        Cells {
            bound,
            plane,
            x0,
            y0,
            side,
            nx,
            ny,
            first,
            members,
        }
    }

    /// Into `out` (cleared first, ascending): every target in a cell within `radius_m` of
    /// `at`'s projection (all targets when `radius_m` is infinite).
    pub(crate) fn near(&self, at: NodeId, radius_m: f64, out: &mut Vec<u32>) {
        out.clear();
        if !radius_m.is_finite() {
            out.extend(0..self.members.len() as u32);
            return;
        }
        let (x, y) = self.plane.project(self.bound.point(at));
        let lo = |c: f64, c0: f64| ((c - radius_m - c0) / self.side).floor();
        let hi = |c: f64, c0: f64| ((c + radius_m - c0) / self.side).floor();
        let clamp = |v: f64, n: usize| v.clamp(0.0, (n - 1) as f64) as usize;
        let (xl, xh) = (lo(x, self.x0), hi(x, self.x0));
        let (yl, yh) = (lo(y, self.y0), hi(y, self.y0));
        if xh < 0.0 || yh < 0.0 || xl > (self.nx - 1) as f64 || yl > (self.ny - 1) as f64 {
            return;
        }
        let (xl, xh, yl, yh) = (
            clamp(xl, self.nx),
            clamp(xh, self.nx),
            clamp(yl, self.ny),
            clamp(yh, self.ny),
        );
        for cy in yl..=yh {
            let row = cy * self.nx;
            let (a, b) = (self.first[row + xl], self.first[row + xh + 1]);
            out.extend_from_slice(&self.members[a as usize..b as usize]);
        }
        out.sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::super::bound::chord;
    use super::*;
    use crate::import;

    /// `near` returns every target whose chord distance is within the radius (it may return
    /// more, never fewer), in ascending order, for cells of several sizes and radii from
    /// below a block to beyond the network.
    #[test]
    fn near_keeps_every_target_within_the_radius() {
        let spec = "grid:40x30,block=150,speed=8,oneway=alternating,jitter=0.2,seed=2";
        let (net, _) = import::load(spec, &Default::default()).expect("grid");
        let bound = ChordBound::new(&net);
        let n = net.num_nodes() as u32;
        let targets: Vec<NodeId> = (0..n).step_by(3).map(NodeId).collect();
        let (mut kept, mut within, mut all) = (0usize, 0usize, 0usize);
        for side in [50.0, 400.0, 1_500.0, 1e6] {
            let cells = Cells::new(&bound, &targets, side);
            let mut out = Vec::new();
            for (i, a) in (0..n).step_by(37).enumerate() {
                let radius = [10.0, 160.0, 700.0, 2_500.0, 9_000.0][i % 5];
                cells.near(NodeId(a), radius, &mut out);
                assert!(out.windows(2).all(|w| w[0] < w[1]), "ascending");
                let pa = bound.point(NodeId(a));
                for (k, &t) in targets.iter().enumerate() {
                    if chord(&pa, &bound.point(t)) <= radius {
                        within += 1;
                        assert!(out.binary_search(&(k as u32)).is_ok(), "target {k} dropped");
                    }
                }
                kept += out.len();
                all += targets.len();
            }
        }
        assert!(within > 1_000, "{within} targets within");
        // The cells skip far targets (all of them kept only with one cell or a huge radius).
        assert!(kept * 10 < all * 6, "kept {kept} of {all}");
    }
}
