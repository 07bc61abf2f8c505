//! Rebalancing idle vehicles toward unserved demand, behind the [`Rebalancer`] trait.
//!
//! * [`pnas::PnasRebalancer`]: the PNAS formulation (each idle vehicle at most one target,
//!   `min(|V|, |R|)` moves, targets may be shared; rebalancing vehicles may be re-routed).

pub mod pnas;

use crate::snapshot::{Snapshot, VehicleId};
use ridepool_demand::RequestId;
use ridepool_network::{NodeId, TravelTimeOracle};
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
    /// Vehicles with no passengers and no trip after this epoch's assignment (vehicle indices,
    /// ascending).
    pub idle: &'a [u32],
    /// Requests left unassigned by this epoch's assignment (pool indices, ascending).
    pub unassigned: &'a [u32],
    /// Travel times.
    pub oracle: &'a dyn TravelTimeOracle,
}

/// A rebalancing policy.
pub trait Rebalancer: Send + Sync {
    /// Moves for this epoch (at most one per vehicle).
    fn rebalance(&self, input: &RebalanceInput<'_>) -> Vec<Move>;
    /// Short name for reports.
    fn name(&self) -> &'static str;
}

/// A rebalancer that never moves anything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoRebalancing;

impl Rebalancer for NoRebalancing {
    fn rebalance(&self, _: &RebalanceInput<'_>) -> Vec<Move> {
        Vec::new()
    }
    fn name(&self) -> &'static str {
        "none"
    }
}
