//! Records and summaries, as the paper defines them: per request, per epoch, per run.

use crate::audit::Violation;
use ridepool_dispatch::EpochStats;
use ridepool_network::Seconds;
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
    /// Declined on arrival by a user's acceptance rule (never in the pool).
    Declined,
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
    /// Seats the party needed.
    pub seats: u8,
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
    /// When it was given up (the first epoch after `t_r + Ω` that found it unassigned).
    pub rejected_s: Option<f64>,
}

/// One row of `epochs.csv`: the loop's own figures, then every field of the dispatcher's
/// [`EpochStats`] (carried by [`EpochRecord::new`], which destructures it exhaustively).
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
    /// Earlier assignments no trip could keep (should be 0).
    pub lost_assigned: usize,
    /// Vehicles whose assigned requests were no trip of theirs (should be 0 with fixed times).
    pub lost_trips: usize,
    /// Vehicles whose passengers-only route missed a deadline (should be 0).
    pub infeasible_base: usize,
    /// Vehicles whose RTV search hit the time budget.
    pub rtv_truncated: usize,
    /// Requests with no feasible vehicle.
    pub unserviceable: usize,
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
    /// Candidate vehicles found (checks without the cache; with the cache and fixed times,
    /// for requests seen before only among their cached vehicles).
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
    /// Legs timed outside the epoch's resolved horizon (plain Dijkstra, exact; expected 0).
    #[serde(default)]
    pub travel_time_fallbacks: u64,
    /// RTV candidates skipped as known infeasible (the feasibility cache's trips).
    #[serde(default)]
    pub rtv_known_infeasible: u64,
    /// Request pairs not planned as known unshareable (the feasibility cache's pairs).
    #[serde(default)]
    pub rr_known_unshareable: u64,
    /// RTV candidates not planned because the planner's test without the passengers on board
    /// refuted them (each infeasible).
    #[serde(default)]
    pub rtv_refuted: u64,
    /// RTV candidates not searched because the last epoch's cheapest order provably still
    /// is the cheapest (`[dispatch.planner] reuse_orders`).
    #[serde(default)]
    pub rtv_reused: u64,
}

/// What the epoch loop itself knows of an epoch (beyond the dispatcher's statistics).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoopFacts {
    /// Requests that arrived since the previous epoch.
    pub new_requests: usize,
    /// Vehicles rebalancing after this epoch's moves.
    pub rebalancing_vehicles: usize,
    /// Vehicles by passengers on board, `;`-separated.
    pub occupancy: String,
    /// Whole dispatch wall time, s.
    pub epoch_s: f64,
}

