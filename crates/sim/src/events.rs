//! What happens in a simulation, as events: the simulator emits them, the auditor and the
//! metrics consume them. They are the only channel between the engine and the auditor.

use ridepool_demand::RequestId;
use ridepool_dispatch::VehicleId;
use ridepool_network::{NodeId, Seconds};
use serde::{Deserialize, Serialize};

/// Why a vehicle is moving.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Purpose {
    /// Serving its route (passengers on board or heading to a pickup).
    Service,
    /// Driving to a rebalancing target.
    Rebalancing,
}

/// One simulation event.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Event {
    /// A vehicle traversed edge `from → to`, leaving at `depart` and arriving at `arrive`.
    Move {
        /// Vehicle.
        vehicle: VehicleId,
        /// Tail.
        from: NodeId,
        /// Head.
        to: NodeId,
        /// Departure.
        depart: Seconds,
        /// Arrival.
        arrive: Seconds,
        /// When the leg this edge belongs to started: its times are that hour's.
        leg_start: Seconds,
        /// Passengers on board while moving.
        load: u8,
        /// Why.
        purpose: Purpose,
    },
    /// A request boarded.
    Pickup {
        /// Vehicle.
        vehicle: VehicleId,
        /// Request.
        request: RequestId,
        /// Where.
        node: NodeId,
        /// When.
        time: Seconds,
    },
    /// A passenger alighted.
    Dropoff {
        /// Vehicle.
        vehicle: VehicleId,
        /// Request.
        request: RequestId,
        /// Where.
        node: NodeId,
        /// When.
        time: Seconds,
    },
    /// A request was declined when it arrived (a user's acceptance rule said no): it never
    /// enters the pool.
    Decline {
        /// Request.
        request: RequestId,
        /// When.
        time: Seconds,
    },
    /// A request was given up: its pickup deadline passed with no vehicle assigned.
    Reject {
        /// Request.
        request: RequestId,
        /// When.
        time: Seconds,
    },
}
