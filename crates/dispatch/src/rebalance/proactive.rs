//! Proactive rebalancing (Liu & Samaranayake, Section IV): virtual requests from historical
//! demand join the unserved requests as targets of the one-to-one rebalancing.
//!
//! For each node cluster `o` and the interval ξ containing `now + lookahead`, virtual requests
//! `r_1 … r_n` at the cluster's representative node have marginal probabilities
//! `p_i = Σ_{n ≥ i} P(n | o, ξ)`; those with `p_i ≥ p_min` are kept, unless an idle vehicle
//! (or a rebalancing vehicle's target) lies within `idle_range_factor · Ω` of the
//! representative node.

use super::one_to_one::OneToOneRebalancer;
use super::{RebalanceInput, Rebalancer, Rebalancing};
use crate::config::ProactiveConfig;
use ridepool_demand::history::HistoryModel;
use ridepool_demand::RequestId;
use ridepool_network::{NodeId, Seconds};

/// One-to-one rebalancing toward unserved and predicted demand.
pub struct ProactiveRebalancer {
    model: HistoryModel,
    cfg: ProactiveConfig,
    range: Seconds,
    inner: OneToOneRebalancer,
}

impl ProactiveRebalancer {
    /// With a history model; `omega` is Ω (the idle range is a fraction of it).
    pub fn new(
        model: HistoryModel,
        cfg: ProactiveConfig,
        omega: Seconds,
        inner: OneToOneRebalancer,
    ) -> Self {
        let range = Seconds::from_secs_f64(omega.as_secs_f64() * cfg.idle_range_factor);
        ProactiveRebalancer {
            model,
            cfg,
            range,
            inner,
        }
    }

    /// The virtual targets at this epoch.
    pub fn virtual_targets(&self, inp: &RebalanceInput<'_>) -> Vec<(NodeId, Option<RequestId>)> {
        let snap = inp.snapshot;
        let xi = self
            .model
            .interval_of(snap.now + Seconds::from_secs_f64(self.cfg.lookahead_s));
        let idle_at: Vec<NodeId> = inp
            .idle
            .iter()
            .map(|&v| {
                let veh = snap.vehicle(v);
                veh.rebalance_target
                    .filter(|_| veh.rebalancing)
                    .unwrap_or(veh.node)
            })
            .collect();
        let mut out = Vec::new();
        for c in 0..self.model.clusters().k() {
            let rep = self.model.representative(c);
            if idle_at
                .iter()
                .any(|&n| inp.times.at(inp.snapshot.now).tt(n, rep) <= self.range)
            {
                continue;
            }
            for p in self.model.marginals(c, xi) {
                if p < self.cfg.p_min {
                    break; // marginals are non-increasing
                }
                out.push((rep, None));
            }
        }
        out
    }
}

impl Rebalancer for ProactiveRebalancer {
    fn name(&self) -> &'static str {
        "proactive"
    }

    fn rebalance(&self, inp: &RebalanceInput<'_>) -> Rebalancing {
        let vehicles = OneToOneRebalancer::eligible(inp);
        let mut targets = OneToOneRebalancer::unserved_targets(inp);
        let virt = self.virtual_targets(inp);
        let virtual_targets = virt.len();
        targets.extend(virt);
        Rebalancing {
            moves: self.inner.solve(inp, &vehicles, &targets),
            virtual_targets,
        }
    }
}
