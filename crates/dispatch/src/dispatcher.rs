//! One epoch of dispatch: RV graph → RTV graph → assignment ILP → rebalancing.
//!
//! [`Dispatcher::dispatch`] runs the phases in that order; each is a named step below, and
//! [`EpochStats`] collects the figures each step produces.

use crate::assign::decompose::Decomposing;
use crate::assign::greedy;
use crate::assign::highs_solver::HighsSolver;
use crate::assign::{
    AssignmentProblem, AssignmentSolver, Column, RowPrices, Selection, SolverOutput,
};
use crate::cache::FeasibilityCache;
use crate::config::DispatchConfig;
use crate::planner::Planner;
use crate::rebalance::{self, Move, RebalanceInput, Rebalancer};
use crate::reuse::OrderMemory;
use crate::route::Route;
use crate::rtv::{self, RtvGraph};
use crate::rv::{self, RvGraph, RvStats};
use crate::snapshot::{PoolIdx, Snapshot, VehicleId};
use crate::DispatchError;
use ridepool_demand::history::HistoryModel;
use ridepool_demand::RequestId;
use ridepool_network::{Seconds, Times};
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

/// Figures of one epoch, as the paper reports them. Every field reaches `epochs.csv` (the
/// simulator's record destructures this struct exhaustively, and a test compares the CSV
/// header with these field names).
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
    /// Vehicles whose assigned requests (not yet picked up) were no trip of theirs any more,
    /// so that the trip they drive was no column (should be 0 with fixed times: the planner
    /// keeps the order a vehicle drives, [`crate::snapshot::VehicleState::planned`]).
    pub lost_trips: usize,
    /// Vehicles whose passengers-only route missed a deadline (should be 0).
    pub infeasible_base: usize,
    /// Planner search nodes (RV + RTV).
    pub search_nodes: u64,
    /// RTV candidates skipped because the feasibility cache knew them to be infeasible.
    pub rtv_known_infeasible: u64,
    /// RTV candidates not planned because the planner's test without the passengers on board
    /// refuted them.
    pub rtv_refuted: u64,
    /// RTV candidates not searched because the last epoch's cheapest order provably still
    /// is the cheapest (`reuse_orders`).
    pub rtv_reused: u64,
    /// Request pairs the RR scan did not plan because the cache knew them to be unshareable.
    pub rr_known_unshareable: u64,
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
    /// Candidate vehicles found over all requests: the single-request checks without the
    /// cache. With the cache and fixed times a request seen before is scanned only against its
    /// cached vehicles (`rv::candidates_among`), so there this counts those found among them.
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
    /// Legs asked for an hour outside the epoch's resolved horizon (answered exactly by
    /// plain Dijkstra; expected 0, set by the caller that resolved the horizon).
    pub travel_time_fallbacks: u64,
}

impl EpochStats {
    /// Takes the RV step's figures (every field, so a new one cannot be forgotten).
    fn record_rv(&mut self, rs: RvStats) {
        let RvStats {
            candidates,
            checks,
            shipped_kmeans,
            shipped_round_robin,
            unserviceable,
        } = rs;
        self.rv_candidates = candidates;
        self.rv_checks = checks;
        self.shipped_kmeans = shipped_kmeans;
        self.shipped_round_robin = shipped_round_robin;
        self.unserviceable = unserviceable;
    }

