//! # ridepool-network
//!
//! The first stage of the pipeline: road networks and travel times.
//!
//! * [`RoadNetwork`]: a strongly connected directed graph in CSR arrays, WGS84 node
//!   coordinates, edge times in fixed-point [`Seconds`] (millisecond resolution);
//! * [`import`]: PNAS/Manhattan directories, generic CSV, OpenStreetMap PBF, synthetic grids,
//!   all cleaned by [`clean::build`] with a [`CleanReport`] of what was dropped and why;
//! * [`oracle`]: the [`TravelTimeOracle`] trait with table, contraction-hierarchy and Dijkstra
//!   backends;
//! * [`plausibility`]: warnings for legal but implausible inputs (units, directedness,
//!   coordinates);
//! * [`snap`]: nearest-node snapping with a distance limit;
//! * [`input`]: line- and field-aware CSV reading shared by all importers of the workspace.
//!
//! ```
//! use ridepool_network::{import, oracle, NodeId, TravelTimeOracle};
//! let (net, report) = import::load("grid:4x4", &Default::default()).unwrap();
//! assert_eq!(report.components, 1);
//! let net = std::sync::Arc::new(net);
//! let o = oracle::build(net.clone(), oracle::Backend::Matrix);
//! let p = o.path(NodeId(0), NodeId(15));
//! assert_eq!(oracle::path_time(&net, &p), Some(o.tt(NodeId(0), NodeId(15))));
//! ```

pub mod clean;
pub mod error;
pub mod export;
mod graph;
pub mod import;
pub mod input;
pub mod oracle;
pub mod plausibility;
mod scc;
pub mod snap;
pub mod stats;
mod types;

pub use clean::CleanReport;
pub use error::NetworkError;
pub use graph::{Edge, RoadNetwork};
pub use oracle::{Times, TravelTimeOracle, TravelTimes};
pub use plausibility::Warning;
pub use types::{LatLon, NodeId, Seconds};
