//! Exhaustive depth-first search over stop orders with a cost bound.
//!
//! Stops are tried in index order and a new best must be strictly cheaper, so the route found
//! is the first cheapest order in that enumeration. The look-ahead removes only
//! subtrees that contain no feasible complete order (its tests are lower bounds by the
//! triangle inequality of shortest paths), so both strategies return the same order.

use super::{Spec, MAX_STOPS};
use crate::config::Pruning;
use crate::snapshot::VehicleState;
use ridepool_network::{NodeId, Seconds, TravelTimeOracle};

struct Dfs<'a> {
    oracle: &'a dyn TravelTimeOracle,
    specs: &'a [Spec],
    cap: u8,
    look_ahead: bool,
    best: i64,
    best_order: [u8; MAX_STOPS],
    cur: [u8; MAX_STOPS],
    found: bool,
    nodes: u64,
}

impl Dfs<'_> {
    fn go(&mut self, depth: usize, node: NodeId, time: Seconds, load: u8, visited: u32, cost: i64) {
        let n = self.specs.len();
        if depth == n {
            if cost < self.best {
                self.best = cost;
                self.best_order = self.cur;
                self.found = true;
            }
            return;
        }
        for i in 0..n {
            let bit = 1u32 << i;
            let s = self.specs[i];
            if visited & bit != 0 || visited & s.requires != s.requires {
                continue;
            }
            if s.pickup && load >= self.cap {
                continue;
            }
            self.nodes += 1;
            let t = time + self.oracle.tt(node, s.node);
            if t > s.deadline {
                continue;
            }
            let c = if s.pickup {
                cost
            } else {
                cost + (t - s.ideal).millis()
            };
            if c >= self.best {
                continue;
            }
            let next = visited | bit;
            if self.look_ahead && !self.lookahead(s.node, t, next) {
                continue;
            }
            self.cur[depth] = i as u8;
            let l = if s.pickup { load + 1 } else { load - 1 };
            self.go(depth + 1, s.node, t, l, next, c);
        }
    }

    /// Every unvisited stop checked against a lower bound of its arrival time.
    fn lookahead(&self, at: NodeId, t: Seconds, visited: u32) -> bool {
        for (j, s) in self.specs.iter().enumerate() {
            if visited & (1 << j) != 0 {
                continue;
            }
            let arrive = t + self.oracle.tt(at, s.node);
            if arrive > s.deadline {
                return false;
            }
            if s.pickup && arrive + s.direct > s.dropoff_deadline {
                return false;
            }
        }
        true
    }
}

/// The cheapest feasible order of `specs` for `v`, as indices into `specs`.
pub(crate) fn search(
    oracle: &dyn TravelTimeOracle,
    v: &VehicleState,
    specs: &[Spec],
    pruning: Pruning,
    nodes: &mut u64,
) -> Option<Vec<u8>> {
    let mut d = Dfs {
        oracle,
        specs,
        cap: v.capacity,
        look_ahead: pruning == Pruning::LookAhead,
        best: i64::MAX,
        best_order: [0; MAX_STOPS],
        cur: [0; MAX_STOPS],
        found: false,
        nodes: 0,
    };
    // The look-ahead also applies to the start state.
    let start_ok = !d.look_ahead || d.lookahead(v.node, v.time, 0);
    if start_ok {
        d.go(0, v.node, v.time, v.onboard.len() as u8, 0, 0);
    }
    *nodes += d.nodes;
    d.found.then(|| d.best_order[..specs.len()].to_vec())
}