    /// The graphs' sizes and the digest of the trip sets.
    fn record_graphs(&mut self, snap: &Snapshot, rvg: &RvGraph, rtvg: &RtvGraph) {
        self.rv_edges = rvg.rv_edges();
        self.rr_edges = rvg.rr_edges();
        self.trips_by_size = rtvg.trips_by_size();
        self.rtv_truncated = rtvg.vehicles.iter().filter(|v| v.truncated).count();
        self.infeasible_base = rtvg.vehicles.iter().filter(|v| !v.base_feasible).count();
        self.search_nodes = rvg.search_nodes + rtvg.search_nodes();
        self.rtv_known_infeasible = rtvg.known_infeasible();
        self.rtv_refuted = rtvg.refuted();
        self.rtv_reused = rtvg.reused();
        self.rr_known_unshareable = rvg.known_unshareable;
        self.trips_digest = fnv(rtvg.vehicles.iter().enumerate().flat_map(|(v, vt)| {
            std::iter::once(u32::MAX - v as u32).chain(vt.trips.iter().flat_map(|t| {
                std::iter::once(u32::MAX).chain(t.requests.iter().map(|&r| snap.request(r).id.0))
            }))
        }));
    }
}

/// Frees `garbage` (an epoch's RV and RTV graphs) on a thread of the current rayon pool
/// while the caller goes on. The graphs hold some 10^5 allocations (routes, trips), most
/// made on the pool's threads, so freeing them on the caller's is mimalloc's slower
/// cross-thread path, and it was on the epoch's serial path: 2.6 % of the samples of a
/// one-thread run of the full day's 15:00-19:00 (`perf record`, the drops at the end of
/// [`Dispatcher::dispatch`]). Nothing reads them again, so no answer depends on when they go.
fn free_in_background<T: Send + 'static>(garbage: T) {
    rayon::spawn(move || drop(garbage));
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

/// What the assignment leaves for the plans and the rebalancer.
struct Outcome {
    plans: Vec<VehiclePlan>,
    /// Vehicles with no passengers and no trip, ascending.
    idle: Vec<VehicleId>,
    /// Pool requests no chosen trip covers, ascending.
    unassigned: Vec<PoolIdx>,
}

/// The RTV dispatcher.
pub struct Dispatcher {
    cfg: DispatchConfig,
    solver: Box<dyn AssignmentSolver>,
    rebalancer: Box<dyn Rebalancer>,
    cache: Mutex<FeasibilityCache>,
    prices: Mutex<PriceMemory>,
    /// The last epoch's RTV graph (with `reuse_orders`).
    orders: Mutex<OrderMemory>,
}

/// The row prices of the last epoch's LP relaxation, by vehicle and by request id: the next
/// epoch's [`AssignmentProblem::hint`]. Where the pricing LP starts depends on them, not
/// its optimum; from one epoch to the next most vehicles and requests are the same and
/// their duals change little, so a start chosen by them needs few columns priced in.
///
/// Which optimal vertex the LP ends at may depend on the start, so a run's answers depend on
/// its own earlier epochs and on nothing else: prices are handed on only to a later epoch
/// than the one they come from. A run replayed from its start by a dispatcher that ran
/// later epochs before (a service rebuilding its state from its log) so starts without a
/// hint, as the run did, and repeats it exactly; an epoch solved again (a benchmark's
/// iterations on one snapshot) gets none either.
#[derive(Debug, Default)]
struct PriceMemory {
    /// The epoch the prices come from.
    time: Option<Seconds>,
    /// Per vehicle (`VehicleId` index).
    vehicle: Vec<Option<f64>>,
    /// Per request still in the pool.
    request: std::collections::HashMap<RequestId, f64>,
}

impl PriceMemory {
    /// The hint for `snap`'s rows, if the prices come from an earlier epoch.
    fn hint(&self, snap: &Snapshot) -> Option<RowPrices> {
        self.time.filter(|&t| t < snap.now)?;
        Some(RowPrices {
            vehicle: (0..snap.vehicles.len())
                .map(|v| self.vehicle.get(v).copied().flatten())
                .collect(),
            request: snap
                .requests
                .iter()
                .map(|r| self.request.get(&r.id).copied())
                .collect(),
        })
    }

    /// Keeps `prices` (of `snap`'s rows) for the next epoch, or forgets all without them.
    fn remember(&mut self, snap: &Snapshot, prices: Option<RowPrices>) {
        let prices = prices.unwrap_or_default();
        self.time = Some(snap.now);
        self.vehicle = prices.vehicle;
        self.request = snap
            .requests
            .iter()
            .zip(prices.request)
            .filter_map(|(r, y)| Some((r.id, y?)))
            .collect();
    }
}

