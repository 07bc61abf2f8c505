//! An independent auditor: it re-checks every epoch's events against the network and the
//! requests, keeping its own state (positions, loads, request outcomes). It shares no code
//! with the dispatcher or the engine beyond the event type.
//!
//! Checked: capacity never exceeded; every pickup at the origin by `t_r + Ω`, every drop-off
//! at the destination by `t_r + t*_r + Δ` from the vehicle that picked it up; every move is a
//! real edge taken at its exact time, starting where the vehicle was and not before it got
//! there (no teleporting, no time travel); each request ends exactly once, served or rejected.

use crate::events::Event;
use ridepool_demand::RequestId;
use ridepool_dispatch::VehicleId;
use ridepool_network::{NodeId, RoadNetwork, Seconds};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Kinds of violation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Violation {
    /// More passengers than seats.
    Capacity,
    /// Pickup after `t_r + Ω` (or before `t_r`).
    Wait,
    /// Drop-off after `t_r + t*_r + Δ`.
    Delay,
    /// A move that is not an edge, not at its time, or not from where the vehicle was.
    Teleport,
    /// Pickup/drop-off at the wrong node or by the wrong vehicle, double pickup, etc.
    Inconsistent,
    /// A request that did not end exactly once (served or rejected).
    Outcome,
}

/// What the auditor knows of a request.
#[derive(Clone, Copy, Debug)]
pub struct AuditRequest {
    /// Origin.
    pub origin: NodeId,
    /// Destination.
    pub destination: NodeId,
    /// `t_r`.
    pub time: Seconds,
    /// `t*_r`.
    pub direct: Seconds,
}

#[derive(Clone, Copy, Debug, Default)]
struct Outcome {
    picked: Option<(VehicleId, Seconds)>,
    dropped: Option<Seconds>,
    rejected: Option<Seconds>,
}

/// The auditor.
pub struct Auditor<'a> {
    net: &'a RoadNetwork,
    requests: Vec<AuditRequest>,
    omega: Seconds,
    delta: Seconds,
    capacity: Vec<u8>,
    pos: Vec<(NodeId, Seconds)>,
    onboard: Vec<Vec<RequestId>>,
    outcome: Vec<Outcome>,
    counts: BTreeMap<Violation, u64>,
    first: Vec<String>,
}

impl<'a> Auditor<'a> {
    /// An auditor for `requests` (indexed by request id) and a fleet starting at `start`.
    pub fn new(
        net: &'a RoadNetwork,
        requests: Vec<AuditRequest>,
        omega: Seconds,
        delta: Seconds,
        fleet: &[(NodeId, u8)],
        t0: Seconds,
    ) -> Self {
        Auditor {
            net,
            outcome: vec![Outcome::default(); requests.len()],
            requests,
            omega,
            delta,
            capacity: fleet.iter().map(|f| f.1).collect(),
            pos: fleet.iter().map(|f| (f.0, t0)).collect(),
            onboard: vec![Vec::new(); fleet.len()],
            counts: BTreeMap::new(),
            first: Vec::new(),
        }
    }

    fn flag(&mut self, v: Violation, msg: String) {
        *self.counts.entry(v).or_default() += 1;
        if self.first.len() < 20 {
            self.first.push(msg);
        }
    }

    /// Checks one epoch's events (in the order they happened per vehicle).
    pub fn check(&mut self, events: &[Event]) {
        for e in events {
            self.check_one(e);
        }
    }

