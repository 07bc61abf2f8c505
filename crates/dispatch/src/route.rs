//! Routes: ordered pickups and drop-offs with their planned times.

use ridepool_demand::RequestId;
use ridepool_network::{NodeId, Seconds};
use serde::{Deserialize, Serialize};

/// Pickup or drop-off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum StopKind {
    /// Boarding.
    Pickup,
    /// Alighting.
    Dropoff,
}

/// One stop of a route.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Stop {
    /// Where.
    pub node: NodeId,
    /// What.
    pub kind: StopKind,
    /// For whom.
    pub request: RequestId,
    /// Planned arrival.
    pub time: Seconds,
}

/// A stop sequence and its cost (sum of total delays of everyone it serves).
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Route {
    /// Stops in order.
    pub stops: Vec<Stop>,
    /// Σ (drop-off time − (t_r + t*_r)) over everyone dropped off.
    pub cost: Seconds,
}
