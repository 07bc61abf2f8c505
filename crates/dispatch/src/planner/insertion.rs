//! Insertion heuristic for routes too long for exhaustive search (high capacity).
//!
//! Passengers' drop-offs are ordered first (exhaustively when few enough, else by deadline);
//! then each request, in the given order, is inserted at the cheapest feasible pair of
//! positions (pickup before drop-off). Ties go to the earliest positions. Deterministic.
//!
//! Every candidate order is walked from the start, so the same legs are asked again and
//! again; with fixed times each is asked of the travel times once per search and kept in a
//! table (`(n + 1) · n` entries, as in [`exhaustive`]), which changes no answer. Paired
//! whole runs of the paper grid's `original` 1,000 vehicles × 10 seats at Ω 300 over
//! 06:00–08:00 (four pairs, medians): 0.916 of the wall time, the same `requests.csv`.

use super::exhaustive::{self, UNKNOWN};
use super::{delay, route_leg, Spec};
use crate::config::Pruning;
use crate::snapshot::VehicleState;
use ridepool_network::{Seconds, Times};

/// The legs of one search, asked once each with fixed times.
struct Legs<'a> {
    times: &'a Times<'a>,
    v: &'a VehicleState,
    specs: &'a [Spec],
    /// Time in ms from origin `i` (a stop, or the start at `specs.len()`) to stop `j` at
    /// `i * n + j`; empty with hourly times, whose legs depend on when they depart.
    table: Vec<i64>,
}

impl<'a> Legs<'a> {
    /// The legs of a search; with `table` (and fixed times) each asked once.
    fn new(times: &'a Times<'a>, v: &'a VehicleState, specs: &'a [Spec], table: bool) -> Self {
        let n = specs.len();
        let table = if table && times.is_fixed() {
            vec![UNKNOWN; (n + 1) * n]
        } else {
            Vec::new()
        };
        Legs {
            times,
            v,
            specs,
            table,
        }
    }

    /// Leg `k` of a route, from origin `from` (a stop, or the start) to stop `to`, departing
    /// at `depart`: [`route_leg`]'s time.
    fn leg(&mut self, k: usize, from: usize, to: usize, depart: Seconds) -> Seconds {
        if self.table.is_empty() {
            return self.ask(k, from, to, depart);
        }
        // With fixed times a leg's time depends only on its ends, and the first leg of a
        // route is the only one from the start.
        let n = self.specs.len();
        debug_assert_eq!(k == 0, from == n);
        if self.table[from * n + to] == UNKNOWN {
            self.table[from * n + to] = self.ask(k, from, to, depart).millis();
        }
        Seconds::from_millis(self.table[from * n + to])
    }

    /// The leg asked of the travel times.
    fn ask(&self, k: usize, from: usize, to: usize, depart: Seconds) -> Seconds {
        let a = self.specs.get(from).map_or(self.v.node, |s| s.node);
        route_leg(self.times, self.v, k, (a, self.specs[to].node), depart)
    }
}

/// Cost of a complete order, or `None` if infeasible.
fn evaluate(legs: &mut Legs<'_>, order: &[u8]) -> Option<i64> {
    let (v, specs) = (legs.v, legs.specs);
    let mut at = specs.len();
    let mut t = v.time;
    let mut load = v.load() as i32;
    let mut cost = 0i64;
    for (k, &i) in order.iter().enumerate() {
        let s = &specs[i as usize];
        t += legs.leg(k, at, i as usize, t);
        at = i as usize;
        if t > s.deadline {
            return None;
        }
        if s.pickup {
            load += i32::from(s.seats);
            if load > i32::from(v.capacity) {
                return None;
            }
        } else {
            load -= i32::from(s.seats);
            cost += delay(t, s.ideal).millis();
        }
    }
    Some(cost)
}

