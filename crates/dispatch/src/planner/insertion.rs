//! Insertion heuristic for routes too long for exhaustive search (high capacity).
//!
//! Passengers' drop-offs are ordered first (exhaustively when few enough, else by deadline);
//! then each request, in the given order, is inserted at the cheapest feasible pair of
//! positions (pickup before drop-off). Ties go to the earliest positions. Deterministic.

use super::{delay, exhaustive, route_leg, Spec};
use crate::config::Pruning;
use crate::snapshot::VehicleState;
use ridepool_network::Times;

/// Cost of a complete order, or `None` if infeasible.
fn evaluate(times: &Times<'_>, v: &VehicleState, specs: &[Spec], order: &[u8]) -> Option<i64> {
    let mut node = v.node;
    let mut t = v.time;
    let mut load = v.load() as i32;
    let mut cost = 0i64;
    for (k, &i) in order.iter().enumerate() {
        let s = &specs[i as usize];
        t += route_leg(times, v, k, (node, s.node), t);
        node = s.node;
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

pub(crate) fn search(
    times: &Times<'_>,
    v: &VehicleState,
    specs: &[Spec],
    exhaustive_max: usize,
    nodes: &mut u64,
) -> Option<Vec<u8>> {
    let n_on = v.onboard.len();
    let mut order: Vec<u8> = if n_on <= exhaustive_max {
        exhaustive::search(times, v, &specs[..n_on], Pruning::AtArrival, nodes)?[..n_on].to_vec()
    } else {
        let mut o: Vec<u8> = (0..n_on as u8).collect();
        o.sort_by_key(|&i| (specs[i as usize].deadline, i));
        evaluate(times, v, specs, &o)?;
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
                if let Some(c) = evaluate(times, v, specs, &cand) {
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
