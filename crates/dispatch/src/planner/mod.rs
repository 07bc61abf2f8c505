//! The route planner: a generalized pickup-and-delivery problem with time windows and capacity.
//!
//! Given a vehicle (next node, time, passengers, capacity) and a set of requests, find the
//! cheapest feasible stop order, cost = Σ total delay of everyone dropped off. Constraints:
//! pickup by `t_r + Ω`, drop-off by `t_r + t*_r + Δ`, load ≤ capacity throughout, where the
//! load counts seats (a party of three takes three).
//!
//! Up to [`PlannerConfig::exhaustive_max_stops`] stops the search is exhaustive
//! ([`exhaustive`]: depth-first with cost bound); the deadline checks are a strategy
//! ([`Pruning`]): PNAS-style at arrival, or the paper's look-ahead ("proactive constraint
//! checks"), which prunes only
//! branches without any feasible completion and so returns the same route. Beyond that the
//! [`insertion`] heuristic inserts requests one by one; for the trip a vehicle is driving
//! (its passengers and assigned requests) its own order is kept where the heuristic's is
//! not feasible or costlier (`kept_order`), so that trip is never lost.
//!
//! Travel times follow the leg rule of `ridepool_network::oracle::timed`: a leg takes the
//! times of the hour it departs in ([`leg`]); the first leg of a route to where the vehicle's
//! current path ends keeps that path ([`first_leg`]). A drop-off's cost is its delay
//! `max(0, t − (t_r + t*_r))`: with hourly times a trip can beat the direct time of its
//! request's hour (traffic eased), and such a drop-off costs nothing rather than a negative
//! amount, so costs only grow along a route and the search's cost bound stays exact.

pub mod exhaustive;
pub mod insertion;
mod relaxed;

use crate::config::{PlannerConfig, Pruning};
use crate::route::{Route, Stop, StopKind};
use crate::snapshot::{PoolRequest, VehicleState};
use ridepool_demand::RequestId;
use ridepool_network::{NodeId, Seconds, Times};

/// Most stops one route may have (bitmask width).
pub const MAX_STOPS: usize = 32;

thread_local! {
    /// Each thread's stop list, reused by its plans ([`Planner::with_order`]).
    static SPECS: std::cell::RefCell<Vec<Spec>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// One stop to be placed, with everything the search needs about it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Spec {
    pub node: NodeId,
    /// Latest arrival at this stop.
    pub deadline: Seconds,
    pub pickup: bool,
    /// Bit mask of the stops that must come first (the pickup, for a drop-off).
    pub requires: u32,
    /// For drop-offs: `t_r + t*_r`.
    pub ideal: Seconds,
    /// For pickups: `t*_r` and the drop-off deadline (for look-ahead bounds).
    pub direct: Seconds,
    pub dropoff_deadline: Seconds,
    pub request: RequestId,
    /// Seats taken at a pickup and freed at the drop-off.
    pub seats: u8,
}

/// Time of a leg from `from` to `to` departing at `depart`: the shortest time of the hour it
/// departs in.
#[inline]
pub(crate) fn leg(times: &Times<'_>, from: NodeId, to: NodeId, depart: Seconds) -> Seconds {
    times.at(depart).tt(from, to)
}

/// Time of a route's first leg, from the vehicle to `to`: along the path it is driving when
/// that path ends at `to` (a leg in progress keeps its times), else a new leg from its next
/// node departing when it gets there.
#[inline]
pub(crate) fn first_leg(times: &Times<'_>, v: &VehicleState, to: NodeId) -> Seconds {
    match v.heading {
        Some(h) if h.node == to => h.arrive - v.time,
        _ => leg(times, v.node, to, v.time),
    }
}

/// Time of leg `k` of a route (from `from`, departing at `depart`, to `to`): the first leg
/// by [`first_leg`], every later one by [`leg`].
#[inline]
pub(crate) fn route_leg(
    times: &Times<'_>,
    v: &VehicleState,
    k: usize,
    (from, to): (NodeId, NodeId),
    depart: Seconds,
) -> Seconds {
    if k == 0 {
        first_leg(times, v, to)
    } else {
        leg(times, from, to, depart)
    }
}

