//! The data the page reads: typed arrays, little-endian, each starting on a 4-byte boundary,
//! concatenated, gzip-compressed and embedded as base64 (the page inflates it with the
//! browser's `DecompressionStream`). `meta.arrays` lists each array's name, element type,
//! byte offset and length, so the page needs no knowledge of the order.
//!
//! | array | type | what |
//! |---|---|---|
//! | `nodeX`, `nodeY` | f32 | node positions, metres east and north of the network's centre |
//! | `edges` | u32 | pairs of nodes, each road drawn once whatever its directions |
//! | `vehStart` | u32 | each vehicle's start node |
//! | `vehLegOff` | u32 | vehicle `v`'s legs are `vehLegOff[v]..vehLegOff[v+1]` (by departure) |
//! | `legMeta` | u32 | load, plus 256 if rebalancing |
//! | `legOff` | u32 | leg `l`'s nodes are `legNode[legOff[l]..legOff[l+1]]` |
//! | `legNode`, `legTime` | u32, i32 | nodes and the times they are reached (the first: departure), ms of day |
//! | `req*` | i32/u32 | request time, origin, destination, vehicle, pickup, drop-off, rejection (−1: none), declined (0/1) |
//! | `ep*` | i32/u32/f32 | epoch time, pool size, dispatch seconds |
//! | `vehPlanOff`, `planTime`, `planOff` | u32, i32, u32 | each vehicle's plan changes in time order |
//! | `stopReq`, `stopNode`, `stopTime` | u32, u32, i32 | planned stops: request (+2³¹ for a drop-off), node, planned time |

use crate::read::Run;
use ridepool_dispatch::StopKind;
use ridepool_network::{NodeId, RoadNetwork, Seconds};
use ridepool_sim::events::Purpose;
use serde::Serialize;

/// One array's place in the blob.
#[derive(Clone, Debug, Serialize)]
pub struct ArrayInfo {
    /// Name.
    pub name: &'static str,
    /// `f32`, `u32` or `i32`.
    pub kind: &'static str,
    /// Byte offset.
    pub offset: usize,
    /// Elements.
    pub len: usize,
}

/// The binary blob and its table of contents.
pub struct Blob {
    /// Uncompressed bytes.
    pub bytes: Vec<u8>,
    /// Table of contents.
    pub arrays: Vec<ArrayInfo>,
}

impl Blob {
    fn push_u32(&mut self, name: &'static str, v: &[u32]) {
        self.push(name, "u32", v.iter().flat_map(|x| x.to_le_bytes()), v.len());
    }
    fn push_i32(&mut self, name: &'static str, v: &[i32]) {
        self.push(name, "i32", v.iter().flat_map(|x| x.to_le_bytes()), v.len());
    }
    fn push_f32(&mut self, name: &'static str, v: &[f32]) {
        self.push(name, "f32", v.iter().flat_map(|x| x.to_le_bytes()), v.len());
    }
    fn push(
        &mut self,
        name: &'static str,
        kind: &'static str,
        bytes: impl Iterator<Item = u8>,
        len: usize,
    ) {
        let offset = self.bytes.len();
        self.bytes.extend(bytes);
        self.arrays.push(ArrayInfo {
            name,
            kind,
            offset,
            len,
        });
    }

    /// Gzip-compressed bytes.
    pub fn gzip(&self) -> Vec<u8> {
        ridepool_sim::output::gzip(&self.bytes)
    }
}

fn ms(t: Seconds) -> i32 {
    t.millis().clamp(i32::MIN as i64 + 1, i32::MAX as i64) as i32
}

fn opt_ms(t: Option<Seconds>) -> i32 {
    t.map_or(-1, ms)
}

/// Node positions in metres east and north of the centre of the bounding box.
pub fn project(run: &Run) -> (Vec<f32>, Vec<f32>) {
    let c = run.net.coords();
    let (mut lo_lat, mut hi_lat, mut lo_lon, mut hi_lon) = (90.0f64, -90.0f64, 180.0f64, -180.0f64);
    for p in c {
        lo_lat = lo_lat.min(p.lat);
        hi_lat = hi_lat.max(p.lat);
        lo_lon = lo_lon.min(p.lon);
        hi_lon = hi_lon.max(p.lon);
    }
    let (lat0, lon0) = ((lo_lat + hi_lat) / 2.0, (lo_lon + hi_lon) / 2.0);
    let kx = 111_320.0 * lat0.to_radians().cos();
    let ky = 110_574.0;
    (
        c.iter().map(|p| ((p.lon - lon0) * kx) as f32).collect(),
        c.iter().map(|p| ((p.lat - lat0) * ky) as f32).collect(),
    )
}

/// Each road once, whatever its directions (a two-way street is one line on the map).
pub fn roads(net: &RoadNetwork) -> impl Iterator<Item = (NodeId, NodeId)> + '_ {
    net.edges()
        .filter(|&(a, c, _, _)| !(c < a && net.edge_time(c, a).is_some()))
        .map(|(a, c, _, _)| (a, c))
}

