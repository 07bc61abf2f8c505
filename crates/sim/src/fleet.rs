//! Vehicles in motion: a vehicle follows a list of waypoints (consecutive nodes of shortest
//! paths, each with departure and arrival times) and performs the stops attached to them.
//! A vehicle between two nodes always finishes the edge it is on: re-planning starts from the
//! next node it reaches.
//!
//! Paths follow the leg rule (`ridepool_network::oracle::timed`): each leg is the shortest
//! path of the hour it departs in, timed with that hour's edges, and every waypoint records
//! when its leg started. A new route whose first stop is where the current path ends keeps
//! that path (the leg in progress keeps its times), as the planner assumed
//! ([`VehicleState::heading`]).
//!
//! With fixed times, a route's legs after its first stop are kept *pending* (one waypoint at
//! the stop, timed with the leg's travel time) until the vehicle is about to start them
//! ([`Vehicle::expand_through`]): routes change often before then (a vehicle on its way to a
//! pickup is re-planned every epoch), and on a large network the path of a long leg is what
//! committing a plan cost most. A leg's path depends only on its ends (and, with hourly
//! times, on the hour it departs in, which is why those are expanded at once), so the
//! waypoints, events and outputs are the same.

use crate::events::{Event, Purpose};
use ridepool_demand::RequestId;
use ridepool_dispatch::{Heading, Passenger, Route, Stop, StopKind, VehicleId, VehicleState};
use ridepool_network::{NodeId, Seconds, Times};
use std::collections::VecDeque;

/// One step of a vehicle's plan: reach `node` at `arrive` (having left the previous node at
/// `depart`), then perform `stop` if any. A waypoint at the node the vehicle is already at is
/// a stop with no movement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waypoint {
    /// Node reached.
    pub node: NodeId,
    /// Departure from the previous node.
    pub depart: Seconds,
    /// Arrival.
    pub arrive: Seconds,
    /// Stop performed on arrival.
    pub stop: Option<Stop>,
    /// When the leg this step belongs to started (its times are that hour's).
    pub leg_start: Seconds,
    /// A whole leg not yet expanded into its path (from the previous waypoint's node to
    /// `node`, leaving at `depart` = `leg_start`, arriving at `arrive`; it carries its stop).
    pub pending: bool,
}

/// The waypoints of a leg from `from`, leaving at `t`, to `to`: the shortest path of the hour
/// it departs in, with that hour's edge times, the last waypoint carrying `stop` (one
/// waypoint with no movement when `from` is `to`).
fn leg_waypoints(
    times: &Times<'_>,
    from: NodeId,
    mut t: Seconds,
    to: NodeId,
    stop: Option<Stop>,
) -> Vec<Waypoint> {
    let leg_start = t;
    let oracle = times.at(leg_start);
    let net = oracle.network();
    let path = oracle.path(from, to);
    if path.len() <= 1 {
        return vec![Waypoint {
            node: to,
            depart: t,
            arrive: t,
            stop,
            leg_start,
            pending: false,
        }];
    }
    let last = path.len() - 1;
    path.windows(2)
        .enumerate()
        .map(|(i, w)| {
            let dt = net
                .edge_time(w[0], w[1])
                .unwrap_or_else(|| oracle.tt(w[0], w[1]));
            let depart = t;
            t += dt;
            Waypoint {
                node: w[1],
                depart,
                arrive: t,
                stop: if i + 1 == last { stop } else { None },
                leg_start,
                pending: false,
            }
        })
        .collect()
}

/// What a request looks like to the vehicle that picks it up.
pub trait PassengerInfo {
    /// The passenger record for `r` at pickup (destination, deadline, ideal drop-off).
    fn passenger(&self, r: RequestId) -> Passenger;
}

/// A vehicle's runtime state.
#[derive(Clone, Debug)]
pub struct Vehicle {
    /// Id.
    pub id: VehicleId,
    /// Seats.
    pub capacity: u8,
    /// Last node reached.
    pub pos: NodeId,
    /// When it was reached.
    pub pos_time: Seconds,
    /// Passengers on board.
    pub onboard: Vec<Passenger>,
    /// Requests in the plan not yet picked up.
    pub assigned: Vec<RequestId>,
    /// Remaining waypoints.
    pub plan: VecDeque<Waypoint>,
    /// Whether the plan is a rebalancing trip.
    pub rebalancing: bool,
}