impl EpochRecord {
    /// The row of the epoch at `t`. `stats` is destructured without `..`: a field added to
    /// [`EpochStats`] does not compile until it is carried here.
    pub fn new(t: Seconds, stats: EpochStats, facts: LoopFacts) -> Self {
        let EpochStats {
            pool,
            rv_edges,
            rr_edges,
            trips_by_size,
            rtv_truncated,
            ilp_columns,
            ilp_rows,
            ilp_status,
            ilp_fallback,
            ilp_gap,
            greedy_objective,
            objective,
            lost_assigned,
            lost_trips,
            infeasible_base,
            search_nodes,
            rtv_known_infeasible,
            rr_known_unshareable,
            rtv_refuted,
            rtv_reused,
            assigned,
            idle_vehicles,
            rebalancing_moves,
            rv_s,
            rtv_s,
            ilp_s,
            rebalance_s,
            rv_candidates,
            rv_checks,
            shipped_kmeans,
            shipped_round_robin,
            unserviceable,
            virtual_targets,
            trips_digest,
            assignment_digest,
            travel_time_fallbacks,
        } = stats;
        let LoopFacts {
            new_requests,
            rebalancing_vehicles,
            occupancy,
            epoch_s,
        } = facts;
        EpochRecord {
            time_s: t.as_secs_f64(),
            new_requests,
            pool,
            rv_edges,
            rr_edges,
            trips_by_size: join(&trips_by_size),
            ilp_columns,
            ilp_rows,
            ilp_status,
            ilp_fallback,
            ilp_gap,
            greedy_objective,
            objective,
            assigned,
            idle_vehicles,
            rebalancing_vehicles,
            rebalancing_moves,
            occupancy,
            search_nodes,
            lost_assigned,
            lost_trips,
            infeasible_base,
            rtv_truncated,
            unserviceable,
            rv_s,
            rtv_s,
            ilp_s,
            rebalance_s,
            epoch_s,
            rv_checks,
            rv_candidates,
            shipped_kmeans,
            shipped_round_robin,
            virtual_targets,
            trips_digest: format!("{trips_digest:016x}"),
            assignment_digest: format!("{assignment_digest:016x}"),
            travel_time_fallbacks,
            rtv_known_infeasible,
            rr_known_unshareable,
            rtv_refuted,
            rtv_reused,
        }
    }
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
    /// Requests declined on arrival (by a user's acceptance rule; 0 otherwise).
    #[serde(default)]
    pub n_declined: usize,
    /// Served / all.
    pub service_rate: f64,
    /// Mean wait of served requests (`null` when none was served; likewise below).
    pub mean_wait_s: Option<f64>,
    /// Mean in-vehicle delay of served requests.
    pub mean_in_vehicle_delay_s: Option<f64>,
    /// Mean total delay of served requests.
    pub mean_total_delay_s: Option<f64>,
    /// Epochs run.
    pub n_epochs: usize,
    /// Mean dispatch wall time per epoch, over the epochs of the request window (the drain
    /// epochs after it are in `epochs.csv` but not in these three figures).
    pub mean_epoch_s: Option<f64>,
    /// 95th percentile (request window).
    pub p95_epoch_s: Option<f64>,
    /// Maximum (request window).
    pub max_epoch_s: Option<f64>,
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
    /// Vehicle-epochs whose RTV search hit its time budget (0 unless `rtv_budget_ms` is set).
    #[serde(default)]
    pub rtv_truncated: u64,
    /// Request-epochs with no feasible vehicle.
    #[serde(default)]
    pub unserviceable: u64,
    /// Vehicle-epochs whose passengers-only route missed a deadline (should be 0).
    #[serde(default)]
    pub infeasible_base: u64,
    /// Earlier assignments that no trip could keep (should be 0).
    #[serde(default)]
    pub lost_assigned: u64,
    /// Vehicle-epochs whose assigned requests were no trip of theirs (should be 0 with fixed
    /// times).
    #[serde(default)]
    pub lost_trips: u64,
    /// Total dispatch wall time of RV, RTV, ILP, rebalancing phases, s.
    #[serde(default)]
    pub phase_s: [f64; 4],
    /// Wall time of the epoch loop, s.
    pub wall_s: f64,
    /// Wall time of the start-up before it (network, demand, oracle, history), s.
    #[serde(default)]
    pub startup_s: f64,
    /// Whether the run finished (false if interrupted).
    pub complete: bool,
    /// Plausibility warnings of the inputs.
    #[serde(default)]
    pub warnings: Vec<String>,
    /// The ridepool version that ran.
    #[serde(default)]
    pub version: String,
    /// The travel-time oracle used (`matrix`, `ch`, …) and its build time, s.
    #[serde(default)]
    pub oracle: String,
    /// Build time of the oracle, s.
    #[serde(default)]
    pub oracle_build_s: f64,
    /// Memory held by the oracle, bytes (hourly times: the most held at once).
    #[serde(default)]
    pub oracle_bytes: u64,
    /// Hourly times: oracles of hours built during the run (on first use, or again after
    /// the memory budget dropped them) and their build time, s.
    #[serde(default)]
    pub hourly_oracle_builds: u64,
    /// See `hourly_oracle_builds`.
    #[serde(default)]
    pub hourly_oracle_build_s: f64,
    /// The effective scenario (file, flags and defaults combined).
    #[serde(default)]
    pub scenario: Option<crate::Scenario>,
}