/// The delay a drop-off at `t` counts for a passenger whose ideal drop-off is `ideal`.
#[inline]
pub(crate) fn delay(t: Seconds, ideal: Seconds) -> Seconds {
    (t - ideal).max(Seconds::ZERO)
}

/// Builds the stop list: passengers' drop-offs first, then each request's pickup and drop-off.
/// A pickup's `direct` is a lower bound of its ride (the look-ahead's): `t*_r` with fixed
/// times, the lower metric's time with hourly ones.
pub(crate) fn specs(
    times: &Times<'_>,
    v: &VehicleState,
    reqs: &[&PoolRequest],
) -> Option<Vec<Spec>> {
    let mut s = Vec::new();
    fill_specs(&mut s, times, v, reqs).then_some(s)
}

/// [`specs`] into `s` (cleared first); `false` where there would be more than
/// [`MAX_STOPS`] stops.
pub(crate) fn fill_specs(
    s: &mut Vec<Spec>,
    times: &Times<'_>,
    v: &VehicleState,
    reqs: &[&PoolRequest],
) -> bool {
    s.clear();
    let n = v.onboard.len() + 2 * reqs.len();
    if n > MAX_STOPS {
        return false;
    }
    s.reserve(n);
    for p in &v.onboard {
        s.push(Spec {
            node: p.destination,
            deadline: p.deadline,
            pickup: false,
            requires: 0,
            ideal: p.ideal_dropoff,
            direct: Seconds::ZERO,
            dropoff_deadline: p.deadline,
            request: p.request,
            seats: p.seats,
        });
    }
    for r in reqs {
        let pi = s.len();
        s.push(Spec {
            node: r.origin,
            deadline: r.pickup_deadline,
            pickup: true,
            requires: 0,
            ideal: Seconds::ZERO,
            direct: if times.is_fixed() {
                r.direct
            } else {
                times.lower().tt(r.origin, r.destination)
            },
            dropoff_deadline: r.dropoff_deadline,
            request: r.id,
            seats: r.seats,
        });
        s.push(Spec {
            node: r.destination,
            deadline: r.dropoff_deadline,
            pickup: false,
            requires: 1 << pi,
            ideal: r.ideal_dropoff(),
            direct: Seconds::ZERO,
            dropoff_deadline: r.dropoff_deadline,
            request: r.id,
            seats: r.seats,
        });
    }
    true
}

/// Materialises a stop order into a [`Route`] with arrival times.
pub(crate) fn materialise(
    times: &Times<'_>,
    v: &VehicleState,
    specs: &[Spec],
    order: &[u8],
) -> Route {
    let mut node = v.node;
    let mut t = v.time;
    let mut cost = Seconds::ZERO;
    let stops = order
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let s = &specs[i as usize];
            t += route_leg(times, v, k, (node, s.node), t);
            node = s.node;
            if !s.pickup {
                cost += delay(t, s.ideal);
            }
            Stop {
                node: s.node,
                kind: if s.pickup {
                    StopKind::Pickup
                } else {
                    StopKind::Dropoff
                },
                request: s.request,
                time: t,
            }
        })
        .collect();
    Route { stops, cost }
}

/// Route planner over an epoch's travel times.
pub struct Planner<'a> {
    times: &'a Times<'a>,
    cfg: PlannerConfig,
    pruning: Pruning,
}

impl<'a> Planner<'a> {
    /// A planner with the given options and deadline-check strategy.
    pub fn new(times: &'a Times<'a>, cfg: PlannerConfig, pruning: Pruning) -> Self {
        Planner {
            times,
            cfg,
            pruning,
        }
    }

    /// The travel times.
    pub fn times(&self) -> &'a Times<'a> {
        self.times
    }

    /// Whether [`Planner::plan`] answering "none" for `v` and `trip_size` requests proves that
    /// no feasible route exists: the search is exhaustive for that many stops (the insertion
    /// heuristic's "none" proves nothing) and the vehicle is not already over capacity.
    pub fn proves_infeasible(&self, v: &VehicleState, trip_size: usize) -> bool {
        let stops = v.onboard.len() + 2 * trip_size;
        stops <= MAX_STOPS
            && stops <= self.cfg.exhaustive_max_stops
            && v.load() <= u32::from(v.capacity)
    }

