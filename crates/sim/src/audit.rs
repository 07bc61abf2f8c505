//! An independent auditor: it re-checks every epoch's events against the network and the
//! requests, keeping its own state (positions, loads, request outcomes). It shares no code
//! with the dispatcher or the engine beyond the event type.
//!
//! Checked: capacity never exceeded; every pickup at the origin by `t_r + Ω`, every drop-off
//! at the destination by `t_r + t*_r + Δ` from the vehicle that picked it up; every move is a
//! real edge taken at its exact time, starting where the vehicle was and not before it got
//! there (no teleporting, no time travel); each request ends exactly once, served or rejected.
//!
//! Time of day: every edge is timed by the hour its leg started in (the leg rule of
//! `ridepool_network::oracle::timed`), read from that hour's network, not from an oracle. A
//! move either continues the vehicle's current leg (same start, contiguous, no stop between)
//! or starts a new one at its own departure, which is legal only where a leg can begin: at a
//! stop just made, after the vehicle stood at the node, or at the node it reached across an
//! epoch at which it was re-planned.

use crate::events::Event;
use ridepool_demand::RequestId;
use ridepool_dispatch::{ServiceLimits, VehicleId};
use ridepool_network::oracle::hour_of;
use ridepool_network::{NodeId, Seconds, TravelTimes};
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
    /// Seats the party occupies.
    pub seats: u8,
}

#[derive(Clone, Copy, Debug, Default)]
struct Outcome {
    picked: Option<(VehicleId, Seconds)>,
    dropped: Option<Seconds>,
    rejected: Option<Seconds>,
    declined: Option<Seconds>,
}

/// The auditor.
pub struct Auditor<'a> {
    times: &'a TravelTimes,
    requests: Vec<AuditRequest>,
    limits: ServiceLimits,
    capacity: Vec<u8>,
    pos: Vec<(NodeId, Seconds)>,
    onboard: Vec<Vec<RequestId>>,
    /// Per vehicle: its leg in progress (start, departure of its last move), if any.
    leg: Vec<Option<(Seconds, Seconds)>>,
    /// Epochs at which plans were made, ascending.
    planned: Vec<Seconds>,
    outcome: Vec<Outcome>,
    counts: BTreeMap<Violation, u64>,
    first: Vec<String>,
}

impl<'a> Auditor<'a> {
    /// An auditor for `requests` (indexed by request id) and a fleet starting at `start`.
    pub fn new(
        times: &'a TravelTimes,
        requests: Vec<AuditRequest>,
        limits: ServiceLimits,
        fleet: &[(NodeId, u8)],
        t0: Seconds,
    ) -> Self {
        Auditor {
            times,
            leg: vec![None; fleet.len()],
            planned: Vec::new(),
            outcome: vec![Outcome::default(); requests.len()],
            requests,
            limits,
            capacity: fleet.iter().map(|f| f.1).collect(),
            pos: fleet.iter().map(|f| (f.0, t0)).collect(),
            onboard: vec![Vec::new(); fleet.len()],
            counts: BTreeMap::new(),
            first: Vec::new(),
        }
    }

    /// Seats the passengers on board vehicle index `v` occupy.
    fn seats_taken(&self, v: usize) -> u32 {
        self.onboard[v]
            .iter()
            .map(|r| u32::from(self.requests[r.idx()].seats))
            .sum()
    }

    /// A request submitted live (it takes the next id).
    pub fn add_request(&mut self, r: AuditRequest) {
        self.requests.push(r);
        self.outcome.push(Outcome::default());
    }

    /// A vehicle that joins the fleet at `node` at time `t` (it takes the next id).
    pub fn add_vehicle(&mut self, node: NodeId, capacity: u8, t: Seconds) {
        self.capacity.push(capacity);
        self.pos.push((node, t));
        self.onboard.push(Vec::new());
        self.leg.push(None);
    }

    /// Plans were made at epoch `t` (re-routed legs may start at the node a vehicle reaches
    /// across it).
    pub fn planned_at(&mut self, t: Seconds) {
        if self.planned.last().is_none_or(|&p| p < t) {
            self.planned.push(t);
        }
    }

