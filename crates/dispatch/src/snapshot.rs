//! The dispatcher's input: one consistent picture of vehicles and open requests at an epoch.

use ridepool_demand::RequestId;
use ridepool_network::{NodeId, Seconds};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Dense vehicle index (`0..fleet size`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct VehicleId(pub u32);

impl VehicleId {
    /// As `usize`.
    #[inline]
    pub fn idx(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for VehicleId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "v{}", self.0)
    }
}

/// Position of a request in [`Snapshot::requests`] (this epoch's pool), not its
/// [`RequestId`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct PoolIdx(pub u32);

impl PoolIdx {
    /// As `usize`.
    #[inline]
    pub fn idx(self) -> usize {
        self.0 as usize
    }
}

/// A request already on board.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Passenger {
    /// Which request.
    pub request: RequestId,
    /// Where it gets off.
    pub destination: NodeId,
    /// Latest drop-off, `t_r + t*_r + Δ`.
    pub deadline: Seconds,
    /// Earliest possible drop-off `t_r + t*_r`; delay is measured from it.
    pub ideal_dropoff: Seconds,
    /// Seats it occupies.
    #[serde(default = "ridepool_demand::request::one_seat")]
    pub seats: u8,
}

/// Seats the `passengers` occupy together.
pub fn seats_of(passengers: &[Passenger]) -> u32 {
    passengers.iter().map(|p| u32::from(p.seats)).sum()
}

/// A vehicle as the planner sees it: at `node` at `time` (the next node it reaches, and when).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VehicleState {
    /// Id.
    pub id: VehicleId,
    /// Next node reached.
    pub node: NodeId,
    /// When it is reached (≥ the epoch time).
    pub time: Seconds,
    /// Seats.
    pub capacity: u8,
    /// Passengers on board.
    pub onboard: Vec<Passenger>,
    /// Requests assigned to it earlier and not yet picked up.
    pub assigned: Vec<RequestId>,
    /// Whether it is driving to a rebalancing target.
    pub rebalancing: bool,
    /// That target, while rebalancing.
    #[serde(default)]
    pub rebalance_target: Option<NodeId>,
}

impl VehicleState {
    /// No passengers and nothing assigned.
    pub fn is_idle(&self) -> bool {
        self.onboard.is_empty() && self.assigned.is_empty()
    }

    /// Seats its passengers occupy.
    pub fn load(&self) -> u32 {
        seats_of(&self.onboard)
    }
}

/// A request waiting for pickup.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoolRequest {
    /// Id.
    pub id: RequestId,
    /// Pickup node.
    pub origin: NodeId,
    /// Drop-off node.
    pub destination: NodeId,
    /// Request time `t_r`.
    pub time: Seconds,
    /// Direct travel time `t*_r`.
    pub direct: Seconds,
    /// `t_r + Ω`.
    pub pickup_deadline: Seconds,
    /// `t_r + t*_r + Δ`.
    pub dropoff_deadline: Seconds,
    /// Seats the party needs.
    #[serde(default = "ridepool_demand::request::one_seat")]
    pub seats: u8,
    /// The vehicle it was assigned to in an earlier epoch (it must stay served).
    pub assigned_to: Option<VehicleId>,
}

impl PoolRequest {
    /// `t_r + t*_r`.
    pub fn ideal_dropoff(&self) -> Seconds {
        self.time + self.direct
    }
}

/// Everything the dispatcher needs for one epoch.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Epoch time.
    pub now: Seconds,
    /// All vehicles, `vehicles[i].id == VehicleId(i)`.
    pub vehicles: Vec<VehicleState>,
    /// Open requests (new, waiting, or assigned but not picked up), in id order.
    pub requests: Vec<PoolRequest>,
    /// Changes whenever travel times change (e.g. a new hour of a time-of-day profile); the
    /// feasibility cache is cleared when it does.
    #[serde(default)]
    pub travel_time_version: u64,
}

impl Snapshot {
    /// The pool request at `r`.
    #[inline]
    pub fn request(&self, r: PoolIdx) -> &PoolRequest {
        &self.requests[r.idx()]
    }

    /// The vehicle `v`.
    #[inline]
    pub fn vehicle(&self, v: VehicleId) -> &VehicleState {
        &self.vehicles[v.idx()]
    }

    /// Every pool index, ascending.
    pub fn pool_indices(&self) -> impl Iterator<Item = PoolIdx> {
        (0..self.requests.len() as u32).map(PoolIdx)
    }
}