impl Vehicle {
    /// An idle vehicle at `node` at time `t`.
    pub fn new(id: VehicleId, capacity: u8, node: NodeId, t: Seconds) -> Self {
        Vehicle {
            id,
            capacity,
            pos: node,
            pos_time: t,
            onboard: Vec::new(),
            assigned: Vec::new(),
            plan: VecDeque::new(),
            rebalancing: false,
        }
    }

    /// Seats its passengers occupy.
    pub fn load(&self) -> u8 {
        u8::try_from(ridepool_dispatch::seats_of(&self.onboard)).unwrap_or(u8::MAX)
    }

    /// The next node it reaches and when (its current node and `now` if it is standing).
    pub fn next_node(&self, now: Seconds) -> (NodeId, Seconds) {
        match self.plan.front() {
            Some(w) if w.node != self.pos => (w.node, w.arrive),
            _ => (self.pos, now.max(self.pos_time)),
        }
    }

    /// The dispatcher's view at `now`.
    pub fn snapshot(&self, now: Seconds) -> VehicleState {
        let (node, time) = self.next_node(now);
        VehicleState {
            id: self.id,
            node,
            time,
            capacity: self.capacity,
            onboard: self.onboard.clone(),
            assigned: self.assigned.clone(),
            rebalancing: self.rebalancing && !self.plan.is_empty(),
            rebalance_target: self
                .plan
                .back()
                .filter(|_| self.rebalancing)
                .map(|w| w.node),
            heading: self.heading_waypoint().map(|k| Heading {
                node: self.plan[k].node,
                arrive: self.plan[k].arrive,
                since: self.plan[0].leg_start,
            }),
            planned: if self.rebalancing {
                Vec::new()
            } else {
                self.plan.iter().filter_map(|w| w.stop).collect()
            },
        }
    }

    /// While it is moving: the index of the waypoint its current path ends at (the first
    /// with a stop, else the last).
    fn heading_waypoint(&self) -> Option<usize> {
        let front = self.plan.front()?;
        if front.node == self.pos {
            return None;
        }
        Some(
            self.plan
                .iter()
                .position(|w| w.stop.is_some())
                .unwrap_or(self.plan.len() - 1),
        )
    }

    /// Keeps only the edge in progress (if any), dropping the rest of the plan.
    fn truncate_to_next_node(&mut self) {
        let keep = match self.plan.front() {
            Some(w) if w.node != self.pos => Some(Waypoint { stop: None, ..*w }),
            _ => None,
        };
        self.plan.clear();
        self.plan.extend(keep);
    }

    /// Where and when a leg appended now would start: the plan's end, else the vehicle.
    fn plan_end(&self, now: Seconds) -> (NodeId, Seconds) {
        match self.plan.back() {
            Some(w) => (w.node, w.arrive),
            None => (self.pos, now.max(self.pos_time)),
        }
    }

    /// Appends a leg from the plan's end to `to`: the shortest path of the hour it departs in,
    /// with that hour's edge times, the last waypoint carrying `stop`.
    fn extend_path(&mut self, times: &Times<'_>, to: NodeId, stop: Option<Stop>, now: Seconds) {
        let (from, t) = self.plan_end(now);
        let steps = leg_waypoints(times, from, t, to, stop);
        self.plan.extend(steps);
    }

    /// Appends a leg from the plan's end to `to` as one pending waypoint ([`Waypoint::pending`]),
    /// timed with the leg's travel time (which its path will take exactly).
    fn extend_pending(&mut self, times: &Times<'_>, to: NodeId, stop: Stop, now: Seconds) {
        let (from, t) = self.plan_end(now);
        self.plan.push_back(Waypoint {
            node: to,
            depart: t,
            arrive: t + times.at(t).tt(from, to),
            stop: Some(stop),
            leg_start: t,
            pending: true,
        });
    }