    /// A vehicle reported at `node` at time `t` (live use): its position is a fact, not a
    /// movement to check.
    pub fn relocate(&mut self, v: VehicleId, node: NodeId, t: Seconds) {
        if let Some(p) = self.pos.get_mut(v.idx()) {
            *p = (node, t);
            self.leg[v.idx()] = None;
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
            match *e {
                Event::Move {
                    vehicle,
                    from,
                    to,
                    depart,
                    arrive,
                    leg_start,
                    load,
                    ..
                } => self.check_move(vehicle, from, to, (depart, arrive), leg_start, load),
                Event::Pickup {
                    vehicle,
                    request,
                    node,
                    time,
                } => self.check_pickup(vehicle, request, node, time),
                Event::Dropoff {
                    vehicle,
                    request,
                    node,
                    time,
                } => self.check_dropoff(vehicle, request, node, time),
                Event::Reject { request, time } => self.check_reject(request, time),
                Event::Decline { request, time } => self.check_decline(request, time),
            }
        }
    }

    /// The request's facts, or a flag if the id is not one of the run's.
    fn known(&mut self, request: RequestId, what: &str) -> Option<AuditRequest> {
        let r = self.requests.get(request.idx()).copied();
        if r.is_none() {
            self.flag(
                Violation::Inconsistent,
                format!("{what} of unknown {request}"),
            );
        }
        r
    }

    /// A move starts where the vehicle is, not before it got there, is a real edge taken at
    /// its exact time, and reports the load the auditor counts.
    fn check_move(
        &mut self,
        vehicle: VehicleId,
        from: NodeId,
        to: NodeId,
        (depart, arrive): (Seconds, Seconds),
        leg_start: Seconds,
        load: u8,
    ) {
        let v = vehicle.idx();
        let (at, since) = self.pos[v];
        self.check_leg(vehicle, leg_start, depart, since);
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
        let hour = hour_of(leg_start);
        match self.times.hour_network(hour).edge_time(from, to) {
            Some(t) if arrive - depart == t => {}
            Some(t) => self.flag(
                Violation::Teleport,
                format!(
                    "{vehicle} takes {} s on edge {from}->{to} of {t} s (hour {hour}, its leg \
                     started at {leg_start})",
                    arrive - depart
                ),
            ),
            None => self.flag(
                Violation::Teleport,
                format!("{vehicle} moves {from}->{to}: no such edge"),
            ),
        }
        let seats = self.seats_taken(v);
        if u32::from(load) != seats {
            self.flag(
                Violation::Inconsistent,
                format!("{vehicle} reports load {load}, carries {seats} seats"),
            );
        }
        self.pos[v] = (to, arrive);
    }

    /// A move continues the current leg or starts one where a leg can begin (module docs): with
    /// no leg in progress (after a stop, at the start), after standing at the node, or where an
    /// epoch's re-planning fell within the move that reached the node.
    fn check_leg(&mut self, vehicle: VehicleId, start: Seconds, depart: Seconds, since: Seconds) {
        let v = vehicle.idx();
        let continues = self.leg[v].is_some_and(|(s, _)| s == start);
        let may_begin = start == depart
            && (self.leg[v].is_none()
                || depart > since
                || self.leg[v].is_some_and(|(_, prev)| {
                    let i = self.planned.partition_point(|&p| p < prev);
                    self.planned.get(i).is_some_and(|&p| p <= depart)
                }));
        if !continues && !may_begin {
            self.flag(
                Violation::Teleport,
                format!(
                    "{vehicle} departs at {depart} on a leg said to start at {start}: neither \
                     its leg in progress nor a leg that can begin here"
                ),
            );
        }
        self.leg[v] = Some((start, depart));
    }

