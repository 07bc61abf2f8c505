//! # ridepool-dispatch
//!
//! The third stage of the pipeline: given a [`Snapshot`] (time, vehicles, open requests) and a
//! travel-time oracle, decide which vehicle serves which requests in which order, and where idle
//! vehicles go. No I/O happens here.
//!
//! * [`planner`]: pickup-and-delivery route search (exhaustive with pluggable pruning, or
//!   insertion);
//! * [`rv`], [`rtv`]: the RV and RTV graphs of Alonso-Mora et al. (PNAS 2017);
//! * [`assign`]: the assignment ILP (HiGHS) with a greedy warm start and fallback;
//! * [`rebalance`]: rebalancing policies behind the [`Rebalancer`] trait;
//! * [`dispatcher`]: one epoch end to end.

pub mod assign;
pub mod cache;
pub mod config;
pub mod dispatcher;
pub mod partition;
pub mod planner;
pub mod rebalance;
pub mod route;
pub mod rtv;
pub mod rv;
pub mod snapshot;

pub use config::DispatchConfig;
pub use dispatcher::{Dispatcher, EpochPlan, EpochStats, VehiclePlan};
pub use rebalance::Rebalancer;
pub use route::{Route, Stop, StopKind};
pub use snapshot::{Passenger, PoolRequest, Snapshot, VehicleId, VehicleState};
