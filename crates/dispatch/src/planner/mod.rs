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
//! [`insertion`] heuristic inserts requests one by one.

pub mod exhaustive;
pub mod insertion;

use crate::config::{PlannerConfig, Pruning};
use crate::route::{Route, Stop, StopKind};
use crate::snapshot::{PoolRequest, VehicleState};
use ridepool_demand::RequestId;
use ridepool_network::{NodeId, Seconds, TravelTimeOracle};

/// Most stops one route may have (bitmask width).
pub const MAX_STOPS: usize = 32;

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

/// Builds the stop list: passengers' drop-offs first, then each request's pickup and drop-off.
pub(crate) fn specs(v: &VehicleState, reqs: &[&PoolRequest]) -> Option<Vec<Spec>> {
    let n = v.onboard.len() + 2 * reqs.len();
    if n > MAX_STOPS {
        return None;
    }
    let mut s = Vec::with_capacity(n);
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
            direct: r.direct,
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
    Some(s)
}

/// Materialises a stop order into a [`Route`] with arrival times.
pub(crate) fn materialise(
    oracle: &dyn TravelTimeOracle,
    v: &VehicleState,
    specs: &[Spec],
    order: &[u8],
) -> Route {
    let mut node = v.node;
    let mut t = v.time;
    let mut cost = Seconds::ZERO;
    let stops = order
        .iter()
        .map(|&i| {
            let s = &specs[i as usize];
            t += oracle.tt(node, s.node);
            node = s.node;
            if !s.pickup {
                cost += t - s.ideal;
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

/// Route planner over a travel-time oracle.
pub struct Planner<'a> {
    oracle: &'a dyn TravelTimeOracle,
    cfg: PlannerConfig,
    pruning: Pruning,
}

impl<'a> Planner<'a> {
    /// A planner with the given options and deadline-check strategy.
    pub fn new(oracle: &'a dyn TravelTimeOracle, cfg: PlannerConfig, pruning: Pruning) -> Self {
        Planner {
            oracle,
            cfg,
            pruning,
        }
    }

    /// The oracle.
    pub fn oracle(&self) -> &'a dyn TravelTimeOracle {
        self.oracle
    }

    /// The cheapest feasible route for `v` serving its passengers and `reqs`, or `None`.
    /// `nodes` is increased by the number of search nodes (stops tried) spent.
    pub fn plan(&self, v: &VehicleState, reqs: &[&PoolRequest], nodes: &mut u64) -> Option<Route> {
        let specs = specs(v, reqs)?;
        if v.load() > u32::from(v.capacity) {
            return None;
        }
        if specs.len() <= self.cfg.exhaustive_max_stops {
            let order = exhaustive::search(self.oracle, v, &specs, self.pruning, nodes)?;
            Some(materialise(self.oracle, v, &specs, &order))
        } else {
            let order =
                insertion::search(self.oracle, v, &specs, self.cfg.exhaustive_max_stops, nodes)?;
            Some(materialise(self.oracle, v, &specs, &order))
        }
    }
}