/// The cost of `order` (indices into `specs`, `v`'s stops, every drop-off after its pickup),
/// or `None` if it misses a deadline or exceeds the capacity: the planner's own check of an
/// order, the route [`super::materialise`] builds from it.
pub(crate) fn cost(
    times: &Times<'_>,
    v: &VehicleState,
    specs: &[Spec],
    order: &[u8],
) -> Option<i64> {
    evaluate(&mut Legs::new(times, v, specs, false), order)
}

/// A feasible order of `specs` (`v`'s stops), or `None` if the heuristic finds none: the
/// passengers' drop-offs ordered (exhaustively up to `exhaustive_max` of them, else by
/// deadline), then each request inserted at its cheapest pair of positions.
pub(crate) fn search(
    times: &Times<'_>,
    v: &VehicleState,
    specs: &[Spec],
    exhaustive_max: usize,
    nodes: &mut u64,
) -> Option<Vec<u8>> {
    search_with(times, v, specs, exhaustive_max, nodes, true)
}

/// [`search`], with the leg table or (in the test that shows it changes nothing) without.
fn search_with(
    times: &Times<'_>,
    v: &VehicleState,
    specs: &[Spec],
    exhaustive_max: usize,
    nodes: &mut u64,
    table: bool,
) -> Option<Vec<u8>> {
    let n_on = v.onboard.len();
    let mut legs = Legs::new(times, v, specs, table);
    let mut order: Vec<u8> = if n_on <= exhaustive_max {
        exhaustive::search(times, v, &specs[..n_on], Pruning::AtArrival, nodes)?[..n_on].to_vec()
    } else {
        let mut o: Vec<u8> = (0..n_on as u8).collect();
        o.sort_by_key(|&i| (specs[i as usize].deadline, i));
        evaluate(&mut legs, &o)?;
        o
    };
    let mut i = n_on;
    while i < specs.len() {
        let (p, d) = (i as u8, i as u8 + 1);
        let mut best: Option<(i64, usize, usize)> = None;
        for a in 0..=order.len() {
            for b in a..=order.len() {
                let mut cand = Vec::with_capacity(order.len() + 2);
                cand.extend_from_slice(&order[..a]);
                cand.push(p);
                cand.extend_from_slice(&order[a..b]);
                cand.push(d);
                cand.extend_from_slice(&order[b..]);
                *nodes += 1;
                if let Some(c) = evaluate(&mut legs, &cand) {
                    if best.is_none_or(|(bc, _, _)| c < bc) {
                        best = Some((c, a, b));
                    }
                }
            }
        }
        let (_, a, b) = best?;
        order.insert(b, d);
        order.insert(a, p);
        i += 2;
    }
    Some(order)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::exhaustive::tests::{grid, instance, Lcg};
    use crate::snapshot::PoolRequest;

    /// The leg table changes no answer: on 5,000 random instances of up to 6 passengers and
    /// 7 requests (up to 20 stops, 1–10 seats), with the passengers' drop-offs ordered
    /// exhaustively (up to 4) or by deadline, the heuristic returns the same order with the
    /// same number of evaluations with and without it.
    #[test]
    fn the_leg_table_changes_no_order() {
        let o = grid();
        let times = Times::fixed(o.as_ref());
        let mut rng = Lcg(41);
        let mut feasible = 0;
        for i in 0..5_000 {
            let (v, reqs) = instance(o.as_ref(), &mut rng, i, (7, 7, 10));
            let refs: Vec<&PoolRequest> = reqs.iter().collect();
            let Some(specs) = super::super::specs(&times, &v, &refs) else {
                continue;
            };
            let run = |table: bool| {
                let mut n = 0;
                let order = search_with(&times, &v, &specs, 4, &mut n, table);
                (order, n)
            };
            let (with, without) = (run(true), run(false));
            assert_eq!(with, without, "instance {i}");
            feasible += usize::from(with.0.is_some());
        }
        assert!(feasible > 500 && feasible < 4_500, "{feasible} feasible");
    }
}
