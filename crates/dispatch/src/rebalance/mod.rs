//! Rebalancing idle vehicles toward unserved demand, behind the [`Rebalancer`] trait.
//!
//! * [`pnas::PnasRebalancer`]: the PNAS formulation (each idle vehicle at most one target,
//!   `min(|V|, |R|)` moves, targets may be shared; rebalancing vehicles may be re-routed);
//! * [`one_to_one::OneToOneRebalancer`]: the paper's formulation (one vehicle per target,
//!   vehicles already rebalancing are not re-routed, capped by sampling), an exact
//!   rectangular assignment (`lsap`);
//! * [`proactive::ProactiveRebalancer`]: one-to-one with virtual requests from historical
//!   demand added to the targets.

pub mod one_to_one;
pub mod pnas;
pub mod proactive;

use crate::config::{DispatchConfig, RebalancerKind};
use crate::snapshot::{PoolIdx, Snapshot, VehicleId};
use crate::DispatchError;
use one_to_one::OneToOneRebalancer;
use proactive::ProactiveRebalancer;
use ridepool_demand::history::HistoryModel;
use ridepool_demand::RequestId;
use ridepool_network::{NodeId, Times};
use serde::{Deserialize, Serialize};

/// One rebalancing move.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Move {
    /// The vehicle sent.
    pub vehicle: VehicleId,
    /// Where to.
    pub target: NodeId,
    /// The unserved request whose origin it is, if any (none for predicted demand).
    pub request: Option<RequestId>,
}

/// What a rebalancer sees after the assignment.
pub struct RebalanceInput<'a> {
    /// The epoch's snapshot.
    pub snapshot: &'a Snapshot,
    /// Vehicles with no passengers and no trip after this epoch's assignment, ascending.
    pub idle: &'a [VehicleId],
    /// Requests left unassigned by this epoch's assignment, ascending.
    pub unassigned: &'a [PoolIdx],
    /// Travel times (a move is a new leg from the vehicle's next node when it gets there).
    pub times: &'a Times<'a>,
}

/// A rebalancer's answer.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rebalancing {
    /// Moves, at most one per vehicle, in vehicle order.
    pub moves: Vec<Move>,
    /// Virtual (predicted) targets considered.
    pub virtual_targets: usize,
}

/// A rebalancing policy.
pub trait Rebalancer: Send + Sync {
    /// Moves for this epoch (at most one per vehicle).
    fn rebalance(&self, input: &RebalanceInput<'_>) -> Rebalancing;
    /// Short name for reports.
    fn name(&self) -> &'static str;
}

/// A rebalancer that never moves anything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoRebalancing;

impl Rebalancer for NoRebalancing {
    fn rebalance(&self, _: &RebalanceInput<'_>) -> Rebalancing {
        Rebalancing::default()
    }
    fn name(&self) -> &'static str {
        "none"
    }
}

/// The rebalancer a configuration names — the one place rebalancers are built. Proactive
/// rebalancing wraps the one-to-one policy and needs the history model; without one this is
/// an error, never a silent downgrade.
pub fn build(
    cfg: &DispatchConfig,
    history: Option<&HistoryModel>,
) -> Result<Box<dyn Rebalancer>, DispatchError> {
    let one_to_one = || OneToOneRebalancer::new(cfg.tuning.one_to_one.clone(), cfg.seed);
    Ok(match cfg.techniques.rebalancer {
        RebalancerKind::None => Box::new(NoRebalancing),
        RebalancerKind::Pnas => Box::new(pnas::PnasRebalancer),
        RebalancerKind::OneToOne => Box::new(one_to_one()),
        RebalancerKind::Proactive => {
            let model = history.ok_or(DispatchError::MissingHistory)?;
            Box::new(ProactiveRebalancer::new(
                model.clone(),
                cfg.tuning.proactive.clone(),
                cfg.limits.max_wait,
                one_to_one(),
            ))
        }
    })
}
