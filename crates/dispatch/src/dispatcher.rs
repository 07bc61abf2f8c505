//! One epoch of dispatch: RV graph → RTV graph → assignment ILP → rebalancing.

use crate::assign::decompose::Decomposing;
use crate::assign::greedy;
use crate::assign::highs_solver::HighsSolver;
use crate::assign::{AssignmentProblem, AssignmentSolver, Column, Selection};
use crate::cache::FeasibilityCache;
use crate::config::{DispatchConfig, RebalancerKind};
use crate::planner::Planner;
use crate::rebalance::one_to_one::OneToOneRebalancer;
use crate::rebalance::pnas::PnasRebalancer;
use crate::rebalance::{Move, RebalanceInput, Rebalancer};
use crate::route::Route;
use crate::rtv::{self, RtvGraph};
use crate::rv::{self, RvGraph};
use crate::snapshot::{Snapshot, VehicleId};
use ridepool_demand::RequestId;
use ridepool_network::TravelTimeOracle;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;
use std::time::Instant;

/// The plan of one vehicle for the coming epoch.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct VehiclePlan {
    /// The vehicle.
    pub vehicle: VehicleId,
    /// Requests newly (re)assigned to it this epoch (not yet picked up).
    pub requests: Vec<RequestId>,
    /// Its full route: passengers and those requests.
    pub route: Route,
}

/// Figures of one epoch, as the paper reports them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpochStats {
    /// Requests in the pool.
    pub pool: usize,
    /// Request–vehicle edges.
    pub rv_edges: usize,
    /// Request–request edges.
    pub rr_edges: usize,
    /// Trips by size (index 0 = size 1).
    pub trips_by_size: Vec<u64>,
    /// Vehicles whose RTV search hit the time budget.
    pub rtv_truncated: usize,
    /// ILP columns (trip–vehicle pairs plus slacks).
    pub ilp_columns: usize,
    /// ILP rows.
    pub ilp_rows: usize,
    /// Solver status (or the fallback reason).
    pub ilp_status: String,
    /// Whether the greedy solution was used because the solver failed or returned garbage.
    pub ilp_fallback: bool,
    /// Reported relative MIP gap.
    pub ilp_gap: f64,
    /// Objective of the greedy warm start (total delay + penalties, seconds).
    pub greedy_objective: f64,
    /// Objective of the applied assignment.
    pub objective: f64,
    /// Requests assigned earlier that no trip could cover any more (should be 0).
    pub lost_assigned: usize,
    /// Vehicles whose passengers-only route missed a deadline (should be 0).
    pub infeasible_base: usize,
    /// Planner search nodes (RV + RTV).
    pub search_nodes: u64,
    /// Requests assigned this epoch.
    pub assigned: usize,
    /// Idle vehicles after assignment.
    pub idle_vehicles: usize,
    /// Rebalancing moves issued.
    pub rebalancing_moves: usize,
    /// Wall time of each phase, seconds.
    pub rv_s: f64,
    /// RTV phase.
    pub rtv_s: f64,
    /// ILP phase.
    pub ilp_s: f64,
    /// Rebalancing phase.
    pub rebalance_s: f64,
    /// Candidate vehicles over all requests (single-request checks without the cache).
    pub rv_candidates: usize,
    /// Single-request checks made.
    pub rv_checks: usize,
    /// Vehicle states shipped by a k-means split (partitioned mode only).
    pub shipped_kmeans: usize,
    /// Vehicle states shipped by a round-robin split (partitioned mode only).
    pub shipped_round_robin: usize,
    /// Requests with no feasible vehicle.
    pub unserviceable: usize,
    /// Virtual (predicted) rebalancing targets.
    pub virtual_targets: usize,
    /// FNV-1a digest of every vehicle's trip sets (request ids), for exactness checks.
    pub trips_digest: u64,
    /// FNV-1a digest of the applied assignment (vehicle → request ids).
    pub assignment_digest: u64,
}

