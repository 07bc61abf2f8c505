//! PNAS rebalancing: `min Σ τ(v, r) y(v, r)` with `Σ y = min(|V_idle|, |R_ko|)`, each idle
//! vehicle at most one target, targets shareable.
//!
//! With only the per-vehicle constraint the problem separates: a chosen vehicle goes to its
//! nearest unserved origin, and the optimum picks the `min(|V|, |R|)` vehicles whose nearest
//! origin is closest. That is exact (an exchange argument: swapping any chosen vehicle for an
//! unchosen one with a smaller nearest time lowers the objective), so no LP is needed; ties
//! go to lower vehicle and request ids.

use super::{Move, RebalanceInput, Rebalancer, Rebalancing};
use crate::snapshot::{PoolIdx, VehicleId};
use ridepool_network::Seconds;

/// The PNAS formulation.
#[derive(Clone, Copy, Debug, Default)]
pub struct PnasRebalancer;

impl Rebalancer for PnasRebalancer {
    fn name(&self) -> &'static str {
        "pnas"
    }

    fn rebalance(&self, inp: &RebalanceInput<'_>) -> Rebalancing {
        let snap = inp.snapshot;
        if inp.idle.is_empty() || inp.unassigned.is_empty() {
            return Rebalancing::default();
        }
        let mut best: Vec<(Seconds, VehicleId, PoolIdx)> = inp
            .idle
            .iter()
            .map(|&v| {
                let veh = snap.vehicle(v);
                let (t, r) = inp
                    .unassigned
                    .iter()
                    .map(|&r| {
                        (
                            veh.time + inp.times.at(veh.time).tt(veh.node, snap.request(r).origin),
                            r,
                        )
                    })
                    .min()
                    .unwrap_or((Seconds::INFINITY, PoolIdx(0)));
                (t, v, r)
            })
            .collect();
        best.sort_unstable();
        let k = inp.idle.len().min(inp.unassigned.len());
        best.truncate(k);
        best.sort_unstable_by_key(|&(_, v, _)| v);
        let moves = best
            .into_iter()
            .map(|(_, v, r)| {
                let req = snap.request(r);
                Move {
                    vehicle: v,
                    target: req.origin,
                    request: Some(req.id),
                }
            })
            .filter(|m| snap.vehicle(m.vehicle).node != m.target)
            .collect();
        Rebalancing {
            moves,
            virtual_targets: 0,
        }
    }
}
