//! Nearest-node snapping of coordinates (R-tree, `rstar`), with a maximum distance.
//!
//! Coordinates are projected to a local equirectangular plane (metres) around the network's
//! mean latitude; at city scale that ranks neighbours as great-circle distance does. The
//! reported distance is the great-circle distance to the chosen node.

use crate::graph::RoadNetwork;
use crate::types::{LatLon, NodeId};
use rstar::primitives::GeomWithData;
use rstar::RTree;

const M_PER_DEG: f64 = 111_195.0;

/// Why a coordinate was not snapped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SnapReject {
    /// Not a valid WGS84 coordinate (NaN, out of range).
    InvalidCoordinate,
    /// The nearest node is farther than the limit (metres given).
    TooFar(f64),
}

/// A successful snap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapped {
    /// The nearest node.
    pub node: NodeId,
    /// Great-circle distance to it, metres.
    pub distance_m: f64,
}

/// Spatial index over a network's nodes.
pub struct Snapper {
    tree: RTree<GeomWithData<[f64; 2], u32>>,
    lat0: f64,
    coslat: f64,
    coords: Vec<LatLon>,
    max_m: f64,
}

impl Snapper {
    /// Indexes `net`; snaps farther than `max_m` metres are rejected.
    pub fn new(net: &RoadNetwork, max_m: f64) -> Self {
        let coords = net.coords().to_vec();
        let lat0 = coords.iter().map(|c| c.lat).sum::<f64>() / coords.len().max(1) as f64;
        let coslat = lat0.to_radians().cos();
        let pts = coords
            .iter()
            .enumerate()
            .map(|(i, c)| GeomWithData::new(project(*c, lat0, coslat), i as u32))
            .collect();
        Snapper {
            tree: RTree::bulk_load(pts),
            lat0,
            coslat,
            coords,
            max_m,
        }
    }

    /// The snapping limit, metres.
    pub fn max_distance_m(&self) -> f64 {
        self.max_m
    }

    /// Snaps one coordinate.
    pub fn snap(&self, p: LatLon) -> Result<Snapped, SnapReject> {
        if !p.is_valid() {
            return Err(SnapReject::InvalidCoordinate);
        }
        let q = project(p, self.lat0, self.coslat);
        let near = self
            .tree
            .nearest_neighbor(&q)
            .ok_or(SnapReject::InvalidCoordinate)?;
        let node = near.data;
        let d = p.haversine_m(self.coords[node as usize]);
        if d > self.max_m {
            return Err(SnapReject::TooFar(d));
        }
        Ok(Snapped {
            node: NodeId(node),
            distance_m: d,
        })
    }
}

fn project(p: LatLon, lat0: f64, coslat: f64) -> [f64; 2] {
    [p.lon * coslat * M_PER_DEG, (p.lat - lat0) * M_PER_DEG]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clean::build;
    use crate::import::grid::{generate, GridSpec};

    #[test]
    fn snaps_equal_brute_force() {
        let (net, _) = build(generate(&GridSpec::default()), "g").expect("grid");
        let s = Snapper::new(&net, 500.0);
        let base = net.coord(NodeId(0));
        for i in 0..200 {
            let p = LatLon {
                lat: base.lat + (i as f64 * 0.37).sin().abs() * 0.02,
                lon: base.lon + (i as f64 * 0.91).cos().abs() * 0.03,
            };
            let brute = net
                .nodes()
                .map(|n| (p.haversine_m(net.coord(n)), n))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .expect("nodes");
            match s.snap(p) {
                Ok(got) => assert!((got.distance_m - brute.0).abs() < 0.01, "{got:?} {brute:?}"),
                Err(SnapReject::TooFar(d)) => {
                    assert!(brute.0 > 500.0 && (d - brute.0).abs() < 0.01)
                }
                Err(e) => panic!("{e:?}"),
            }
        }
        assert_eq!(
            s.snap(LatLon {
                lat: f64::NAN,
                lon: 0.0
            }),
            Err(SnapReject::InvalidCoordinate)
        );
        assert!(matches!(
            s.snap(LatLon { lat: 0.0, lon: 0.0 }),
            Err(SnapReject::TooFar(_))
        ));
    }
}
