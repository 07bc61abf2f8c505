//! One-to-one rebalancing (Liu & Samaranayake, Eq. for the new formulation):
//! `min Σ τ(v, r) y(v, r)` with `Σ y = min(|V|, |R|)`, each vehicle and each target at most
//! once. Vehicles already rebalancing are not re-routed (they can still get real trips in the
//! assignment). Capped by sampling: if there are more than `R_max` targets, `R_max` are drawn;
//! if more than `min(V_max, γ · min(|R|, R_max))` vehicles, that many are drawn. Draws use a
//! ChaCha stream seeded by the configured seed and the epoch time. The assignment itself is
//! solved exactly (rectangular LSAP, `lsap`); τ is the vehicle's arrival time at the target.

use super::{Move, RebalanceInput, Rebalancer, Rebalancing};
use crate::config::OneToOneConfig;
use crate::snapshot::VehicleId;
use rand::seq::index::sample;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use ridepool_demand::RequestId;
use ridepool_network::NodeId;

/// The paper's rebalancing formulation.
#[derive(Clone, Debug)]
pub struct OneToOneRebalancer {
    cfg: OneToOneConfig,
    seed: u64,
}

impl OneToOneRebalancer {
    /// With caps and a seed.
    pub fn new(cfg: OneToOneConfig, seed: u64) -> Self {
        OneToOneRebalancer { cfg, seed }
    }

    /// The unserved requests' origins as targets.
    pub fn unserved_targets(inp: &RebalanceInput<'_>) -> Vec<(NodeId, Option<RequestId>)> {
        inp.unassigned
            .iter()
            .map(|&r| {
                let q = inp.snapshot.request(r);
                (q.origin, Some(q.id))
            })
            .collect()
    }

    /// Vehicles eligible to be sent: idle and not already rebalancing.
    pub fn eligible(inp: &RebalanceInput<'_>) -> Vec<VehicleId> {
        inp.idle
            .iter()
            .copied()
            .filter(|&v| !inp.snapshot.vehicle(v).rebalancing)
            .collect()
    }

    /// Solves the capped one-to-one problem for `vehicles` and `targets`.
    pub fn solve(
        &self,
        inp: &RebalanceInput<'_>,
        vehicles: &[VehicleId],
        targets: &[(NodeId, Option<RequestId>)],
    ) -> Vec<Move> {
        if vehicles.is_empty() || targets.is_empty() {
            return Vec::new();
        }
        let snap = inp.snapshot;
        let mut rng = ChaCha8Rng::seed_from_u64(
            self.seed ^ (snap.now.millis() as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
        );
        let pick = |rng: &mut ChaCha8Rng, n: usize, k: usize| -> Vec<usize> {
            if n <= k {
                (0..n).collect()
            } else {
                let mut v = sample(rng, n, k).into_vec();
                v.sort_unstable();
                v
            }
        };
        let ti = pick(&mut rng, targets.len(), self.cfg.r_max);
        let vcap = (self.cfg.gamma * ti.len() as f64).ceil() as usize;
        let vcap = self.cfg.v_max.min(vcap).max(1);
        let vi = pick(&mut rng, vehicles.len(), vcap);
        let (nr, nc) = (vi.len(), ti.len());
        let mut cost = vec![0.0; nr * nc];
        for (a, &v) in vi.iter().enumerate() {
            let veh = snap.vehicle(vehicles[v]);
            for (b, &t) in ti.iter().enumerate() {
                cost[a * nc + b] = (veh.time - snap.now
                    + inp.times.at(veh.time).tt(veh.node, targets[t].0))
                .as_secs_f64();
            }
        }
        let Ok((rows, cols)) = lsap::solve(nr, nc, &cost, false) else {
            return Vec::new();
        };
        let mut moves: Vec<Move> = rows
            .iter()
            .zip(&cols)
            .map(|(&a, &b)| {
                let (node, request) = targets[ti[b]];
                Move {
                    vehicle: vehicles[vi[a]],
                    target: node,
                    request,
                }
            })
            .filter(|m| snap.vehicle(m.vehicle).node != m.target)
            .collect();
        moves.sort_by_key(|m| m.vehicle);
        moves
    }
}

impl Rebalancer for OneToOneRebalancer {
    fn name(&self) -> &'static str {
        "one-to-one"
    }

    fn rebalance(&self, inp: &RebalanceInput<'_>) -> Rebalancing {
        let vehicles = Self::eligible(inp);
        let targets = Self::unserved_targets(inp);
        Rebalancing {
            moves: self.solve(inp, &vehicles, &targets),
            virtual_targets: 0,
        }
    }
}
