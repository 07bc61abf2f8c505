//! A quick test that refutes a trip before its search: the trip's own stops, without the
//! passengers on board.
//!
//! The RTV step plans every candidate trip of a vehicle, and most candidates of two or more
//! requests are infeasible. The exhaustive search ([`super::exhaustive`]) places the
//! passengers' drop-offs first (they are the first stops of its list), so before it meets
//! the reason a candidate fails — usually that after one request's pickup the other's
//! pickup deadline has passed — it walks the orders of those drop-offs, once under every
//! branch. This test walks only the candidate's own pickups and drop-offs, depth-first to
//! the first order that meets all of their deadlines, from the vehicle's next node at its
//! time, with the lower metric's shortest times (the fixed times themselves when they are
//! fixed) and the candidate's own seats against the capacity. It tries pickups before
//! drop-offs, and it leaves a stop at once when a pickup still to come cannot be reached in
//! time from it directly (reached later through other stops, it would be later still). The
//! times from the vehicle to each request's pickup are asked once per vehicle
//! ([`first_bound`]), not once per trip.
//!
//! Why "no such order" proves the trip infeasible: take any feasible route of the vehicle
//! with its passengers and the trip, and delete the passengers' drop-offs. The route passes
//! the vehicle's next node at its time (the path in progress goes through it), every leg
//! takes at least the lower metric's time between its ends, and by the triangle inequality of
//! shortest times a chain of legs takes at least the shortest time between its first and
//! last node; so each remaining stop is reached no later than in the route, within its
//! deadline, in an order that puts each pickup before its drop-off, and the trip's own seats
//! never exceed the capacity (the passengers' only add to them). The test tries every such
//! order, and leaves one only where a stop misses its deadline or a pickup still to come
//! would miss it even by the direct leg; along this order, where each stop is reached no
//! later than in the route and the direct leg to a later pickup is no longer than the way
//! the route goes there, neither happens, so it finds an order. A refuted trip is therefore
//! one the planner would answer "none" for; a trip not refuted is planned as before. No trip
//! and no route changes, only the work; with no passenger on board the test is the search's
//! own problem and is not run.
//!
//! Measured (temporary counters, one thread, 08:00–08:20 of the paper grid's `original`
//! 3,000 vehicles × 10 seats at Ω 300 from a cold start): of the 3.11 M two-request candidates
//! the planner found infeasible, in 2.455 s of search, this test refutes 2.60 M; of the
//! larger ones, 0.37 M of 0.46 M with three requests and 42 k of 50 k with four. Testing
//! the pickups alone refuted 2.28 M and 0.10 M.

use crate::snapshot::{PoolRequest, VehicleState};
use ridepool_network::{NodeId, Seconds, Times, TravelTimeOracle};

/// Trips of more requests are not tested: they are candidates only when every subset is
/// feasible, so nearly all of them are feasible, and the test's walk over their many stops
/// costs more than it saves. Measured on 07:00–07:40 of the same cell (one thread, temporary
/// timers, every size tested): the test of the 81 k candidates of six requests took 0.14 s
/// and refuted 1.2 k, which would have taken the planner about 0.01 s; of seven, 0.15 s
/// for 17. Of five requests it refuted 11 k of 185 k in 0.17 s, saving about 0.27 s. (The
/// savings are estimates: the refuted candidates times the average search of an infeasible
/// candidate of that size.)
pub(crate) const MAX_REQUESTS: usize = 5;

/// The arrival at each pickup of the walk (by request), if it comes next.
type Reach = [Seconds; MAX_REQUESTS];

/// Whether some order of `reqs`' pickups and drop-offs meets their deadlines for `v` without
/// its passengers (see the module docs); `false` proves that `v` cannot serve `reqs` with
/// its passengers. `first(j)` is [`first_bound`] of `reqs[j]`; `reqs` has at most
/// [`MAX_REQUESTS`] requests.
pub(crate) fn may_serve(
    times: &Times<'_>,
    v: &VehicleState,
    reqs: &[&PoolRequest],
    first: impl Fn(usize) -> Seconds,
) -> bool {
    debug_assert!(reqs.len() <= MAX_REQUESTS);
    let walk = Walk {
        tt: times.lower(),
        reqs,
        k: reqs.len(),
        cap: u32::from(v.capacity),
    };
    // From the start (the vehicle's next node at its time) only the pickups are ready.
    let mut reach = [Seconds::ZERO; MAX_REQUESTS];
    for (j, r) in reqs.iter().enumerate() {
        reach[j] = v.time + first(j);
        if reach[j] > r.pickup_deadline {
            return false;
        }
    }
    walk.from(v.node, v.time, 0, walk.pickups(), &reach)
}

/// The lower bound of the time from `v`'s next node to `r`'s origin that [`may_serve`] takes.
pub(crate) fn first_bound(times: &Times<'_>, v: &VehicleState, r: &PoolRequest) -> Seconds {
    times.lower().tt(v.node, r.origin)
}

/// The depth-first walk over the trip's stops: bit `j < k` is request `j`'s pickup, bit
/// `k + j` its drop-off.
struct Walk<'a> {
    tt: &'a dyn TravelTimeOracle,
    reqs: &'a [&'a PoolRequest],
    k: usize,
    cap: u32,
}

impl Walk<'_> {
    /// The bits of the pickups.
    fn pickups(&self) -> u32 {
        (1u32 << self.k) - 1
    }

    /// Whether the stops not yet visited can all be reached in time from node `at`, reached
    /// at `time` with `load` of the trip's seats taken; `ready` holds the stops that may come
    /// next (unvisited pickups and the drop-offs of visited ones), empty once all are
    /// visited, and `reach` the arrival at each unvisited pickup if it comes next.
    fn from(&self, at: NodeId, time: Seconds, load: u32, ready: u32, reach: &Reach) -> bool {
        if ready == 0 {
            return true;
        }
        let mut rest = ready;
        while rest != 0 {
            let i = rest.trailing_zeros() as usize;
            let bit = 1u32 << i;
            rest &= !bit;
            let (node, t, load, ready) = if i < self.k {
                let r = self.reqs[i];
                let load = load + u32::from(r.seats);
                if load > self.cap {
                    continue;
                }
                (r.origin, reach[i], load, (ready & !bit) | 1 << (self.k + i))
            } else {
                let r = self.reqs[i - self.k];
                let t = time + self.tt.tt(at, r.destination);
                if t > r.dropoff_deadline {
                    continue;
                }
                (r.destination, t, load - u32::from(r.seats), ready & !bit)
            };
            if let Some(next) = self.pickups_in_time(node, t, ready) {
                if self.from(node, t, load, ready, &next) {
                    return true;
                }
            }
        }
        false
    }

    /// The arrival at every pickup still to come (in `ready`) by its direct leg from `node`,
    /// left at `t`; `None` if one of them misses its deadline even so (a later arrival, through
    /// other stops, is no earlier): then nothing from here completes.
    fn pickups_in_time(&self, node: NodeId, t: Seconds, ready: u32) -> Option<Reach> {
        let mut next = [Seconds::ZERO; MAX_REQUESTS];
        let mut waiting = ready & self.pickups();
        while waiting != 0 {
            let j = waiting.trailing_zeros() as usize;
            waiting &= waiting - 1;
            let r = self.reqs[j];
            next[j] = t + self.tt.tt(node, r.origin);
            if next[j] > r.pickup_deadline {
                return None;
            }
        }
        Some(next)
    }
}