    /// Expands every pending leg that starts by `until` into its path (before the vehicle
    /// drives to `until`, so that it never meets a pending leg it should be driving along).
    pub fn expand_through(&mut self, times: &Times<'_>, until: Seconds) {
        let mut i = 0;
        while i < self.plan.len() {
            let w = self.plan[i];
            if w.depart > until {
                break;
            }
            if w.pending {
                let from = if i == 0 {
                    self.pos
                } else {
                    self.plan[i - 1].node
                };
                let steps = leg_waypoints(times, from, w.leg_start, w.node, w.stop);
                debug_assert_eq!(steps.last().map(|s| s.arrive), Some(w.arrive));
                let rest = self.plan.split_off(i + 1);
                self.plan.pop_back();
                i += steps.len();
                self.plan.extend(steps);
                self.plan.extend(rest);
            } else {
                i += 1;
            }
        }
    }

    /// Replaces the plan with `route` (which starts at [`Vehicle::next_node`]). A route whose
    /// stops (nodes, kinds, requests and planned times) are the plan's own keeps the plan:
    /// its legs are suffixes of shortest paths with the same times, so rebuilding them would
    /// only repeat path queries (most vehicles keep their route from one epoch to the next).
    /// A route whose first stop is where the current path ends keeps that path to it.
    pub fn set_route(
        &mut self,
        times: &Times<'_>,
        route: &Route,
        requests: &[RequestId],
        now: Seconds,
    ) {
        if self.plan_already_is(route) {
            self.assigned = requests.to_vec();
            return;
        }
        let mut stops = route.stops.iter();
        let kept_first = match (self.heading_waypoint(), route.stops.first()) {
            (Some(k), Some(first)) if self.plan[k].node == first.node => {
                // Waypoints before `k` carry no stop (it is the first with one).
                self.plan.truncate(k + 1);
                self.plan[k].stop = Some(*first);
                stops.next();
                true
            }
            _ => {
                self.truncate_to_next_node();
                false
            }
        };
        self.rebalancing = false;
        // Legs after the first stop wait, with fixed times, until the vehicle reaches them.
        for (k, s) in stops.enumerate() {
            if (kept_first || k > 0) && times.is_fixed() {
                self.extend_pending(times, s.node, *s, now);
            } else {
                self.extend_path(times, s.node, Some(*s), now);
            }
        }
        self.assigned = requests.to_vec();
    }

    /// Whether the plan already drives `route`: not rebalancing, the edge in progress carries
    /// no stop (so truncating would not move one), and the same non-empty stop sequence.
    fn plan_already_is(&self, route: &Route) -> bool {
        let front_plain = self
            .plan
            .front()
            .is_some_and(|w| w.node != self.pos && w.stop.is_none());
        !self.rebalancing
            && front_plain
            && !route.stops.is_empty()
            && self
                .plan
                .iter()
                .filter_map(|w| w.stop)
                .eq(route.stops.iter().copied())
    }

    /// Sends the (idle) vehicle to `target`.
    pub fn set_rebalance(&mut self, times: &Times<'_>, target: NodeId, now: Seconds) {
        self.truncate_to_next_node();
        self.assigned.clear();
        self.extend_path(times, target, None, now);
        self.rebalancing = true;
    }

    /// Drops every plan but the edge in progress (no trip, no passengers, no move).
    pub fn stop_after_edge(&mut self) {
        self.truncate_to_next_node();
        self.assigned.clear();
        self.rebalancing = false;
    }

