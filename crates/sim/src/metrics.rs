//! Records and summaries, as the paper defines them: per request, per epoch, per run.

use crate::audit::Violation;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How a request ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Picked up and delivered.
    Served,
    /// Never picked up.
    Rejected,
}

/// One row of `requests.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RequestRecord {
    /// Dense id.
    pub id: u32,
    /// Id in the source file.
    pub source_id: u64,
    /// `t_r`, seconds of day.
    pub request_time_s: f64,
    /// Origin (network's node id).
    pub origin: i64,
    /// Destination (network's node id).
    pub destination: i64,
    /// `t*_r`.
    pub direct_s: f64,
    /// Outcome.
    pub status: Status,
    /// Vehicle that served it.
    pub vehicle: Option<u32>,
    /// Pickup time.
    pub pickup_s: Option<f64>,
    /// Drop-off time.
    pub dropoff_s: Option<f64>,
    /// `pickup − t_r`.
    pub wait_s: Option<f64>,
    /// `total delay − wait`.
    pub in_vehicle_delay_s: Option<f64>,
    /// `dropoff − (t_r + t*_r)`.
    pub total_delay_s: Option<f64>,
}

/// One row of `epochs.csv`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpochRecord {
    /// Epoch time, seconds of day.
    pub time_s: f64,
    /// Requests that arrived since the previous epoch.
    pub new_requests: usize,
    /// Requests in the pool.
    pub pool: usize,
    /// RV edges.
    pub rv_edges: usize,
    /// RR edges.
    pub rr_edges: usize,
    /// Trips by size, `;`-separated (size 1 first).
    pub trips_by_size: String,
    /// ILP columns.
    pub ilp_columns: usize,
    /// ILP rows.
    pub ilp_rows: usize,
    /// Solver status.
    pub ilp_status: String,
    /// Whether the greedy fallback was used.
    pub ilp_fallback: bool,
    /// MIP gap.
    pub ilp_gap: f64,
    /// Greedy objective.
    pub greedy_objective: f64,
    /// Applied objective.
    pub objective: f64,
    /// Requests assigned.
    pub assigned: usize,
    /// Idle vehicles after assignment.
    pub idle_vehicles: usize,
    /// Vehicles rebalancing after this epoch's moves.
    pub rebalancing_vehicles: usize,
    /// Rebalancing moves issued.
    pub rebalancing_moves: usize,
    /// Vehicles by passengers on board at the epoch, `;`-separated (0 first).
    pub occupancy: String,
    /// Planner search nodes.
    pub search_nodes: u64,
    /// Earlier assignments no trip could keep.
    pub lost_assigned: usize,
    /// RV wall time, s.
    pub rv_s: f64,
    /// RTV wall time, s.
    pub rtv_s: f64,
    /// ILP wall time, s.
    pub ilp_s: f64,
    /// Rebalancing wall time, s.
    pub rebalance_s: f64,
    /// Whole dispatch wall time, s (the paper's computation time per epoch).
    pub epoch_s: f64,
    /// Single-request checks made (after the feasibility cache).
    pub rv_checks: usize,
    /// Candidate vehicles (checks without the cache).
    pub rv_candidates: usize,
    /// Vehicle states a k-means split ships (partitioned mode).
    pub shipped_kmeans: usize,
    /// Vehicle states a round-robin split ships (partitioned mode).
    pub shipped_round_robin: usize,
    /// Virtual rebalancing targets.
    pub virtual_targets: usize,
    /// Digest of the trip sets (hex).
    pub trips_digest: String,
    /// Digest of the assignment (hex).
    pub assignment_digest: String,
}

/// `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Method.
    pub method: String,
    /// Fleet size.
    pub vehicles: usize,
    /// Seats.
    pub capacity: u8,
    /// Ω.
    pub max_wait_s: f64,
    /// Δ.
    pub max_delay_s: f64,
    /// Seed.
    pub seed: u64,
    /// Requests in the window.
    pub n_requests: usize,
    /// Served.
    pub n_served: usize,
    /// Rejected.
    pub n_rejected: usize,
    /// Served / all.
    pub service_rate: f64,
    /// Mean wait of served requests.
    pub mean_wait_s: f64,
    /// Mean in-vehicle delay of served requests.
    pub mean_in_vehicle_delay_s: f64,
    /// Mean total delay of served requests.
    pub mean_total_delay_s: f64,
    /// Epochs run.
    pub n_epochs: usize,
    /// Mean dispatch wall time per epoch, over the epochs of the request window (the drain
    /// epochs after it are in `epochs.csv` but not in these three figures).
    pub mean_epoch_s: f64,
    /// 95th percentile (request window).
    pub p95_epoch_s: f64,
    /// Maximum (request window).
    pub max_epoch_s: f64,
    /// Distance driven.
    pub vehicle_km: f64,
    /// Distance driven with nobody on board.
    pub empty_km: f64,
    /// Distance driven rebalancing.
    pub rebalancing_km: f64,
    /// Distance-weighted mean passengers on board while moving.
    pub mean_occupancy: f64,
    /// Auditor violations (0 when the auditor is off: see `audited`).
    pub audit_violations: u64,
    /// Violations by kind.
    pub audit_by_kind: BTreeMap<Violation, u64>,
    /// Whether the auditor ran.
    pub audited: bool,
    /// Epochs that fell back to the greedy assignment.
    pub ilp_fallbacks: usize,
    /// Planner search nodes over the run.
    #[serde(default)]
    pub search_nodes: u64,
    /// Single-request feasibility checks over the run (after the cache).
    #[serde(default)]
    pub rv_checks: u64,
    /// Vehicle states shipped to RV workers by the k-means split, over the run.
    #[serde(default)]
    pub shipped_kmeans: u64,
    /// The same for the round-robin split.
    #[serde(default)]
    pub shipped_round_robin: u64,
    /// Total dispatch wall time of RV, RTV, ILP, rebalancing phases, s.
    #[serde(default)]
    pub phase_s: [f64; 4],
    /// Wall time of the whole run, s.
    pub wall_s: f64,
    /// Whether the run finished (false if interrupted).
    pub complete: bool,
}

/// Mean of a slice (NaN when empty).
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        f64::NAN
    } else {
        xs.iter().sum::<f64>() / xs.len() as f64
    }
}

/// Nearest-rank percentile `q` in `[0, 1]` (NaN when empty).
pub fn percentile(xs: &[f64], q: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[k - 1]
}