/// FNV-1a over a stream of `u32`s.
fn fnv(words: impl Iterator<Item = u32>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for w in words {
        for b in w.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// The dispatcher's answer for one epoch.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpochPlan {
    /// Vehicles with passengers or a trip, in vehicle order.
    pub plans: Vec<VehiclePlan>,
    /// Rebalancing moves for idle vehicles.
    pub moves: Vec<Move>,
    /// Pool requests left unassigned this epoch.
    pub unassigned: Vec<RequestId>,
    /// Figures.
    pub stats: EpochStats,
}

/// The RTV dispatcher.
pub struct Dispatcher {
    cfg: DispatchConfig,
    solver: Box<dyn AssignmentSolver>,
    rebalancer: Box<dyn Rebalancer>,
    cache: Mutex<FeasibilityCache>,
}

impl Dispatcher {
    /// HiGHS and the configured rebalancer (PNAS, one-to-one or none; proactive needs a
    /// history model: build it with [`Dispatcher::with_parts`]).
    pub fn new(cfg: DispatchConfig) -> Self {
        let reb: Box<dyn Rebalancer> = match cfg.rebalancer {
            RebalancerKind::Pnas => Box::new(PnasRebalancer),
            RebalancerKind::None => Box::new(crate::rebalance::NoRebalancing),
            RebalancerKind::OneToOne | RebalancerKind::Proactive => {
                Box::new(OneToOneRebalancer::new(cfg.one_to_one.clone(), cfg.seed))
            }
        };
        Self::with_rebalancer(cfg, reb)
    }

    /// The default solver (HiGHS behind the exact decomposition) with a given rebalancer.
    pub fn with_rebalancer(cfg: DispatchConfig, rebalancer: Box<dyn Rebalancer>) -> Self {
        Self::with_parts(cfg, Box::new(Decomposing::new(HighsSolver)), rebalancer)
    }

    /// With a chosen solver and rebalancer.
    pub fn with_parts(
        cfg: DispatchConfig,
        solver: Box<dyn AssignmentSolver>,
        rebalancer: Box<dyn Rebalancer>,
    ) -> Self {
        Dispatcher {
            cfg,
            solver,
            rebalancer,
            cache: Mutex::new(FeasibilityCache::default()),
        }
    }

    /// Times the feasibility cache was cleared by a travel-time change.
    pub fn cache_invalidations(&self) -> u64 {
        self.cache.lock().map_or(0, |c| c.invalidations)
    }

    fn rv(
        &self,
        planner: &Planner<'_>,
        snap: &Snapshot,
        oracle: &dyn TravelTimeOracle,
    ) -> (RvGraph, rv::RvStats) {
        if self.cfg.cache {
            let mut guard = self.cache.lock().unwrap_or_else(|p| p.into_inner());
            rv::build(planner, snap, &self.cfg, oracle, Some(&mut guard))
        } else {
            rv::build(planner, snap, &self.cfg, oracle, None)
        }
    }

    /// The configuration.
    pub fn config(&self) -> &DispatchConfig {
        &self.cfg
    }

    /// RV and RTV graphs and the ILP instance (exposed for tests and benchmarks).
    pub fn graphs(&self, snap: &Snapshot, oracle: &dyn TravelTimeOracle) -> (RvGraph, RtvGraph) {
        let planner = Planner::new(oracle, self.cfg.planner.clone());
        let (rvg, _) = self.rv(&planner, snap, oracle);
        let rtvg = rtv::build(&planner, snap, &rvg, &self.cfg);
        (rvg, rtvg)
    }

    /// Runs one epoch.
    pub fn dispatch(&self, snap: &Snapshot, oracle: &dyn TravelTimeOracle) -> EpochPlan {
        let mut st = EpochStats {
            pool: snap.requests.len(),
            ..Default::default()
        };
        let planner = Planner::new(oracle, self.cfg.planner.clone());
        let t = Instant::now();
        let (rvg, rs) = self.rv(&planner, snap, oracle);
        st.rv_s = t.elapsed().as_secs_f64();
        st.rv_candidates = rs.candidates;
        st.rv_checks = rs.checks;
        st.shipped_kmeans = rs.shipped_kmeans;
        st.shipped_round_robin = rs.shipped_round_robin;
        st.unserviceable = rs.unserviceable;
        let t = Instant::now();
        let rtvg = rtv::build(&planner, snap, &rvg, &self.cfg);
        st.rtv_s = t.elapsed().as_secs_f64();
        self.finish(snap, oracle, &rvg, &rtvg, st)
    }

    /// Assignment and rebalancing on given graphs.
    pub fn finish(
        &self,
        snap: &Snapshot,
        oracle: &dyn TravelTimeOracle,
        rvg: &RvGraph,
        rtvg: &RtvGraph,
        mut st: EpochStats,
    ) -> EpochPlan {
        st.rv_edges = rvg.rv_edges();
        st.rr_edges = rvg.rr_edges();
        st.trips_by_size = rtvg.trips_by_size();
        st.rtv_truncated = rtvg.vehicles.iter().filter(|v| v.truncated).count();
        st.infeasible_base = rtvg.vehicles.iter().filter(|v| !v.base_feasible).count();
        st.search_nodes = rvg.search_nodes + rtvg.search_nodes();
        st.trips_digest = fnv(rtvg.vehicles.iter().enumerate().flat_map(|(v, vt)| {
            std::iter::once(u32::MAX - v as u32).chain(vt.trips.iter().flat_map(|t| {
                std::iter::once(u32::MAX)
                    .chain(t.requests.iter().map(|&r| snap.requests[r as usize].id.0))
            }))
        }));

        let t = Instant::now();
        let (problem, keep) = self.problem(snap, rtvg, &mut st);
        let warm = greedy::solve(&problem, &keep);
        let warm_obj = problem.evaluate(&warm);
        let base_total: f64 = rtvg
            .vehicles
            .iter()
            .map(|v| v.base.cost.as_secs_f64())
            .sum();
        st.greedy_objective = warm_obj.map_or(f64::NAN, |o| o + base_total);
        st.ilp_columns =
            problem.columns.len() + problem.slack.iter().filter(|s| s.is_some()).count();
        st.ilp_rows = problem.rows();
        let solved = if problem.columns.is_empty() {
            // Nothing to choose: every request pays its slack (or none are open).
            Ok(crate::assign::SolverOutput {
                columns: Vec::new(),
                status: "Empty".into(),
                gap: 0.0,
            })
        } else {
            self.solver.solve(&problem, &warm, &self.cfg.solver)
        };
        let selection = match solved {
            Ok(out) => {
                let sel = Selection {
                    columns: out.columns,
                };
                match (problem.evaluate(&sel), warm_obj) {
                    (Some(o), Some(w)) if o > w + 1e-6 => {
                        st.ilp_status = format!("{} (worse than greedy; greedy used)", out.status);
                        st.ilp_fallback = true;
                        warm
                    }
                    (Some(_), _) => {
                        st.ilp_status = out.status;
                        st.ilp_gap = out.gap;
                        sel
                    }
                    (None, _) => {
                        st.ilp_status = format!("{} (invalid solution; greedy used)", out.status);
                        st.ilp_fallback = true;
                        warm
                    }
                }
            }
            Err(e) => {
                st.ilp_status = format!("{e} (greedy used)");
                st.ilp_fallback = true;
                warm
            }
        };
        st.objective = problem
            .evaluate(&selection)
            .map_or(f64::NAN, |o| o + base_total);
        st.ilp_s = t.elapsed().as_secs_f64();

        // Plans: chosen trips, and passengers-only routes for the rest.
        let mut chosen: Vec<Option<usize>> = vec![None; snap.vehicles.len()];
        let mut covered = vec![false; snap.requests.len()];
        for &c in &selection.columns {
            let col = &problem.columns[c];
            chosen[col.vehicle as usize] = Some(col.trip as usize);
            for &r in &col.requests {
                covered[r as usize] = true;
            }
        }
        let mut plans = Vec::new();
        let mut idle = Vec::new();
        for (vi, v) in snap.vehicles.iter().enumerate() {
            let vt = &rtvg.vehicles[vi];
            match chosen[vi] {
                Some(ti) => {
                    let trip = &vt.trips[ti];
                    plans.push(VehiclePlan {
                        vehicle: v.id,
                        requests: trip
                            .requests
                            .iter()
                            .map(|&r| snap.requests[r as usize].id)
                            .collect(),
                        route: trip.route.clone(),
                    });
                }
                None if !v.onboard.is_empty() => plans.push(VehiclePlan {
                    vehicle: v.id,
                    requests: Vec::new(),
                    route: vt.base.clone(),
                }),
                None => idle.push(vi as u32),
            }
        }
        st.assignment_digest = fnv(plans.iter().flat_map(|p| {
            std::iter::once(u32::MAX - p.vehicle.0).chain(p.requests.iter().map(|r| r.0))
        }));
        let unassigned_idx: Vec<u32> = (0..snap.requests.len() as u32)
            .filter(|&r| !covered[r as usize])
            .collect();
        st.assigned = snap.requests.len() - unassigned_idx.len();
        st.idle_vehicles = idle.len();
        let t = Instant::now();
        let reb = self.rebalancer.rebalance(&RebalanceInput {
            snapshot: snap,
            idle: &idle,
            unassigned: &unassigned_idx,
            oracle,
        });
        let moves = reb.moves;
        st.virtual_targets = reb.virtual_targets;
        st.rebalance_s = t.elapsed().as_secs_f64();
        st.rebalancing_moves = moves.len();
        EpochPlan {
            plans,
            moves,
            unassigned: unassigned_idx
                .iter()
                .map(|&r| snap.requests[r as usize].id)
                .collect(),
            stats: st,
        }
    }

    /// The ILP instance and, per column, whether it repeats the vehicle's earlier assignment.
    fn problem(
        &self,
        snap: &Snapshot,
        rtvg: &RtvGraph,
        st: &mut EpochStats,
    ) -> (AssignmentProblem, Vec<bool>) {
        let mut columns = Vec::new();
        let mut keep = Vec::new();
        let mut coverable = vec![false; snap.requests.len()];
        for (vi, vt) in rtvg.vehicles.iter().enumerate() {
            let v = &snap.vehicles[vi];
            let mut prev: Vec<RequestId> = v.assigned.clone();
            prev.sort_unstable();
            for (ti, trip) in vt.trips.iter().enumerate() {
                for &r in &trip.requests {
                    coverable[r as usize] = true;
                }
                let repeats = !prev.is_empty()
                    && trip.requests.len() == prev.len()
                    && trip
                        .requests
                        .iter()
                        .zip(&prev)
                        .all(|(&r, id)| snap.requests[r as usize].id == *id);
                keep.push(repeats);
                columns.push(Column {
                    vehicle: vi as u32,
                    trip: ti as u32,
                    requests: trip.requests.clone(),
                    cost: (trip.route.cost - vt.base.cost).as_secs_f64(),
                });
            }
        }
        let c_ko = self.cfg.c_ko_s;
        let slack = snap
            .requests
            .iter()
            .enumerate()
            .map(|(i, r)| match (r.assigned_to, coverable[i]) {
                (None, _) => Some(c_ko),
                (Some(_), true) => None,
                (Some(_), false) => {
                    st.lost_assigned += 1;
                    Some(c_ko * 1000.0)
                }
            })
            .collect();
        (
            AssignmentProblem {
                n_vehicles: snap.vehicles.len(),
                n_requests: snap.requests.len(),
                columns,
                slack,
            },
            keep,
        )
    }
}
