//! Trajectories: where every vehicle drove and what it planned, for replays and studies.
//!
//! With `trajectories = true` a run writes two gzip-compressed CSV files next to
//! `requests.csv` (format in docs/formats.md, "Run outputs"):
//!
//! * `trajectories.csv.gz`, one row per **leg**: a maximal run of edges one vehicle drove back
//!   to back with the same purpose and the same passengers on board. A leg ends at every stop
//!   (the load changes there), at every pause and when a rebalancing trip starts or ends.
//!   Columns `vehicle,purpose,load,depart_s,nodes,arrive_s`: `nodes` is the `;`-separated node
//!   sequence (network ids, the first is where the leg starts), `arrive_s` the arrival time at
//!   each node after the first. Times are the simulation's own (ms resolution), so a replay
//!   puts a vehicle exactly where the simulator had it.
//! * `plans.csv.gz`, one row each time a vehicle's planned stops change (after an epoch's
//!   dispatch): `time_s,vehicle,stops`, `stops` being `;`-separated `P|D:request:node:time_s`
//!   (pickup or drop-off, the request's dense id as in `requests.csv`, planned time); an empty
//!   `stops` means the vehicle has nothing planned any more.
//!
//! * `vehicles.csv`: `vehicle,capacity,start_node,start_s`, where each vehicle stood when the
//!   window began (a vehicle that never moves has no leg).
//!
//! The [`Recorder`] consumes the same event stream the auditor and the metrics consume, plus
//! the fleet's plans after each dispatch; it changes nothing in the run. Size: about 6 bytes
//! per edge driven after compression (docs/results.md, "Replay").

use crate::events::{Event, Purpose};
use crate::fleet::Vehicle;
use ridepool_dispatch::{Stop, StopKind};
use ridepool_network::{NodeId, RoadNetwork, Seconds};
use std::fmt::Write as _;

/// One leg: edges driven back to back by one vehicle with one purpose and one load.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Leg {
    /// Vehicle (its dense id, as in `requests.csv`).
    pub vehicle: u32,
    /// Why it drove.
    pub purpose: Purpose,
    /// Passengers on board.
    pub load: u8,
    /// Departure from the first node.
    pub depart: Seconds,
    /// Nodes driven through, the first is the start (at least two).
    pub nodes: Vec<NodeId>,
    /// Arrival at each node after the first.
    pub arrive: Vec<Seconds>,
}

impl Leg {
    /// Where and when the leg ends.
    pub fn end(&self) -> (NodeId, Seconds) {
        (
            *self.nodes.last().unwrap_or(&NodeId(0)),
            *self.arrive.last().unwrap_or(&self.depart),
        )
    }
}

/// A vehicle's planned stops from `time` on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlanChange {
    /// Epoch time of the dispatch that set the plan.
    pub time: Seconds,
    /// Vehicle.
    pub vehicle: u32,
    /// Stops in order, with planned times.
    pub stops: Vec<Stop>,
}

/// What a run's trajectories hold.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Trajectories {
    /// Legs ordered by departure, then vehicle.
    pub legs: Vec<Leg>,
    /// Plan changes in time order (vehicle order within an epoch).
    pub plans: Vec<PlanChange>,
    /// Where each vehicle stood at `start_time`.
    pub start: Vec<NodeId>,
    /// The window's start.
    pub start_time: Seconds,
    /// Seats per vehicle.
    pub capacity: u8,
    /// The network's id of each node (`NodeId` is an index into it), for the files.
    pub node_ids: Vec<i64>,
}

/// Builds [`Trajectories`] from a run's events and plans.
#[derive(Clone, Debug)]
pub struct Recorder {
    open: Vec<Option<Leg>>,
    last_plan: Vec<Vec<Stop>>,
    out: Trajectories,
}

impl Recorder {
    /// A recorder for a fleet standing at `start` at `start_time`.
    pub fn new(start: &[NodeId], start_time: Seconds, capacity: u8) -> Self {
        Recorder {
            open: vec![None; start.len()],
            last_plan: vec![Vec::new(); start.len()],
            out: Trajectories {
                start: start.to_vec(),
                start_time,
                capacity,
                ..Trajectories::default()
            },
        }
    }

    /// Takes one epoch's events (each vehicle's moves in time order).
    pub fn record_events(&mut self, events: &[Event]) {
        for e in events {
            match *e {
                Event::Move {
                    vehicle,
                    from,
                    to,
                    depart,
                    arrive,
                    load,
                    purpose,
                    ..
                } => {
                    let slot = &mut self.open[vehicle.idx()];
                    let continues = slot.as_ref().is_some_and(|l| {
                        l.end() == (from, depart) && l.load == load && l.purpose == purpose
                    });
                    if continues {
                        if let Some(l) = slot.as_mut() {
                            l.nodes.push(to);
                            l.arrive.push(arrive);
                        }
                    } else {
                        if let Some(done) = slot.take() {
                            self.out.legs.push(done);
                        }
                        *slot = Some(Leg {
                            vehicle: vehicle.0,
                            purpose,
                            load,
                            depart,
                            nodes: vec![from, to],
                            arrive: vec![arrive],
                        });
                    }
                }
                Event::Pickup { vehicle, .. } | Event::Dropoff { vehicle, .. } => {
                    if let Some(done) = self.open[vehicle.idx()].take() {
                        self.out.legs.push(done);
                    }
                }
                Event::Reject { .. } | Event::Decline { .. } => {}
            }
        }
    }