    /// Whether `reqs` pass the quick test of [`relaxed`] for `v`: `false` proves that
    /// [`Planner::plan`] answers `None` (no feasible route exists). `first(j)` is
    /// [`Planner::first_bound`] of `reqs[j]`, asked only if the test runs. With no passenger
    /// on board the test would repeat the search's own problem, and it answers `true`
    /// unasked, as it does for trips of more than [`relaxed::MAX_REQUESTS`] requests and
    /// when [`PlannerConfig::refute_without_passengers`] is off.
    pub fn may_serve(
        &self,
        v: &VehicleState,
        reqs: &[&PoolRequest],
        first: impl Fn(usize) -> Seconds,
    ) -> bool {
        !self.cfg.refute_without_passengers
            || v.onboard.is_empty()
            || reqs.len() > relaxed::MAX_REQUESTS
            || relaxed::may_serve(self.times, v, reqs, first)
    }

    /// The lower bound of the time from `v` to `r`'s pickup that [`Planner::may_serve`] is
    /// given (asked once per vehicle and request, not once per trip).
    pub fn first_bound(&self, v: &VehicleState, r: &PoolRequest) -> Seconds {
        relaxed::first_bound(self.times, v, r)
    }

    /// The cheapest feasible route for `v` serving its passengers and `reqs`, or `None`.
    /// `nodes` is increased by the number of search nodes (stops tried) spent.
    pub fn plan(&self, v: &VehicleState, reqs: &[&PoolRequest], nodes: &mut u64) -> Option<Route> {
        self.with_order(v, reqs, nodes, |specs, order| {
            materialise(self.times, v, specs, &order[..specs.len()])
        })
    }

    /// [`Planner::plan`] of `v` with each of `reqs` alone, in the order given: the same
    /// routes, with fixed times from one search ([`exhaustive::search_each`]) that walks the
    /// orders of `v`'s passengers' drop-offs once for all of them.
    pub fn plan_each(
        &self,
        v: &VehicleState,
        reqs: &[&PoolRequest],
        nodes: &mut u64,
    ) -> Vec<Option<Route>> {
        // Together where each plan would be the exhaustive search (not the heuristic, not a
        // vehicle over capacity) with fixed times.
        let each = (self.times.is_fixed() && reqs.len() > 1 && self.proves_infeasible(v, 1))
            .then(|| {
                reqs.iter()
                    .map(|r| specs(self.times, v, &[r]))
                    .collect::<Option<Vec<Vec<Spec>>>>()
            })
            .flatten();
        let Some(each) = each else {
            return reqs.iter().map(|r| self.plan(v, &[r], nodes)).collect();
        };
        let orders = exhaustive::search_each(self.times, v, &each, self.pruning, nodes);
        each.iter()
            .zip(orders)
            .map(|(specs, order)| {
                order.map(|o| materialise(self.times, v, specs, &o[..specs.len()]))
            })
            .collect()
    }

    /// Whether [`Planner::plan`] would find a route, without building it.
    pub fn feasible(&self, v: &VehicleState, reqs: &[&PoolRequest], nodes: &mut u64) -> bool {
        self.with_order(v, reqs, nodes, |_, _| ()).is_some()
    }

    /// `then` of the stops of `v` and `reqs` and the best feasible order of them found, if
    /// any ([`Planner::order`]). The stops are written into a buffer of the thread's, reused
    /// by its plans (the RTV step plans millions of candidates an hour at the peak, and a
    /// stop list of its own for each was 2.8 % of RTV's instructions over 17:30–17:33 of
    /// the full day, callgrind).
    fn with_order<R>(
        &self,
        v: &VehicleState,
        reqs: &[&PoolRequest],
        nodes: &mut u64,
        then: impl FnOnce(&[Spec], &[u8; MAX_STOPS]) -> R,
    ) -> Option<R> {
        if v.load() > u32::from(v.capacity) {
            return None;
        }
        let run = |specs: &mut Vec<Spec>| {
            if !fill_specs(specs, self.times, v, reqs) {
                return None;
            }
            let order = self.order(specs, v, nodes)?;
            Some(then(specs, &order))
        };
        SPECS.with(|cell| match cell.try_borrow_mut() {
            Ok(mut specs) => run(&mut specs),
            // A plan inside a plan on this thread (none today): a list of its own.
            Err(_) => run(&mut Vec::new()),
        })
    }