    fn check_one(&mut self, e: &Event) {
        match *e {
            Event::Move {
                vehicle,
                from,
                to,
                depart,
                arrive,
                load,
                ..
            } => {
                let v = vehicle.idx();
                let (at, since) = self.pos[v];
                if from != at {
                    self.flag(
                        Violation::Teleport,
                        format!("{vehicle} moves from {from} but is at {at}"),
                    );
                }
                if depart < since {
                    self.flag(
                        Violation::Teleport,
                        format!("{vehicle} departs {from} at {depart} before arriving at {since}"),
                    );
                }
                match self.net.edge_time(from, to) {
                    Some(t) if arrive - depart == t => {}
                    Some(t) => self.flag(
                        Violation::Teleport,
                        format!(
                            "{vehicle} takes {} s on edge {from}->{to} of {t} s",
                            arrive - depart
                        ),
                    ),
                    None => self.flag(
                        Violation::Teleport,
                        format!("{vehicle} moves {from}->{to}: no such edge"),
                    ),
                }
                if load as usize != self.onboard[v].len() {
                    self.flag(
                        Violation::Inconsistent,
                        format!(
                            "{vehicle} reports load {load}, has {}",
                            self.onboard[v].len()
                        ),
                    );
                }
                self.pos[v] = (to, arrive);
            }
            Event::Pickup {
                vehicle,
                request,
                node,
                time,
            } => {
                let v = vehicle.idx();
                let Some(r) = self.requests.get(request.idx()).copied() else {
                    return self.flag(
                        Violation::Inconsistent,
                        format!("pickup of unknown {request}"),
                    );
                };
                if self.pos[v].0 != node || node != r.origin {
                    self.flag(
                        Violation::Inconsistent,
                        format!(
                            "{request} picked up at {node}, origin {}, {vehicle} at {}",
                            r.origin, self.pos[v].0
                        ),
                    );
                }
                if time < r.time || time > r.time + self.omega {
                    self.flag(
                        Violation::Wait,
                        format!(
                            "{request} picked up at {time}, requested {} (Ω {})",
                            r.time, self.omega
                        ),
                    );
                }
                let o = &mut self.outcome[request.idx()];
                if o.picked.is_some() || o.rejected.is_some() {
                    return self.flag(
                        Violation::Inconsistent,
                        format!("{request} picked up twice or after rejection"),
                    );
                }
                o.picked = Some((vehicle, time));
                self.onboard[v].push(request);
                if self.onboard[v].len() > self.capacity[v] as usize {
                    self.flag(
                        Violation::Capacity,
                        format!(
                            "{vehicle} carries {} > {}",
                            self.onboard[v].len(),
                            self.capacity[v]
                        ),
                    );
                }
            }
            Event::Dropoff {
                vehicle,
                request,
                node,
                time,
            } => {
                let v = vehicle.idx();
                let Some(r) = self.requests.get(request.idx()).copied() else {
                    return self.flag(
                        Violation::Inconsistent,
                        format!("drop-off of unknown {request}"),
                    );
                };
                if self.pos[v].0 != node || node != r.destination {
                    self.flag(
                        Violation::Inconsistent,
                        format!("{request} dropped at {node}, destination {}", r.destination),
                    );
                }
                if !self.onboard[v].contains(&request) {
                    return self.flag(
                        Violation::Inconsistent,
                        format!("{request} dropped by {vehicle} that does not carry it"),
                    );
                }
                self.onboard[v].retain(|&x| x != request);
                if time > r.time + r.direct + self.delta {
                    self.flag(
                        Violation::Delay,
                        format!(
                            "{request} dropped at {time}, deadline {}",
                            r.time + r.direct + self.delta
                        ),
                    );
                }
                let o = &mut self.outcome[request.idx()];
                if o.dropped.is_some() {
                    return self.flag(Violation::Inconsistent, format!("{request} dropped twice"));
                }
                o.dropped = Some(time);
            }
            Event::Reject { request, time } => {
                let Some(r) = self.requests.get(request.idx()).copied() else {
                    return self.flag(
                        Violation::Inconsistent,
                        format!("rejection of unknown {request}"),
                    );
                };
                let o = &mut self.outcome[request.idx()];
                if o.picked.is_some() || o.rejected.is_some() {
                    return self.flag(
                        Violation::Outcome,
                        format!("{request} rejected after pickup or twice"),
                    );
                }
                o.rejected = Some(time);
                if time <= r.time + self.omega {
                    self.flag(
                        Violation::Outcome,
                        format!("{request} rejected at {time} before its pickup deadline"),
                    );
                }
            }
        }
    }

    /// End-of-run check: every request served (picked and dropped) or rejected, exactly once.
    pub fn finish(&mut self) {
        for i in 0..self.outcome.len() {
            let o = self.outcome[i];
            let served = o.picked.is_some() && o.dropped.is_some();
            let ok = served ^ o.rejected.is_some() && !(o.picked.is_some() && o.dropped.is_none());
            if !ok {
                self.flag(Violation::Outcome, format!("r{i} ended as {o:?}"));
            }
        }
    }

    /// Violations counted so far, by kind.
    pub fn counts(&self) -> &BTreeMap<Violation, u64> {
        &self.counts
    }
    /// Total violations.
    pub fn total(&self) -> u64 {
        self.counts.values().sum()
    }
    /// The first few violation messages.
    pub fn messages(&self) -> &[String] {
        &self.first
    }
}
