//! Taxi-zone polygons (GeoJSON) and the assignment of network nodes to zones.

use crate::error::{DemandError, Result};
use geo::{BoundingRect, Contains, MultiPolygon, Point, Rect};
use ridepool_network::{NodeId, RoadNetwork};
use std::collections::BTreeMap;
use std::path::Path;

/// Zones, and which network nodes lie in each.
#[derive(Clone, Debug)]
pub struct ZoneMap {
    /// Zone ids in file order.
    pub zone_ids: Vec<i64>,
    /// Nodes inside each zone (same order as `zone_ids`).
    pub nodes: Vec<Vec<NodeId>>,
    /// Zone index of each node, `None` if in no zone.
    pub node_zone: Vec<Option<u32>>,
    index: BTreeMap<i64, usize>,
    /// Each zone's feature properties (for weights).
    properties: Vec<serde_json::Map<String, serde_json::Value>>,
}

impl ZoneMap {
    /// Reads zone polygons from a GeoJSON FeatureCollection (property `zone_id`, Polygon or
    /// MultiPolygon geometry) and assigns every node of `net` to the first zone containing it.
    pub fn read(path: &Path, net: &RoadNetwork) -> Result<Self> {
        let zerr = |p: String| DemandError::Zones {
            path: path.to_path_buf(),
            problem: p,
        };
        let text = std::fs::read_to_string(path).map_err(|e| zerr(e.to_string()))?;
        let gj: geojson::GeoJson = text
            .parse()
            .map_err(|e: geojson::Error| zerr(e.to_string()))?;
        let geojson::GeoJson::FeatureCollection(fc) = gj else {
            return Err(zerr("expected a FeatureCollection".into()));
        };
        let mut polys: Vec<(i64, MultiPolygon<f64>, Rect<f64>)> = Vec::new();
        let mut properties = Vec::new();
        for (i, f) in fc.features.iter().enumerate() {
            let where_ = format!("feature {i}");
            let id = match f.property("zone_id") {
                Some(serde_json::Value::Number(n)) => n.as_i64(),
                Some(serde_json::Value::String(s)) => s.trim().parse().ok(),
                _ => None,
            }
            .ok_or_else(|| {
                zerr(format!(
                    "{where_}: property `zone_id` missing or not an integer"
                ))
            })?;
            let geom = f
                .geometry
                .as_ref()
                .ok_or_else(|| zerr(format!("{where_}: no geometry")))?;
            let g: geo::Geometry<f64> = geom
                .clone()
                .try_into()
                .map_err(|e: geojson::Error| zerr(format!("{where_}: {e}")))?;
            let mp = match g {
                geo::Geometry::Polygon(p) => MultiPolygon(vec![p]),
                geo::Geometry::MultiPolygon(mp) => mp,
                _ => {
                    return Err(zerr(format!(
                        "{where_}: geometry must be Polygon or MultiPolygon"
                    )))
                }
            };
            let rect = mp
                .bounding_rect()
                .ok_or_else(|| zerr(format!("{where_}: empty polygon")))?;
            if polys.iter().any(|p| p.0 == id) {
                return Err(zerr(format!("{where_}: duplicate zone_id {id}")));
            }
            polys.push((id, mp, rect));
            properties.push(f.properties.clone().unwrap_or_default());
        }
        if polys.is_empty() {
            return Err(zerr("no zones".into()));
        }
        let mut nodes = vec![Vec::new(); polys.len()];
        let mut node_zone = vec![None; net.num_nodes()];
        for n in net.nodes() {
            let c = net.coord(n);
            let p = Point::new(c.lon, c.lat);
            if let Some(z) = polys
                .iter()
                .position(|(_, mp, r)| r.contains(&p) && mp.contains(&p))
            {
                nodes[z].push(n);
                node_zone[n.idx()] = Some(z as u32);
            }
        }
        let zone_ids: Vec<i64> = polys.iter().map(|p| p.0).collect();
        let index = zone_ids.iter().enumerate().map(|(i, &z)| (z, i)).collect();
        Ok(ZoneMap {
            zone_ids,
            nodes,
            node_zone,
            index,
            properties,
        })
    }

    /// The numeric property `name` of every zone (an error names the first zone without it).
    pub fn weights(&self, path: &Path, name: &str) -> Result<Vec<f64>> {
        self.zone_ids
            .iter()
            .zip(&self.properties)
            .map(|(id, p)| {
                let v = match p.get(name) {
                    Some(serde_json::Value::Number(n)) => n.as_f64(),
                    Some(serde_json::Value::String(s)) => s.trim().parse().ok(),
                    _ => None,
                };
                v.filter(|w| w.is_finite() && *w >= 0.0)
                    .ok_or_else(|| DemandError::Zones {
                        path: path.to_path_buf(),
                        problem: format!(
                            "zone {id}: property `{name}` missing or not a non-negative number"
                        ),
                    })
            })
            .collect()
    }

    /// Index of a zone id.
    pub fn zone(&self, id: i64) -> Option<usize> {
        self.index.get(&id).copied()
    }

    /// Zone ids that contain no network node.
    pub fn empty_zones(&self) -> Vec<i64> {
        self.zone_ids
            .iter()
            .zip(&self.nodes)
            .filter(|(_, n)| n.is_empty())
            .map(|(z, _)| *z)
            .collect()
    }

    /// Number of nodes in no zone.
    pub fn nodes_outside(&self) -> usize {
        self.node_zone.iter().filter(|z| z.is_none()).count()
    }
}
