//! User decisions inside the epoch loop: whether an arriving request enters the pool (an
//! acceptance or pricing model), and where idle vehicles go (a rebalancer). The Python package
//! implements them with callbacks; [`NoHooks`] keeps the dispatcher's own decisions.
//!
//! Answers are validated like any solver output before anything is applied: a move for a
//! vehicle that is not idle, twice for one vehicle, or to a node that is not in the network is
//! a [`HookError`] naming the vehicle and the node. The rules of
//! [`crate::engine::EpochLoop::step_with`]: an acceptance error ends the step before anything
//! changed; a rebalancing error completes the epoch with the dispatcher's own moves, then
//! reports the error. Either way the state stays consistent and the auditor checks the run.

use ridepool_demand::Request;
use ridepool_dispatch::rebalance::Move;
use ridepool_dispatch::{PoolRequest, VehicleId};
use ridepool_network::{NodeId, Seconds};

/// A user decision that could not be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct HookError(pub String);

/// What a rebalancer sees after the assignment.
pub struct RebalanceView<'a> {
    /// The epoch time.
    pub now: Seconds,
    /// Idle vehicles (no passengers, no trip this epoch) and the node each is at or reaches
    /// next.
    pub idle: Vec<(VehicleId, NodeId)>,
    /// Pool requests left unassigned this epoch.
    pub unserved: Vec<&'a PoolRequest>,
    /// The dispatcher's own moves, which an answer of `None` keeps.
    pub proposed: &'a [Move],
}

/// Decisions a user may take over.
pub trait Hooks {
    /// Whether `request` enters the pool; asked once, at the first epoch at or after its time.
    fn accept(&mut self, request: &Request, now: Seconds) -> Result<bool, HookError> {
        let _ = (request, now);
        Ok(true)
    }

    /// Whether [`Hooks::rebalance`] is to be asked at all (when not, the loop does not build
    /// its view).
    fn steers_rebalancing(&self) -> bool {
        true
    }

    /// Targets for idle vehicles, replacing the dispatcher's moves; `None` keeps them.
    fn rebalance(
        &mut self,
        view: &RebalanceView<'_>,
    ) -> Result<Option<Vec<(VehicleId, NodeId)>>, HookError> {
        let _ = view;
        Ok(None)
    }
}

/// The dispatcher decides everything.
pub struct NoHooks;

impl Hooks for NoHooks {
    fn steers_rebalancing(&self) -> bool {
        false
    }
}

/// Checks a rebalancer's answer against the view: each vehicle idle and at most once, each
/// target a node of the network (`nodes` of them).
pub fn validate_moves(
    view: &RebalanceView<'_>,
    moves: &[(VehicleId, NodeId)],
    nodes: usize,
) -> Result<Vec<Move>, HookError> {
    let idle: std::collections::HashSet<VehicleId> = view.idle.iter().map(|&(v, _)| v).collect();
    let mut seen = std::collections::HashSet::new();
    moves
        .iter()
        .map(|&(v, target)| {
            if !idle.contains(&v) {
                return Err(HookError(format!(
                    "rebalancer: vehicle {} is not idle this epoch (it has passengers or a trip)",
                    v.0
                )));
            }
            if !seen.insert(v) {
                return Err(HookError(format!(
                    "rebalancer: vehicle {} is sent twice",
                    v.0
                )));
            }
            if target.idx() >= nodes {
                return Err(HookError(format!(
                    "rebalancer: vehicle {}: node index {} is not in the network",
                    v.0, target.0
                )));
            }
            Ok(Move {
                vehicle: v,
                target,
                request: None,
            })
        })
        .collect()
}
