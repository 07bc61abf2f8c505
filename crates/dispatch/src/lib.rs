//! # ridepool-dispatch
//!
//! The third stage of the pipeline: given a [`Snapshot`] (time, vehicles, open requests) and a
//! travel-time oracle, decide which vehicle serves which requests in which order, and where idle
//! vehicles go. No I/O happens here.
//!
//! * [`config`]: the techniques, the knobs ([`DispatchTuning`], the scenario's `[dispatch]`
//!   table) and Ω/Δ;
//! * [`planner`]: pickup-and-delivery route search (exhaustive with pluggable pruning, or
//!   insertion);
//! * `rv`, `rtv`: the RV and RTV graphs of Alonso-Mora et al. (PNAS 2017), and `reuse`, the
//!   last epoch's cheapest orders taken again where they provably stay cheapest (public only
//!   as benchmark and test hooks);
//! * [`assign`]: the assignment ILP (HiGHS) with a greedy warm start and fallback;
//! * [`rebalance`]: rebalancing policies behind the [`Rebalancer`] trait;
//! * [`dispatcher`]: one epoch end to end.
//!
//! Three index spaces cross module boundaries, each with its own type: [`VehicleId`] (dense
//! vehicle index, `snapshot.vehicles[v]`), [`PoolIdx`] (position in `snapshot.requests`,
//! valid for one epoch) and [`RequestId`](ridepool_demand::RequestId) (the request's id for
//! the whole run).

pub mod assign;
pub(crate) mod cache;
pub mod config;
pub mod dispatcher;
pub(crate) mod partition;
pub mod planner;
pub mod rebalance;
#[doc(hidden)]
pub mod reuse;
mod route;
#[doc(hidden)]
pub mod rtv;
#[doc(hidden)]
pub mod rv;
mod snapshot;

pub use config::{DispatchConfig, DispatchTuning, ServiceLimits, Techniques};
pub use dispatcher::{Dispatcher, EpochPlan, EpochStats, VehiclePlan};
pub use rebalance::Rebalancer;
pub use ridepool_network::oracle::Times;
pub use route::{Route, Stop, StopKind};
pub use snapshot::{
    seats_of, Heading, Passenger, PoolIdx, PoolRequest, Snapshot, VehicleId, VehicleState,
};

/// The dispatch crate's errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DispatchError {
    /// A configuration value that cannot be used.
    #[error(transparent)]
    Config(#[from] config::ConfigError),
    /// Proactive rebalancing was asked for without a history model.
    #[error("proactive rebalancing needs a history model (give history files or synth = N)")]
    MissingHistory,
}
