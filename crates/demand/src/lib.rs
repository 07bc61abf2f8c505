//! # ridepool-demand
//!
//! The second stage of the pipeline: ride requests on a network.
//!
//! * [`request`]: [`Request`], [`RequestId`], and the [`DemandReport`] that accounts for every
//!   input row (kept, or dropped with a [`DropReason`]);
//! * [`trips`]: importers for the NYC 2016 sample files, NYC TLC files, node-based CSV and any
//!   CSV with a column mapping; time windows and seeded down-sampling;
//! * [`zones`] and [`synth`]: zone polygons and Poisson synthesis of full days from 15-minute
//!   OD counts;
//! * [`cluster`] and [`history`]: k-means node clusters and the historical model
//!   `P(n | cluster, interval)` used by proactive rebalancing;
//! * [`write`]: the node-based CSV writer.

pub mod cluster;
pub mod error;
pub mod gravity;
pub mod history;
pub mod request;
pub mod synth;
pub mod trips;
pub mod uniform;
pub mod window;
pub mod write;
pub mod zones;

pub use error::DemandError;
pub use request::{Demand, DemandReport, DropReason, Request, RequestId, MAX_SEATS};
pub use window::TimeWindow;