impl Summary {
    /// The run's figures from its records: counts, means over the served requests, epoch-time
    /// figures over the epochs before `window_end` (the drain after it, with an emptying pool,
    /// is left out), and the run totals of the epoch counters. Distances, the audit, the wall
    /// time and the scenario fields are the caller's.
    pub fn from_records(
        records: &[RequestRecord],
        epochs: &[EpochRecord],
        window_end: Seconds,
    ) -> Self {
        let served: Vec<&RequestRecord> = records
            .iter()
            .filter(|r| r.status == Status::Served)
            .collect();
        let col = |f: fn(&RequestRecord) -> Option<f64>| {
            served.iter().filter_map(|r| f(r)).collect::<Vec<_>>()
        };
        let window_end = window_end.as_secs_f64();
        let times: Vec<f64> = epochs
            .iter()
            .filter(|e| e.time_s < window_end)
            .map(|e| e.epoch_s)
            .collect();
        let total = |f: fn(&EpochRecord) -> u64| epochs.iter().map(f).sum::<u64>();
        let seconds = |f: fn(&EpochRecord) -> f64| epochs.iter().map(f).sum::<f64>();
        Summary {
            n_requests: records.len(),
            n_served: served.len(),
            n_rejected: records
                .iter()
                .filter(|r| r.status == Status::Rejected)
                .count(),
            n_declined: records
                .iter()
                .filter(|r| r.status == Status::Declined)
                .count(),
            // A run refuses to start without requests (`SimError::NoRequests`); 0 here only
            // for an empty record list handed in directly.
            service_rate: if records.is_empty() {
                0.0
            } else {
                served.len() as f64 / records.len() as f64
            },
            mean_wait_s: mean(&col(|r| r.wait_s)),
            mean_in_vehicle_delay_s: mean(&col(|r| r.in_vehicle_delay_s)),
            mean_total_delay_s: mean(&col(|r| r.total_delay_s)),
            n_epochs: epochs.len(),
            mean_epoch_s: mean(&times),
            p95_epoch_s: percentile(&times, 0.95),
            max_epoch_s: times.iter().copied().reduce(f64::max),
            ilp_fallbacks: epochs.iter().filter(|e| e.ilp_fallback).count(),
            search_nodes: total(|e| e.search_nodes),
            rv_checks: total(|e| e.rv_checks as u64),
            shipped_kmeans: total(|e| e.shipped_kmeans as u64),
            shipped_round_robin: total(|e| e.shipped_round_robin as u64),
            rtv_truncated: total(|e| e.rtv_truncated as u64),
            unserviceable: total(|e| e.unserviceable as u64),
            infeasible_base: total(|e| e.infeasible_base as u64),
            lost_assigned: total(|e| e.lost_assigned as u64),
            lost_trips: total(|e| e.lost_trips as u64),
            phase_s: [
                seconds(|e| e.rv_s),
                seconds(|e| e.rtv_s),
                seconds(|e| e.ilp_s),
                seconds(|e| e.rebalance_s),
            ],
            ..Default::default()
        }
    }
}

/// `a;b;c`: the list columns of `epochs.csv`.
pub(crate) fn join<T: ToString>(xs: &[T]) -> String {
    xs.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(";")
}

/// Mean of a slice (`None` when empty).
pub fn mean(xs: &[f64]) -> Option<f64> {
    if xs.is_empty() {
        None
    } else {
        Some(xs.iter().sum::<f64>() / xs.len() as f64)
    }
}

/// Nearest-rank percentile `q` in `[0, 1]` (`None` when empty).
pub fn percentile(xs: &[f64], q: f64) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[k - 1])
}