/// Legs that matter for `[from, to]`: those overlapping it, plus each vehicle's last leg
/// before it (where it stands at `from`).
fn legs_in(run: &Run, from: Seconds, to: Seconds) -> Vec<Vec<usize>> {
    let mut by_v = crate::state::legs_by_vehicle(run);
    for legs in &mut by_v {
        let ends_before = |i: &usize| run.traj.legs[*i].end().1 < from;
        let first_in = legs.partition_point(ends_before);
        let keep_from = first_in.saturating_sub(1);
        legs.retain(|&i| run.traj.legs[i].depart <= to);
        legs.drain(..keep_from.min(legs.len()));
    }
    by_v
}

/// Encodes `run` for the page, legs restricted to `[from, to]`.
pub fn encode(run: &Run, from: Seconds, to: Seconds) -> Blob {
    let mut b = Blob {
        bytes: Vec::new(),
        arrays: Vec::new(),
    };
    let (x, y) = project(run);
    b.push_f32("nodeX", &x);
    b.push_f32("nodeY", &y);
    let edges: Vec<u32> = roads(&run.net).flat_map(|(a, c)| [a.0, c.0]).collect();
    b.push_u32("edges", &edges);
    b.push_u32(
        "vehStart",
        &run.traj.start.iter().map(|n| n.0).collect::<Vec<_>>(),
    );

    let by_v = legs_in(run, from, to);
    let (mut veh_off, mut meta, mut off, mut node, mut time) =
        (vec![0u32], Vec::new(), vec![0u32], Vec::new(), Vec::new());
    for legs in &by_v {
        for &i in legs {
            let l = &run.traj.legs[i];
            meta.push(
                l.load as u32
                    + if l.purpose == Purpose::Rebalancing {
                        256
                    } else {
                        0
                    },
            );
            node.extend(l.nodes.iter().map(|n| n.0));
            time.push(ms(l.depart));
            time.extend(l.arrive.iter().map(|&a| ms(a)));
            off.push(node.len() as u32);
        }
        veh_off.push(meta.len() as u32);
    }
    b.push_u32("vehLegOff", &veh_off);
    b.push_u32("legMeta", &meta);
    b.push_u32("legOff", &off);
    b.push_u32("legNode", &node);
    b.push_i32("legTime", &time);

    let r = &run.requests;
    b.push_i32("reqTime", &r.iter().map(|q| ms(q.time)).collect::<Vec<_>>());
    b.push_u32(
        "reqOrigin",
        &r.iter().map(|q| q.origin.0).collect::<Vec<_>>(),
    );
    b.push_u32(
        "reqDest",
        &r.iter().map(|q| q.destination.0).collect::<Vec<_>>(),
    );
    b.push_i32(
        "reqVehicle",
        &r.iter()
            .map(|q| q.vehicle.map_or(-1, |v| v as i32))
            .collect::<Vec<_>>(),
    );
    b.push_i32(
        "reqPickup",
        &r.iter().map(|q| opt_ms(q.pickup)).collect::<Vec<_>>(),
    );
    b.push_i32(
        "reqDropoff",
        &r.iter().map(|q| opt_ms(q.dropoff)).collect::<Vec<_>>(),
    );
    b.push_i32(
        "reqRejected",
        &r.iter().map(|q| opt_ms(q.rejected)).collect::<Vec<_>>(),
    );
    b.push_u32(
        "reqDeclined",
        &r.iter().map(|q| q.declined as u32).collect::<Vec<_>>(),
    );

    let e = &run.epochs;
    b.push_i32("epTime", &e.iter().map(|x| ms(x.time)).collect::<Vec<_>>());
    b.push_u32("epPool", &e.iter().map(|x| x.pool).collect::<Vec<_>>());
    b.push_f32(
        "epSecs",
        &e.iter().map(|x| x.epoch_s as f32).collect::<Vec<_>>(),
    );

    let fleet = run.traj.start.len();
    let mut plans_by_v: Vec<Vec<usize>> = vec![Vec::new(); fleet];
    for (i, p) in run.traj.plans.iter().enumerate() {
        if p.time <= to {
            plans_by_v[p.vehicle as usize].push(i);
        }
    }
    let (mut vp_off, mut p_time, mut p_off) = (vec![0u32], Vec::new(), vec![0u32]);
    let (mut s_req, mut s_node, mut s_time) = (Vec::new(), Vec::new(), Vec::new());
    for plans in &plans_by_v {
        // Plan changes before `from` matter only through the last of them.
        let first = plans
            .partition_point(|&i| run.traj.plans[i].time <= from)
            .saturating_sub(1);
        for &i in &plans[first..] {
            let p = &run.traj.plans[i];
            p_time.push(ms(p.time));
            for s in &p.stops {
                let kind = if s.kind == StopKind::Dropoff {
                    1 << 31
                } else {
                    0
                };
                s_req.push(s.request.0 | kind);
                s_node.push(s.node.0);
                s_time.push(ms(s.time));
            }
            p_off.push(s_req.len() as u32);
        }
        vp_off.push(p_time.len() as u32);
    }
    b.push_u32("vehPlanOff", &vp_off);
    b.push_i32("planTime", &p_time);
    b.push_u32("planOff", &p_off);
    b.push_u32("stopReq", &s_req);
    b.push_u32("stopNode", &s_node);
    b.push_i32("stopTime", &s_time);
    b
}