    /// A pickup happens at the origin, where the vehicle is, within `[t_r, t_r + Ω]`, once,
    /// never after a rejection, and within the vehicle's seats.
    fn check_pickup(
        &mut self,
        vehicle: VehicleId,
        request: RequestId,
        node: NodeId,
        time: Seconds,
    ) {
        let v = vehicle.idx();
        let Some(r) = self.known(request, "pickup") else {
            return;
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
        let omega = self.limits.max_wait;
        if time < r.time || time > r.time + omega {
            self.flag(
                Violation::Wait,
                format!(
                    "{request} picked up at {time}, requested {} (Ω {omega})",
                    r.time
                ),
            );
        }
        let o = &mut self.outcome[request.idx()];
        if o.picked.is_some() || o.rejected.is_some() || o.declined.is_some() {
            return self.flag(
                Violation::Inconsistent,
                format!("{request} picked up twice or after rejection or decline"),
            );
        }
        o.picked = Some((vehicle, time));
        self.leg[v] = None;
        self.onboard[v].push(request);
        let seats = self.seats_taken(v);
        if seats > u32::from(self.capacity[v]) {
            self.flag(
                Violation::Capacity,
                format!(
                    "{vehicle} carries parties of {seats} seats > {}",
                    self.capacity[v]
                ),
            );
        }
    }

    /// A drop-off happens at the destination, from the vehicle that carries the request, by
    /// `t_r + t*_r + Δ`, once.
    fn check_dropoff(
        &mut self,
        vehicle: VehicleId,
        request: RequestId,
        node: NodeId,
        time: Seconds,
    ) {
        let v = vehicle.idx();
        let Some(r) = self.known(request, "drop-off") else {
            return;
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
        self.leg[v] = None;
        let deadline = r.time + r.direct + self.limits.max_delay;
        if time > deadline {
            self.flag(
                Violation::Delay,
                format!("{request} dropped at {time}, deadline {deadline}"),
            );
        }
        let o = &mut self.outcome[request.idx()];
        if o.dropped.is_some() {
            return self.flag(Violation::Inconsistent, format!("{request} dropped twice"));
        }
        o.dropped = Some(time);
    }

    /// A rejection comes after the pickup deadline, for a request never picked up, once.
    fn check_reject(&mut self, request: RequestId, time: Seconds) {
        let Some(r) = self.known(request, "rejection") else {
            return;
        };
        let o = &mut self.outcome[request.idx()];
        if o.picked.is_some() || o.rejected.is_some() || o.declined.is_some() {
            return self.flag(
                Violation::Outcome,
                format!("{request} rejected after pickup, decline or twice"),
            );
        }
        o.rejected = Some(time);
        if time <= r.time + self.limits.max_wait {
            self.flag(
                Violation::Outcome,
                format!("{request} rejected at {time} before its pickup deadline"),
            );
        }
    }

    /// A request declined on arrival: not before its time, and it must never be seen again.
    fn check_decline(&mut self, request: RequestId, time: Seconds) {
        let Some(r) = self.known(request, "decline") else {
            return;
        };
        let o = &mut self.outcome[request.idx()];
        if o.picked.is_some() || o.rejected.is_some() || o.declined.is_some() {
            return self.flag(
                Violation::Outcome,
                format!("{request} declined after pickup, rejection or twice"),
            );
        }
        o.declined = Some(time);
        if time < r.time {
            self.flag(
                Violation::Outcome,
                format!("{request} declined at {time} before it was requested"),
            );
        }
    }

    /// End-of-run check: every request served (picked and dropped), rejected or declined,
    /// exactly one of them.
    pub fn finish(&mut self) {
        for i in 0..self.outcome.len() {
            let o = self.outcome[i];
            let served = o.picked.is_some() && o.dropped.is_some();
            let ends = served as u8 + o.rejected.is_some() as u8 + o.declined.is_some() as u8;
            let ok = ends == 1 && !(o.picked.is_some() && o.dropped.is_none());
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

#[cfg(test)]
mod tests {
    use super::*;
    use ridepool_network::{import, oracle, RoadNetwork};
    use std::sync::Arc;

    /// A 3x3 two-way grid; one request from node 0 to node 2 at t = 100 s; one vehicle at 0.
    fn setup() -> (RoadNetwork, AuditRequest) {
        let (net, _) =
            import::load("grid:3x3,oneway=two-way,jitter=0", &Default::default()).expect("grid");
        let r = AuditRequest {
            origin: NodeId(0),
            destination: NodeId(2),
            time: Seconds::new(100),
            direct: Seconds::from_millis(2 * 18_750),
            seats: 1,
        };
        (net, r)
    }

    fn mv(net: &RoadNetwork, a: u32, b: u32, depart: Seconds, load: u8) -> (Event, Seconds) {
        mv_leg(net, a, b, depart, depart, load)
    }

    /// A move on a leg that started at `leg_start`.
    fn mv_leg(
        net: &RoadNetwork,
        a: u32,
        b: u32,
        depart: Seconds,
        leg_start: Seconds,
        load: u8,
    ) -> (Event, Seconds) {
        let t = net.edge_time(NodeId(a), NodeId(b)).expect("edge");
        let e = Event::Move {
            vehicle: VehicleId(0),
            from: NodeId(a),
            to: NodeId(b),
            depart,
            arrive: depart + t,
            leg_start,
            load,
            purpose: crate::events::Purpose::Service,
        };
        (e, depart + t)
    }

    /// A clean trip: pickup at 0 at 110 s, drive 0→1→2, drop at 2.
    fn clean(net: &RoadNetwork) -> Vec<Event> {
        let t0 = Seconds::new(110);
        let pick = Event::Pickup {
            vehicle: VehicleId(0),
            request: RequestId(0),
            node: NodeId(0),
            time: t0,
        };
        let (m1, t1) = mv(net, 0, 1, t0, 1);
        let (m2, t2) = mv_leg(net, 1, 2, t1, t0, 1);
        let drop = Event::Dropoff {
            vehicle: VehicleId(0),
            request: RequestId(0),
            node: NodeId(2),
            time: t2,
        };
        vec![pick, m1, m2, drop]
    }

    fn audit(
        net: &RoadNetwork,
        r: AuditRequest,
        cap: u8,
        events: &[Event],
    ) -> BTreeMap<Violation, u64> {
        let times = TravelTimes::fixed(oracle::build(
            Arc::new(net.clone()),
            oracle::Backend::Matrix,
        ));
        audit_with(&times, r, cap, events)
    }

    /// An auditor of request `r` (Ω/Δ 300/600 s) and one vehicle of `cap` seats at node 0.
    fn auditor(times: &TravelTimes, r: AuditRequest, cap: u8) -> Auditor<'_> {
        Auditor::new(
            times,
            vec![r],
            ServiceLimits {
                max_wait: Seconds::new(300),
                max_delay: Seconds::new(600),
            },
            &[(NodeId(0), cap)],
            Seconds::ZERO,
        )
    }

    fn audit_with(
        times: &TravelTimes,
        r: AuditRequest,
        cap: u8,
        events: &[Event],
    ) -> BTreeMap<Violation, u64> {
        let mut a = auditor(times, r, cap);
        a.check(events);
        a.finish();
        a.counts().clone()
    }

    #[test]
    fn clean_trace_passes() {
        let (net, r) = setup();
        assert!(audit(&net, r, 1, &clean(&net)).is_empty());
    }

    /// A party counts its seats: three in a 4-seat vehicle is fine, in a 2-seat vehicle a
    /// capacity violation; a move must report the seats on board, not the passengers.
    #[test]
    fn parties_count_their_seats() {
        let (net, r) = setup();
        let party = AuditRequest { seats: 3, ..r };
        let seats_moves = |load| {
            let mut ev = clean(&net);
            for e in &mut ev {
                if let Event::Move { load: l, .. } = e {
                    *l = load;
                }
            }
            ev
        };
        assert!(audit(&net, party, 4, &seats_moves(3)).is_empty());
        let small = audit(&net, party, 2, &seats_moves(3));
        assert_eq!(small.get(&Violation::Capacity), Some(&1), "{small:?}");
        let miscounted = audit(&net, party, 4, &seats_moves(1));
        assert_eq!(
            miscounted.get(&Violation::Inconsistent),
            Some(&2),
            "{miscounted:?}"
        );
    }

    #[test]
    fn catches_each_kind() {
        let (net, r) = setup();
        let has = |c: &BTreeMap<Violation, u64>, v| c.get(&v).copied().unwrap_or(0) > 0;
        // Capacity: a zero-seat vehicle.
        assert!(has(&audit(&net, r, 0, &clean(&net)), Violation::Capacity));
        // Wait: pickup after t_r + Ω.
        let mut ev = clean(&net);
        let late = Seconds::new(100 + 301);
        ev[0] = Event::Pickup {
            vehicle: VehicleId(0),
            request: RequestId(0),
            node: NodeId(0),
            time: late,
        };
        let (m1, t1) = mv(&net, 0, 1, late, 1);
        let (m2, t2) = mv_leg(&net, 1, 2, t1, late, 1);
        ev[1] = m1;
        ev[2] = m2;
        ev[3] = Event::Dropoff {
            vehicle: VehicleId(0),
            request: RequestId(0),
            node: NodeId(2),
            time: t2,
        };
        assert!(has(&audit(&net, r, 1, &ev), Violation::Wait));
        // Delay: drop-off after t_r + t* + Δ (a long wait at node 2 before dropping).
        let mut ev = clean(&net);
        ev[3] = Event::Dropoff {
            vehicle: VehicleId(0),
            request: RequestId(0),
            node: NodeId(2),
            time: Seconds::new(100 + 38 + 601),
        };
        assert!(has(&audit(&net, r, 1, &ev), Violation::Delay));
        // Teleport: a move 0→2 is not an edge; a move at the wrong speed; from the wrong node.
        let mut ev = clean(&net);
        ev[1] = Event::Move {
            vehicle: VehicleId(0),
            from: NodeId(0),
            to: NodeId(2),
            depart: Seconds::new(110),
            arrive: Seconds::new(120),
            leg_start: Seconds::new(110),
            load: 1,
            purpose: crate::events::Purpose::Service,
        };
        assert!(has(&audit(&net, r, 1, &ev), Violation::Teleport));
        let mut ev = clean(&net);
        if let Event::Move { ref mut arrive, .. } = ev[1] {
            *arrive -= Seconds::new(1);
        }
        assert!(has(&audit(&net, r, 1, &ev), Violation::Teleport));
        let ev2 = vec![mv(&net, 4, 5, Seconds::new(0), 0).0];
        assert!(has(&audit(&net, r, 1, &ev2), Violation::Teleport));
        // Outcome: never ended; and rejected after being served.
        assert!(has(&audit(&net, r, 1, &[]), Violation::Outcome));
        let mut ev = clean(&net);
        ev.push(Event::Reject {
            request: RequestId(0),
            time: Seconds::new(1000),
        });
        assert!(has(&audit(&net, r, 1, &ev), Violation::Outcome));
        // Rejected before its deadline.
        assert!(has(
            &audit(
                &net,
                r,
                1,
                &[Event::Reject {
                    request: RequestId(0),
                    time: Seconds::new(150)
                }]
            ),
            Violation::Outcome
        ));
        // Inconsistent: drop-off at the wrong node.
        let mut ev = clean(&net);
        ev[3] = Event::Dropoff {
            vehicle: VehicleId(0),
            request: RequestId(0),
            node: NodeId(1),
            time: Seconds::new(200),
        };
        assert!(has(&audit(&net, r, 1, &ev), Violation::Inconsistent));
    }

    /// Hourly times: hour 0 as the grid, hour 1 twice as slow. A trip whose leg starts at
    /// 3,590 s (hour 0) keeps hour 0's times after 3,600 s; the same trip with the second edge
    /// timed by hour 1, or a leg claimed to start in hour 1 in the middle of the hour-0 leg,
    /// is caught.
    #[test]
    fn edges_are_timed_by_the_hour_their_leg_started_in() {
        let (net, _) =
            import::load("grid:3x3,oneway=two-way,jitter=0", &Default::default()).expect("grid");
        let slow: Vec<u32> = net.edge_times_ms().iter().map(|&t| 2 * t).collect();
        let hours: Vec<RoadNetwork> = (0..24)
            .map(|h| {
                if h == 0 {
                    net.clone()
                } else {
                    net.with_edge_times(slow.clone()).expect("slow")
                }
            })
            .collect();
        let slow_net = hours[1].clone();
        let times = TravelTimes::hourly(hours, oracle::Backend::Matrix, u64::MAX).expect("times");
        let r = AuditRequest {
            origin: NodeId(0),
            destination: NodeId(2),
            time: Seconds::new(3_500),
            direct: Seconds::from_millis(2 * 18_750),
            seats: 1,
        };
        let t0 = Seconds::new(3_590);
        let trip = |second: (Event, Seconds)| {
            let (m1, _) = mv_leg(&net, 0, 1, t0, t0, 1);
            let (m2, t2) = second;
            vec![
                Event::Pickup {
                    vehicle: VehicleId(0),
                    request: RequestId(0),
                    node: NodeId(0),
                    time: t0,
                },
                m1,
                m2,
                Event::Dropoff {
                    vehicle: VehicleId(0),
                    request: RequestId(0),
                    node: NodeId(2),
                    time: t2,
                },
            ]
        };
        let t1 = t0 + net.edge_time(NodeId(0), NodeId(1)).expect("edge");
        assert!(
            t1 > Seconds::new(3_600),
            "the second edge departs in hour 1"
        );
        let ok = trip(mv_leg(&net, 1, 2, t1, t0, 1));
        assert!(audit_with(&times, r, 1, &ok).is_empty());
        let wrong_hour = trip(mv_leg(&slow_net, 1, 2, t1, t0, 1));
        let c = audit_with(&times, r, 1, &wrong_hour);
        assert_eq!(c.get(&Violation::Teleport), Some(&1), "{c:?}");
        let claimed = trip(mv_leg(&slow_net, 1, 2, t1, Seconds::new(3_600), 1));
        let c = audit_with(&times, r, 1, &claimed);
        assert_eq!(c.get(&Violation::Teleport), Some(&1), "{c:?}");
        // A new leg does begin where the vehicle was re-planned: with an epoch at 3,600 s
        // inside the first move, the second edge may start a leg of hour 1.
        let mut a = auditor(&times, r, 1);
        a.planned_at(Seconds::new(3_600));
        a.check(&trip(mv_leg(&slow_net, 1, 2, t1, t1, 1)));
        a.finish();
        assert!(a.counts().is_empty(), "{:?}", a.counts());
    }
}
