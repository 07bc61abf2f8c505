//! The dispatcher's input: one consistent picture of vehicles and open requests at an epoch.

use crate::route::Stop;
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
    /// The path it is driving, while it drives one.
    #[serde(default)]
    pub heading: Option<Heading>,
    /// The stops still ahead on the route it is driving, in order (none while it rebalances
    /// or has no route; the times are those planned). The planner keeps this order as one
    /// candidate for its passengers with its assigned requests ([`crate::planner`]), so
    /// the heuristic that plans long routes never loses the trip a vehicle is driving.
    #[serde(default)]
    pub planned: Vec<Stop>,
}

/// The end of the path a vehicle is driving (its plan's first stop, or its rebalancing
/// target) and when it gets there along that path. Under the leg rule
/// (`ridepool_network::oracle::timed`) a leg in progress keeps the times of the hour it
/// started in, so a route whose first stop is at `node` arrives there at `arrive`, whatever
/// hour it is now; with fixed times this equals a new query from the next node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Heading {
    /// Where the path ends.
    pub node: NodeId,
    /// Arrival there along it.
    pub arrive: Seconds,
    /// When the leg started (its times are that hour's).
    pub since: Seconds,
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

    /// The latest drop-off deadline of its passengers (`Seconds::ZERO` with none).
    pub fn latest_deadline(&self) -> Seconds {
        self.onboard
            .iter()
            .map(|p| p.deadline)
            .max()
            .unwrap_or(Seconds::ZERO)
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

    /// The instants a leg planned on this snapshot can depart in: from `now` to the latest
    /// deadline of a request or passenger, or the latest time a vehicle reaches its next node
    /// or heading (no feasible route departs a leg after its last deadline). An epoch's
    /// travel times are resolved over this horizon before its parallel work starts.
    pub fn horizon(&self) -> (Seconds, Seconds) {
        let vehicles = self.vehicles.iter().map(|v| {
            v.time
                .max(v.latest_deadline())
                .max(v.heading.map_or(Seconds::ZERO, |h| h.arrive))
        });
        let requests = self.requests.iter().map(|r| r.dropoff_deadline);
        let to = vehicles.chain(requests).fold(self.now, Seconds::max);
        (self.now, to)
    }

    /// Every pool index, ascending.
    pub fn pool_indices(&self) -> impl Iterator<Item = PoolIdx> {
        (0..self.requests.len() as u32).map(PoolIdx)
    }
}