    /// The best feasible order of `specs` (`v`'s stops) found (indices into the stops, the
    /// first `specs.len()` entries): exhaustive up to `exhaustive_max_stops` stops, the
    /// insertion heuristic's beyond, or there the order `v` drives where it is feasible and
    /// cheaper ([`kept_order`]). `v` is not over capacity ([`Planner::with_order`]).
    fn order(&self, specs: &[Spec], v: &VehicleState, nodes: &mut u64) -> Option<[u8; MAX_STOPS]> {
        if specs.len() <= self.cfg.exhaustive_max_stops {
            return exhaustive::search(self.times, v, specs, self.pruning, nodes);
        }
        // The heuristic's order, or the vehicle's own where that is feasible and cheaper.
        let cost = |o: &[u8]| insertion::cost(self.times, v, specs, o);
        let found = insertion::search(self.times, v, specs, self.cfg.exhaustive_max_stops, nodes);
        let kept = kept_order(v, specs).and_then(|k| cost(&k).map(|c| (c, k)));
        let chosen = match (found, kept) {
            (Some(f), Some((kept_cost, k))) => {
                if cost(&f).is_some_and(|c| c <= kept_cost) {
                    f
                } else {
                    k
                }
            }
            (Some(f), None) => f,
            (None, Some((_, k))) => k,
            (None, None) => return None,
        };
        let mut order = [0; MAX_STOPS];
        order[..chosen.len()].copy_from_slice(&chosen);
        Some(order)
    }
}

/// `v`'s planned stops ([`VehicleState::planned`]) as an order of `specs`, if they are
/// exactly `specs`' stops (each once, every drop-off after its pickup): the route the vehicle
/// is driving, when `specs` are its passengers with its assigned requests. Feasibility is
/// not checked here.
///
/// Why the planner keeps it: beyond `exhaustive_max_stops` the insertion heuristic plans,
/// and it can miss every feasible order of a trip a vehicle is already driving. When a
/// pickup turns a 14-stop trip into a 13-stop one, the heuristic plans the rest anew, from
/// the passengers' drop-offs. In the paper grid's 1,000 × 10-seat Ω 300 `proactive` cell
/// it found no route for such a trip in 5 epochs over 06:00–12:00, and in 3 of them no
/// other vehicle could take one of its requests either, so the assignment ILP had no
/// solution and the greedy warm start was applied (and once in the `speedup` cell). The
/// vehicle's own order of those stops is feasible (with fixed times it is the route
/// planned at the last epoch, with the same times), so with it the trip stays a column
/// (none lost, no fallback in either cell since), and where it is cheaper than the
/// heuristic's route it is the route.
fn kept_order(v: &VehicleState, specs: &[Spec]) -> Option<Vec<u8>> {
    if v.planned.len() != specs.len() {
        return None;
    }
    let mut done = 0u32;
    let mut order = Vec::with_capacity(specs.len());
    for stop in &v.planned {
        let pickup = stop.kind == StopKind::Pickup;
        let i = specs.iter().enumerate().position(|(i, s)| {
            done & (1 << i) == 0 && s.request == stop.request && s.pickup == pickup
        })?;
        if specs[i].requires & !done != 0 {
            return None;
        }
        done |= 1 << i;
        order.push(i as u8);
    }
    Some(order)
}

#[cfg(test)]
mod tests {
    use super::exhaustive::tests::{grid, instance, Lcg};
    use super::*;
    use crate::snapshot::PoolRequest;

    /// A planner whose search is exhaustive up to 4 stops, so that the heuristic plans every
    /// instance here of 5 or more stops while the exhaustive search gives the best order.
    fn planner<'a>(times: &'a Times<'a>) -> Planner<'a> {
        let cfg = PlannerConfig {
            exhaustive_max_stops: 4,
            ..PlannerConfig::default()
        };
        Planner::new(times, cfg, Pruning::LookAhead)
    }