    /// Takes the fleet's planned stops after a dispatch at `time`; records the changed ones.
    pub fn record_plans(&mut self, time: Seconds, fleet: &[Vehicle]) {
        for (v, last) in fleet.iter().zip(&mut self.last_plan) {
            let stops = v.plan.iter().filter_map(|w| w.stop);
            if !stops.clone().eq(last.iter().copied()) {
                *last = stops.collect();
                self.out.plans.push(PlanChange {
                    time,
                    vehicle: v.id.0,
                    stops: last.clone(),
                });
            }
        }
    }

    /// Closes the open legs and orders them by departure, then vehicle.
    pub fn finish(mut self, net: &RoadNetwork) -> Trajectories {
        self.out.legs.extend(self.open.into_iter().flatten());
        self.out.legs.sort_by_key(|l| (l.depart, l.vehicle));
        self.out.node_ids = net.nodes().map(|n| net.external_id(n)).collect();
        self.out
    }
}

/// Seconds with millisecond resolution, as the other outputs write them (`28812.5`).
fn secs(t: Seconds) -> String {
    format!("{}", t.as_secs_f64())
}

/// `trajectories.csv` text (uncompressed).
pub fn legs_csv(t: &Trajectories) -> String {
    let mut s = String::from("vehicle,purpose,load,depart_s,nodes,arrive_s\n");
    for l in &t.legs {
        let purpose = match l.purpose {
            Purpose::Service => "service",
            Purpose::Rebalancing => "rebalancing",
        };
        let _ = write!(
            s,
            "{},{},{},{},",
            l.vehicle,
            purpose,
            l.load,
            secs(l.depart)
        );
        for (i, n) in l.nodes.iter().enumerate() {
            let sep = if i == 0 { "" } else { ";" };
            let _ = write!(s, "{sep}{}", t.node_ids[n.idx()]);
        }
        s.push(',');
        for (i, a) in l.arrive.iter().enumerate() {
            let sep = if i == 0 { "" } else { ";" };
            let _ = write!(s, "{sep}{}", secs(*a));
        }
        s.push('\n');
    }
    s
}

/// `vehicles.csv` text.
pub fn vehicles_csv(t: &Trajectories) -> String {
    let mut s = String::from("vehicle,capacity,start_node,start_s\n");
    for (v, n) in t.start.iter().enumerate() {
        let _ = writeln!(
            s,
            "{v},{},{},{}",
            t.capacity,
            t.node_ids[n.idx()],
            secs(t.start_time)
        );
    }
    s
}

/// `plans.csv` text (uncompressed).
pub fn plans_csv(t: &Trajectories) -> String {
    let mut s = String::from("time_s,vehicle,stops\n");
    for p in &t.plans {
        let _ = write!(s, "{},{},", secs(p.time), p.vehicle);
        for (i, st) in p.stops.iter().enumerate() {
            let kind = match st.kind {
                StopKind::Pickup => 'P',
                StopKind::Dropoff => 'D',
            };
            let sep = if i == 0 { "" } else { ";" };
            let _ = write!(
                s,
                "{sep}{kind}:{}:{}:{}",
                st.request.0,
                t.node_ids[st.node.idx()],
                secs(st.time)
            );
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use ridepool_demand::RequestId;
    use ridepool_dispatch::VehicleId;

    fn mv(v: u32, from: u32, to: u32, d: i64, a: i64, load: u8) -> Event {
        Event::Move {
            vehicle: VehicleId(v),
            from: NodeId(from),
            to: NodeId(to),
            depart: Seconds::new(d),
            arrive: Seconds::new(a),
            leg_start: Seconds::new(d),
            load,
            purpose: Purpose::Service,
        }
    }

    #[test]
    fn legs_break_at_stops_pauses_and_load_changes_and_span_epochs() {
        let mut r = Recorder::new(&[NodeId(1), NodeId(5)], Seconds::new(0), 4);
        r.record_events(&[
            mv(0, 1, 2, 0, 10, 0),
            mv(1, 5, 6, 0, 7, 0),
            mv(0, 2, 3, 10, 20, 0),
        ]);
        // Next epoch: vehicle 0 goes on without a break, then picks someone up.
        r.record_events(&[
            mv(0, 3, 4, 20, 30, 0),
            Event::Pickup {
                vehicle: VehicleId(0),
                request: RequestId(9),
                node: NodeId(4),
                time: Seconds::new(30),
            },
            mv(0, 4, 5, 30, 40, 1),
            // Vehicle 1 paused at 6 for 3 s: a new leg.
            mv(1, 6, 7, 10, 17, 0),
        ]);
        let (net, _) =
            ridepool_network::import::load("grid:3x3", &Default::default()).expect("grid");
        let t = r.finish(&net);
        let shape: Vec<(u32, i64, Vec<u32>, u8)> = t
            .legs
            .iter()
            .map(|l| {
                (
                    l.vehicle,
                    l.depart.as_secs_f64() as i64,
                    l.nodes.iter().map(|n| n.0).collect(),
                    l.load,
                )
            })
            .collect();
        assert_eq!(
            shape,
            vec![
                (0, 0, vec![1, 2, 3, 4], 0),
                (1, 0, vec![5, 6], 0),
                (1, 10, vec![6, 7], 0),
                (0, 30, vec![4, 5], 1),
            ]
        );
        assert_eq!(t.legs[0].arrive.len(), 3);
    }
}