    /// Moves along the plan up to and including `until`, emitting events.
    pub fn advance(&mut self, until: Seconds, info: &dyn PassengerInfo, events: &mut Vec<Event>) {
        while let Some(w) = self.plan.front().copied() {
            if w.arrive > until {
                break;
            }
            self.plan.pop_front();
            if w.node != self.pos {
                events.push(Event::Move {
                    vehicle: self.id,
                    from: self.pos,
                    to: w.node,
                    depart: w.depart,
                    arrive: w.arrive,
                    leg_start: w.leg_start,
                    load: self.load(),
                    purpose: if self.rebalancing {
                        Purpose::Rebalancing
                    } else {
                        Purpose::Service
                    },
                });
                self.pos = w.node;
            }
            self.pos_time = w.arrive;
            if let Some(s) = w.stop {
                match s.kind {
                    StopKind::Pickup => {
                        self.assigned.retain(|&r| r != s.request);
                        self.onboard.push(info.passenger(s.request));
                        events.push(Event::Pickup {
                            vehicle: self.id,
                            request: s.request,
                            node: w.node,
                            time: w.arrive,
                        });
                    }
                    StopKind::Dropoff => {
                        self.onboard.retain(|p| p.request != s.request);
                        events.push(Event::Dropoff {
                            vehicle: self.id,
                            request: s.request,
                            node: w.node,
                            time: w.arrive,
                        });
                    }
                }
            }
        }
        if self.plan.is_empty() {
            self.rebalancing = false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ridepool_network::{import, oracle, RoadNetwork, TravelTimes};

    struct Riders;
    impl PassengerInfo for Riders {
        fn passenger(&self, r: RequestId) -> Passenger {
            Passenger {
                request: r,
                destination: NodeId(0),
                deadline: Seconds::INFINITY,
                ideal_dropoff: Seconds::ZERO,
                seats: 1,
            }
        }
    }

    /// With fixed times the legs after the first stop stay pending until the vehicle is about
    /// to start them, and driving epoch by epoch (expanding before each drive) emits the same
    /// events, stop for stop and edge for edge, as the same route with every leg expanded at
    /// once (the waypoints `leg_waypoints` gives, leg after leg).
    #[test]
    fn pending_legs_drive_as_expanded_ones() {
        let (net, _) = import::load(
            "grid:6x5,block=120,speed=6,oneway=alternating,jitter=0.2,seed=3",
            &Default::default(),
        )
        .expect("grid");
        let o = oracle::build(std::sync::Arc::new(net), oracle::Backend::Matrix);
        let times = Times::fixed(o.as_ref());
        let start = Seconds::new(1_000);
        let nodes = [17u32, 4, 29, 0, 22, 9];
        let mut t = start;
        let mut from = NodeId(3);
        let stops: Vec<Stop> = nodes
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                t += o.tt(from, NodeId(n));
                from = NodeId(n);
                Stop {
                    node: NodeId(n),
                    kind: if i % 2 == 0 {
                        StopKind::Pickup
                    } else {
                        StopKind::Dropoff
                    },
                    request: RequestId(i as u32 / 2),
                    time: t,
                }
            })
            .collect();
        let route = Route {
            stops: stops.clone(),
            cost: Seconds::ZERO,
        };
        let requests = [RequestId(0), RequestId(1), RequestId(2)];
        let mut lazy = Vehicle::new(VehicleId(0), 4, NodeId(3), start);
        lazy.set_route(&times, &route, &requests, start);
        assert_eq!(
            lazy.plan.iter().filter(|w| w.pending).count(),
            nodes.len() - 1
        );
        // Every leg expanded at once, written out leg by leg.
        let mut eager = Vehicle::new(VehicleId(0), 4, NodeId(3), start);
        let (mut at, mut t) = (NodeId(3), start);
        for s in &stops {
            let steps = leg_waypoints(&times, at, t, s.node, Some(*s));
            t = steps.last().expect("a step").arrive;
            at = s.node;
            eager.plan.extend(steps);
        }
        eager.assigned = requests.to_vec();
        assert_eq!(
            lazy.plan.back().map(|w| w.arrive),
            eager.plan.back().map(|w| w.arrive)
        );
        let (mut got, mut want) = (Vec::new(), Vec::new());
        let mut until = start;
        while !eager.plan.is_empty() {
            until += Seconds::new(30);
            lazy.expand_through(&times, until);
            lazy.advance(until, &Riders, &mut got);
            eager.advance(until, &Riders, &mut want);
            assert!(
                lazy.plan.front().is_none_or(|w| !w.pending),
                "a pending leg at the front"
            );
            assert_eq!(lazy.snapshot(until).node, eager.snapshot(until).node);
        }
        assert!(lazy.plan.is_empty());
        assert_eq!(format!("{got:?}"), format!("{want:?}"));
        assert!(got.len() > 2 * nodes.len(), "{} events", got.len());
    }

    /// A 3x3 two-way grid whose hour 8 is twice as slow as every other hour.
    fn rush_at_eight() -> (RoadNetwork, TravelTimes) {
        let (net, _) =
            import::load("grid:3x3,oneway=two-way,jitter=0", &Default::default()).expect("grid");
        let slow: Vec<u32> = net.edge_times_ms().iter().map(|&t| 2 * t).collect();
        let hours = (0..24)
            .map(|h| {
                if h == 8 {
                    net.with_edge_times(slow.clone()).expect("slow")
                } else {
                    net.clone()
                }
            })
            .collect();
        let times = TravelTimes::hourly(hours, oracle::Backend::Matrix, u64::MAX).expect("times");
        (net, times)
    }