    /// The vehicle's kept order is a candidate of the heuristic: on 3,000 random instances of
    /// 5 to 18 stops planned by the heuristic, a vehicle driving the best order (the
    /// exhaustive search's) gets a route exactly when one exists, as cheap as the best; a
    /// vehicle with no planned stops, or planned stops that are not exactly the trip's
    /// (one more request, or one left out), gets the heuristic's route. The heuristic alone
    /// misses a feasible instance, or is costlier, often enough for this to show.
    #[test]
    fn the_planned_order_is_kept_where_the_heuristic_misses_it() {
        let o = grid();
        let times = Times::fixed(o.as_ref());
        let p = planner(&times);
        let mut rng = Lcg(7);
        let (mut planned, mut missed, mut costlier) = (0, 0, 0);
        for i in 0..3_000 {
            let (v, reqs) = instance(o.as_ref(), &mut rng, i, (5, 7, 10));
            let refs: Vec<&PoolRequest> = reqs.iter().collect();
            let Some(specs) = specs(&times, &v, &refs) else {
                continue;
            };
            if specs.len() <= 4 || v.load() > u32::from(v.capacity) {
                continue;
            }
            let mut n = 0;
            let heuristic = p.plan(&v, &refs, &mut n);
            let best = exhaustive::search(&times, &v, &specs, Pruning::LookAhead, &mut n)
                .map(|o| materialise(&times, &v, &specs, &o[..specs.len()]));
            let Some(best) = best else {
                assert_eq!(
                    heuristic, None,
                    "instance {i}: the heuristic found an infeasible trip"
                );
                continue;
            };
            planned += 1;
            match &heuristic {
                None => missed += 1,
                Some(h) if h.cost > best.cost => costlier += 1,
                Some(h) => assert_eq!(h.cost, best.cost, "instance {i}"),
            }
            let driving = VehicleState {
                planned: best.stops.clone(),
                ..v.clone()
            };
            let kept = p
                .plan(&driving, &refs, &mut n)
                .expect("the planned order is feasible");
            assert_eq!(kept.cost, best.cost, "instance {i}");
            // Not the trip's own stops: the heuristic's answer, untouched.
            if refs.len() > 1 {
                assert_eq!(
                    p.plan(&driving, &refs[1..], &mut n),
                    p.plan(&v, &refs[1..], &mut n)
                );
            }
            let mut fewer = driving.clone();
            fewer.planned.pop();
            assert_eq!(p.plan(&fewer, &refs, &mut n), heuristic, "instance {i}");
        }
        assert!(planned > 500, "{planned} feasible instances");
        assert!(
            missed > 100 && costlier > 100,
            "missed {missed}, costlier {costlier}"
        );
    }

    /// A planned order that breaks the trip's rules is no candidate: a drop-off before its
    /// pickup, or a stop twice.
    #[test]
    fn a_planned_order_against_the_rules_is_not_kept() {
        let o = grid();
        let times = Times::fixed(o.as_ref());
        let mut rng = Lcg(11);
        let mut checked = 0;
        for i in 0..500 {
            let (v, reqs) = instance(o.as_ref(), &mut rng, i, (3, 4, 10));
            let refs: Vec<&PoolRequest> = reqs.iter().collect();
            let Some(specs) = specs(&times, &v, &refs) else {
                continue;
            };
            let mut n = 0;
            let Some(order) = exhaustive::search(&times, &v, &specs, Pruning::LookAhead, &mut n)
            else {
                continue;
            };
            let best = materialise(&times, &v, &specs, &order[..specs.len()]);
            let with = |stops: Vec<Stop>| VehicleState {
                planned: stops,
                ..v.clone()
            };
            assert!(kept_order(&with(best.stops.clone()), &specs).is_some());
            // The first request's drop-off moved before its pickup.
            let mut swapped = best.stops.clone();
            let pick = swapped
                .iter()
                .position(|s| s.kind == StopKind::Pickup)
                .expect("every instance has a request");
            let drop = swapped
                .iter()
                .position(|s| s.kind == StopKind::Dropoff && s.request == swapped[pick].request)
                .expect("its drop-off");
            swapped.swap(pick, drop);
            assert_eq!(kept_order(&with(swapped), &specs), None, "instance {i}");
            let mut twice = best.stops.clone();
            twice[0] = twice[1];
            assert_eq!(kept_order(&with(twice), &specs), None, "instance {i}");
            checked += 1;
        }
        assert!(checked > 100, "{checked} instances");
    }
}