impl Dispatcher {
    /// The default solver (HiGHS behind the exact decomposition) and the configured rebalancer.
    /// Proactive rebalancing needs the history model: without one this is an error, never a
    /// silent downgrade.
    pub fn new(cfg: DispatchConfig, history: Option<&HistoryModel>) -> Result<Self, DispatchError> {
        Self::with_solver(cfg, history, Box::new(Decomposing::new(HighsSolver)))
    }

    /// With a chosen solver and the configured rebalancer (as [`Dispatcher::new`]).
    pub fn with_solver(
        cfg: DispatchConfig,
        history: Option<&HistoryModel>,
        solver: Box<dyn AssignmentSolver>,
    ) -> Result<Self, DispatchError> {
        let rebalancer = rebalance::build(&cfg, history)?;
        Ok(Self::with_parts(cfg, solver, rebalancer))
    }

    /// With a chosen solver and rebalancer (fault injection, custom policies).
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
            prices: Mutex::new(PriceMemory::default()),
            orders: Mutex::new(OrderMemory::default()),
        }
    }

    /// Times the feasibility cache was cleared by a travel-time change.
    pub fn cache_invalidations(&self) -> u64 {
        self.cache.lock().map_or(0, |c| c.invalidations)
    }

    /// The configuration.
    pub fn config(&self) -> &DispatchConfig {
        &self.cfg
    }

    fn planner<'a>(&self, times: &'a Times<'a>) -> Planner<'a> {
        Planner::new(
            times,
            self.cfg.tuning.planner.clone(),
            self.cfg.techniques.pruning,
        )
    }

    fn rv(&self, planner: &Planner<'_>, snap: &Snapshot) -> (RvGraph, RvStats) {
        if self.cfg.techniques.cache {
            let mut guard = self.cache.lock().unwrap_or_else(|p| p.into_inner());
            rv::build(planner, snap, &self.cfg, Some(&mut guard))
        } else {
            rv::build(planner, snap, &self.cfg, None)
        }
    }

    fn rtv(&self, planner: &Planner<'_>, snap: &Snapshot, rvg: &RvGraph) -> RtvGraph {
        let orders = self.orders.lock().unwrap_or_else(|p| p.into_inner());
        let memory = self.cfg.tuning.planner.reuse_orders.then_some(&*orders);
        if self.cfg.techniques.cache {
            let mut guard = self.cache.lock().unwrap_or_else(|p| p.into_inner());
            rtv::build_cached(planner, snap, rvg, &self.cfg, &mut guard, memory)
        } else {
            rtv::build(planner, snap, rvg, &self.cfg, memory)
        }
    }

    /// Keeps this epoch's RTV graph for the next one (with `reuse_orders` and fixed times;
    /// otherwise there is nothing to keep) and frees what is no longer needed.
    fn keep_orders(&self, snap: &Snapshot, times: &Times<'_>, rvg: RvGraph, rtvg: RtvGraph) {
        let mut orders = self.orders.lock().unwrap_or_else(|p| p.into_inner());
        let unused = if self.cfg.tuning.planner.reuse_orders && times.is_fixed() {
            (orders.remember(snap, rtvg), None)
        } else {
            (orders.forget(), Some(rtvg))
        };
        free_in_background((rvg, unused));
    }

    /// RV and RTV graphs (for tests and benchmarks; uses and updates the cache like an epoch).
    pub fn graphs(&self, snap: &Snapshot, times: &Times<'_>) -> (RvGraph, RtvGraph) {
        let planner = self.planner(times);
        let (rvg, _) = self.rv(&planner, snap);
        let rtvg = self.rtv(&planner, snap, &rvg);
        (rvg, rtvg)
    }

    /// Runs one epoch.
    pub fn dispatch(&self, snap: &Snapshot, times: &Times<'_>) -> EpochPlan {
        let mut st = EpochStats {
            pool: snap.requests.len(),
            ..Default::default()
        };
        let planner = self.planner(times);
        let t = Instant::now();
        let (rvg, rs) = self.rv(&planner, snap);
        st.rv_s = t.elapsed().as_secs_f64();
        st.record_rv(rs);
        let t = Instant::now();
        let rtvg = self.rtv(&planner, snap, &rvg);
        st.rtv_s = t.elapsed().as_secs_f64();
        let plan = self.finish(snap, times, &rvg, &rtvg, st);
        self.keep_orders(snap, times, rvg, rtvg);
        plan
    }

    /// Assignment and rebalancing on given graphs: choose the trips, build the plans, move the
    /// idle vehicles.
    pub fn finish(
        &self,
        snap: &Snapshot,
        times: &Times<'_>,
        rvg: &RvGraph,
        rtvg: &RtvGraph,
        mut st: EpochStats,
    ) -> EpochPlan {
        st.record_graphs(snap, rvg, rtvg);
        let t = Instant::now();
        let (problem, keep) = self.problem(snap, rtvg, &mut st);
        let (selection, prices) = self.choose_selection(&problem, &keep, rtvg, &mut st);
        self.prices
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remember(snap, prices);
        st.ilp_s = t.elapsed().as_secs_f64();
        let out = build_plans(snap, rtvg, &problem, &selection);
        st.assignment_digest = fnv(out.plans.iter().flat_map(|p| {
            std::iter::once(u32::MAX - p.vehicle.0).chain(p.requests.iter().map(|r| r.0))
        }));
        st.assigned = snap.requests.len() - out.unassigned.len();
        st.idle_vehicles = out.idle.len();
        let moves = self.rebalance(snap, times, &out, &mut st);
        EpochPlan {
            plans: out.plans,
            moves,
            unassigned: out.unassigned.iter().map(|&r| snap.request(r).id).collect(),
            stats: st,
        }
    }

    /// The assignment to apply: the solver's, if it is valid and no worse than the greedy warm
    /// start; the greedy one otherwise (with the reason in the status). Also the row prices
    /// the solver returned, if it returned any.
    fn choose_selection(
        &self,
        problem: &AssignmentProblem,
        keep: &[bool],
        rtvg: &RtvGraph,
        st: &mut EpochStats,
    ) -> (Selection, Option<RowPrices>) {
        let warm = greedy::solve(problem, keep);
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
            Ok(SolverOutput {
                columns: Vec::new(),
                status: "Empty".into(),
                gap: 0.0,
                prices: None,
            })
        } else {
            self.solver.solve(problem, &warm, &self.cfg.tuning.solver)
        };
        let mut prices = None;
        let selection = match solved {
            Ok(out) => {
                prices = out.prices;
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
        (selection, prices)
    }

    /// Rebalancing moves for the vehicles the assignment left idle.
    fn rebalance(
        &self,
        snap: &Snapshot,
        times: &Times<'_>,
        out: &Outcome,
        st: &mut EpochStats,
    ) -> Vec<Move> {
        let t = Instant::now();
        let reb = self.rebalancer.rebalance(&RebalanceInput {
            snapshot: snap,
            idle: &out.idle,
            unassigned: &out.unassigned,
            times,
        });
        st.virtual_targets = reb.virtual_targets;
        st.rebalance_s = t.elapsed().as_secs_f64();
        st.rebalancing_moves = reb.moves.len();
        reb.moves
    }

    /// The ILP weight of a must (an assigned request left unserved, a vehicle left without a
    /// trip it needs): more than any trade-off of delays and rejections can win.
    fn must_weight(&self) -> f64 {
        1000.0 * self.cfg.tuning.c_ko_s
    }

    /// The ILP instance and, per column, whether it repeats the vehicle's earlier assignment.
    /// The ILP's rows are its own index space (`assign` also builds sub-problems with local
    /// rows); here vehicle row `i` is `VehicleId(i)` and request row `j` is `PoolIdx(j)`, and
    /// this function and [`build_plans`] are the only places that convert.
    fn problem(
        &self,
        snap: &Snapshot,
        rtvg: &RtvGraph,
        st: &mut EpochStats,
    ) -> (AssignmentProblem, Vec<bool>) {
        let trips = rtvg.vehicles.iter().map(|vt| vt.trips.len()).sum();
        let mut columns = Vec::with_capacity(trips);
        let mut keep = Vec::with_capacity(trips);
        let mut coverable = vec![false; snap.requests.len()];
        // A vehicle whose passengers-only route would miss a deadline must keep a trip. With
        // fixed times this never arises (removing stops only makes the rest earlier). With
        // hourly times it can: removing a pickup moves the later legs into an earlier,
        // slower hour, while the route that keeps it (its earlier assignment, re-planned the
        // same) is still feasible. Every column of such a vehicle gets a bonus no trade-off
        // outweighs, so "no trip" is never chosen while it has one.
        let must_keep = self.must_weight();
        for (v, vt) in snap.vehicles.iter().zip(&rtvg.vehicles) {
            let mut prev: Vec<RequestId> = v.assigned.clone();
            prev.sort_unstable();
            let bonus = if vt.base_feasible { 0.0 } else { must_keep };
            let mut kept = false;
            for (ti, trip) in vt.trips.iter().enumerate() {
                for &r in &trip.requests {
                    coverable[r.idx()] = true;
                }
                let repeats = !prev.is_empty()
                    && trip.requests.len() == prev.len()
                    && trip
                        .requests
                        .iter()
                        .zip(&prev)
                        .all(|(&r, id)| snap.request(r).id == *id);
                kept |= repeats;
                keep.push(repeats);
                columns.push(Column {
                    vehicle: v.id.0,
                    trip: ti as u32,
                    requests: trip.requests.iter().map(|r| r.0).collect(),
                    cost: (trip.route.cost - vt.base.cost).as_secs_f64() - bonus,
                });
            }
            if !prev.is_empty() && !kept {
                st.lost_trips += 1;
            }
        }
        let c_ko = self.cfg.tuning.c_ko_s;
        let slack = snap
            .requests
            .iter()
            .zip(&coverable)
            .map(|(r, &coverable)| match (r.assigned_to, coverable) {
                (None, _) => Some(c_ko),
                (Some(_), true) => None,
                (Some(_), false) => {
                    st.lost_assigned += 1;
                    Some(self.must_weight())
                }
            })
            .collect();
        let hint = self
            .prices
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .hint(snap);
        (
            AssignmentProblem {
                n_vehicles: snap.vehicles.len(),
                n_requests: snap.requests.len(),
                columns,
                slack,
                hint,
            },
            keep,
        )
    }
}

/// Plans from a selection: the chosen trips, passengers-only routes for the other vehicles
/// with passengers; the rest are idle.
fn build_plans(
    snap: &Snapshot,
    rtvg: &RtvGraph,
    problem: &AssignmentProblem,
    selection: &Selection,
) -> Outcome {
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
    for ((v, vt), choice) in snap.vehicles.iter().zip(&rtvg.vehicles).zip(chosen) {
        match choice {
            Some(ti) => {
                let trip = &vt.trips[ti];
                plans.push(VehiclePlan {
                    vehicle: v.id,
                    requests: trip.requests.iter().map(|&r| snap.request(r).id).collect(),
                    route: trip.route.clone(),
                });
            }
            None if !v.onboard.is_empty() => plans.push(VehiclePlan {
                vehicle: v.id,
                requests: Vec::new(),
                route: vt.base.clone(),
            }),
            None => idle.push(v.id),
        }
    }
    let unassigned = snap.pool_indices().filter(|r| !covered[r.idx()]).collect();
    Outcome {
        plans,
        idle,
        unassigned,
    }
}