    fn at(h: i64, m: i64, s: i64) -> Seconds {
        Seconds::new(h * 3600 + m * 60 + s)
    }

    /// The leg rule at the boundary: a leg starting at 07:59:59 is driven with hour 7's times
    /// to its end, though most of it is after 08:00; one starting at 08:00:00 with hour 8's.
    #[test]
    fn a_leg_takes_the_times_of_the_hour_it_starts_in() {
        let (net, times) = rush_at_eight();
        let (a, b) = (NodeId(0), NodeId(8));
        let fast = times.oracle_for_hour(7).tt(a, b);
        let trip = |start: Seconds| {
            let view = times.view(start, start + Seconds::new(3600));
            let mut v = Vehicle::new(VehicleId(0), 4, a, start);
            v.set_rebalance(&view, b, start);
            let w: Vec<Waypoint> = v.plan.iter().copied().collect();
            assert!(w.iter().all(|w| w.leg_start == start));
            let hour = if start < at(8, 0, 0) { 7 } else { 8 };
            let hnet = times.hour_network(hour);
            for p in &w {
                let from = w
                    .iter()
                    .find(|q| q.arrive == p.depart)
                    .map_or(a, |q| q.node);
                assert_eq!(Some(p.arrive - p.depart), hnet.edge_time(from, p.node));
            }
            w.last().expect("moves").arrive - start
        };
        assert_eq!(trip(at(7, 59, 59)), fast);
        assert!(fast > Seconds::ZERO && net.num_nodes() == 9);
        assert_eq!(trip(at(8, 0, 0)).millis(), 2 * fast.millis());
    }

    /// A leg in progress keeps its times across the hour: re-planned at 08:00:10 with the same
    /// first stop, the vehicle keeps its hour-7 path (as the planner's heading says); a route
    /// to another stop starts a new leg of hour 8 at the next node.
    #[test]
    fn a_leg_in_progress_keeps_its_hour() {
        let (_, times) = rush_at_eight();
        let start = at(7, 59, 50);
        let view = times.view(start, start + Seconds::new(3600));
        let mut v = Vehicle::new(VehicleId(0), 4, NodeId(0), start);
        let stop = |node: u32, t: Seconds| Stop {
            node: NodeId(node),
            kind: StopKind::Pickup,
            request: RequestId(0),
            time: t,
        };
        let eta = start + times.oracle_for_hour(7).tt(NodeId(0), NodeId(8));
        let route = |s: Stop| Route {
            stops: vec![s],
            cost: Seconds::ZERO,
        };
        v.set_route(&view, &route(stop(8, eta)), &[RequestId(0)], start);
        let before: Vec<Waypoint> = v.plan.iter().copied().collect();
        let later = at(8, 0, 10);
        let mut events = Vec::new();
        struct NoInfo;
        impl PassengerInfo for NoInfo {
            fn passenger(&self, _: RequestId) -> Passenger {
                unreachable!("no pickup before the end")
            }
        }
        v.advance(later, &NoInfo, &mut events);
        let snap = v.snapshot(later);
        let h = snap.heading.expect("driving");
        assert_eq!((h.node, h.arrive, h.since), (NodeId(8), eta, start));
        // Same first stop: the rest of the hour-7 path, unchanged.
        let mut kept = v.clone();
        kept.set_route(&view, &route(stop(8, eta)), &[RequestId(0)], later);
        let rest: Vec<Waypoint> = before[before.len() - kept.plan.len()..].to_vec();
        assert_eq!(kept.plan.iter().copied().collect::<Vec<_>>(), rest);
        // Another first stop: a new leg from the next node, timed by hour 8.
        let mut other = v.clone();
        other.set_route(&view, &route(stop(2, later)), &[RequestId(0)], later);
        let (next, t_next) = v.next_node(later);
        let new_leg: Vec<&Waypoint> = other
            .plan
            .iter()
            .filter(|w| w.leg_start == t_next)
            .collect();
        assert!(!new_leg.is_empty() || next == NodeId(2));
        let h8 = times.hour_network(8);
        let mut from = next;
        for w in new_leg.into_iter().filter(|w| w.node != next) {
            assert_eq!(Some(w.arrive - w.depart), h8.edge_time(from, w.node));
            from = w.node;
        }
    }
}
