//! The state of a run at one instant, computed from its outputs alone: where each vehicle is,
//! what it carries, and the counts the replay's side panel shows.
//!
//! The definitions (the page's `replay.js` implements the same ones, and the browser test
//! checks that both agree):
//!
//! * a vehicle is **moving** at `t` if one of its legs has `depart ≤ t < arrival at its last
//!   node`; it is then on the edge whose arrival is the first after `t`, at the fraction of
//!   the edge's time elapsed. Otherwise it stands where its last leg that departed by `t`
//!   ended (or at its start node);
//! * its **load** is the number of its requests with `pickup ≤ t < dropoff`;
//! * it is **rebalancing** if it is moving on a rebalancing leg, **idle** if it is neither
//!   moving nor carrying anyone, and **in service** otherwise;
//! * a request is **waiting** if `request time ≤ t`, it was not declined on arrival, and
//!   neither its pickup nor its rejection is `≤ t`; **served** and **rejected** count
//!   drop-offs and rejections `≤ t`, **declined** the declined requests with `time ≤ t`;
//! * the epoch shown is the last one with `time ≤ t`.

use crate::read::Run;
use ridepool_network::{NodeId, Seconds};
use ridepool_sim::events::Purpose;

/// Where one vehicle is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleAt {
    /// On edge `from → to` at `frac` of it (`to == from`, `frac = 0` when standing).
    pub from: NodeId,
    /// Head of the edge.
    pub to: NodeId,
    /// Fraction of the edge's time elapsed.
    pub frac: f64,
    /// Moving on a leg.
    pub moving: bool,
    /// Moving on a rebalancing leg.
    pub rebalancing: bool,
    /// Passengers on board.
    pub load: u32,
}

impl VehicleAt {
    /// Neither moving nor carrying anyone.
    pub fn idle(&self) -> bool {
        !self.moving && self.load == 0
    }
}

/// The side panel's figures.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Counts {
    /// Requests dropped off by `t`.
    pub served: usize,
    /// Requests waiting at `t`.
    pub waiting: usize,
    /// Requests rejected by `t`.
    pub rejected: usize,
    /// Requests declined on arrival by `t`.
    pub declined: usize,
    /// Passengers on board at `t`.
    pub onboard: usize,
    /// Idle vehicles.
    pub idle: usize,
    /// Rebalancing vehicles.
    pub rebalancing: usize,
    /// Vehicles in service (moving to or with passengers).
    pub in_service: usize,
}

/// Each vehicle's legs (indices into `run.traj.legs`) in departure order.
pub fn legs_by_vehicle(run: &Run) -> Vec<Vec<usize>> {
    let mut by_vehicle = vec![Vec::new(); run.traj.start.len()];
    for (i, l) in run.traj.legs.iter().enumerate() {
        by_vehicle[l.vehicle as usize].push(i);
    }
    for v in &mut by_vehicle {
        v.sort_by_key(|&i| run.traj.legs[i].depart);
    }
    by_vehicle
}

/// Per-vehicle indexes into a run's legs, sorted by departure.
pub struct Index {
    by_vehicle: Vec<Vec<usize>>,
    onboard_events: Vec<Vec<(Seconds, i32)>>,
}

impl Index {
    /// Indexes `run`.
    pub fn new(run: &Run) -> Self {
        let fleet = run.traj.start.len();
        let by_vehicle = legs_by_vehicle(run);
        let mut onboard_events = vec![Vec::new(); fleet];
        for r in &run.requests {
            if let (Some(v), Some(p)) = (r.vehicle, r.pickup) {
                let ev = &mut onboard_events[v as usize];
                ev.push((p, 1));
                if let Some(d) = r.dropoff {
                    ev.push((d, -1));
                }
            }
        }
        Index {
            by_vehicle,
            onboard_events,
        }
    }

    /// Vehicle `v` at `t`.
    pub fn vehicle_at(&self, run: &Run, v: usize, t: Seconds) -> VehicleAt {
        let legs = &self.by_vehicle[v];
        let load = self.onboard_events[v]
            .iter()
            .filter(|(at, _)| *at <= t)
            .map(|(_, d)| d)
            .sum::<i32>()
            .max(0) as u32;
        let last = legs.partition_point(|&i| run.traj.legs[i].depart <= t);
        let standing = |n: NodeId| VehicleAt {
            from: n,
            to: n,
            frac: 0.0,
            moving: false,
            rebalancing: false,
            load,
        };
        if last == 0 {
            return standing(run.traj.start[v]);
        }
        let leg = &run.traj.legs[legs[last - 1]];
        let (end_node, end_time) = leg.end();
        if t >= end_time {
            return standing(end_node);
        }
        let i = leg.arrive.partition_point(|&a| a <= t);
        let dep = if i == 0 {
            leg.depart
        } else {
            leg.arrive[i - 1]
        };
        let span = (leg.arrive[i] - dep).millis().max(1) as f64;
        VehicleAt {
            from: leg.nodes[i],
            to: leg.nodes[i + 1],
            frac: (t - dep).millis() as f64 / span,
            moving: true,
            rebalancing: leg.purpose == Purpose::Rebalancing,
            load,
        }
    }

    /// Every vehicle at `t`.
    pub fn fleet_at(&self, run: &Run, t: Seconds) -> Vec<VehicleAt> {
        (0..run.traj.start.len())
            .map(|v| self.vehicle_at(run, v, t))
            .collect()
    }
}

/// The counts at `t`.
pub fn counts(run: &Run, fleet: &[VehicleAt], t: Seconds) -> Counts {
    let by = |x: Option<Seconds>| x.is_some_and(|x| x <= t);
    let mut c = Counts::default();
    for r in &run.requests {
        c.served += by(r.dropoff) as usize;
        c.rejected += by(r.rejected) as usize;
        c.declined += (r.declined && r.time <= t) as usize;
        c.waiting += (r.time <= t && !r.declined && !by(r.pickup) && !by(r.rejected)) as usize;
    }
    for v in fleet {
        c.onboard += v.load as usize;
        if v.rebalancing {
            c.rebalancing += 1;
        } else if v.idle() {
            c.idle += 1;
        } else {
            c.in_service += 1;
        }
    }
    c
}
