//! The epoch loop.
//!
//! Every `epoch_s`: requests that arrived join the pool; waiting requests whose pickup
//! deadline has passed are rejected; vehicles are snapshotted at the next node they reach;
//! the dispatcher assigns trips and rebalancing moves; vehicles then drive until the next
//! epoch, picking up and dropping off at the exact times their routes reach the stops. After
//! the window no request arrives and the loop runs on until every request has ended.

use crate::audit::{AuditRequest, Auditor};
use crate::events::{Event, Purpose};
use crate::fleet::{PassengerInfo, Vehicle};
use crate::metrics::{mean, percentile, EpochRecord, RequestRecord, Status, Summary};
use ridepool_demand::{Request, RequestId, TimeWindow};
use ridepool_dispatch::{Dispatcher, Passenger, PoolRequest, Snapshot, VehicleId};
use ridepool_network::{NodeId, RoadNetwork, Seconds, TravelTimeOracle};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Where a request is in its life.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Future,
    Waiting,
    Assigned(VehicleId),
    Onboard(VehicleId),
    Served,
    Rejected,
}

#[derive(Clone, Debug)]
struct ReqState {
    phase: Phase,
    direct: Seconds,
    vehicle: Option<VehicleId>,
    pickup: Option<Seconds>,
    dropoff: Option<Seconds>,
}

/// The run's fixed parameters.
#[derive(Clone, Debug)]
pub struct RunParams {
    /// Simulated window.
    pub window: TimeWindow,
    /// Epoch length.
    pub epoch: Seconds,
    /// Ω.
    pub omega: Seconds,
    /// Δ.
    pub delta: Seconds,
    /// Seats per vehicle.
    pub capacity: u8,
    /// Run the auditor.
    pub audit: bool,
    /// Keep a copy of the dispatcher's input at this epoch time (for benchmarks and studies).
    pub capture_at: Option<Seconds>,
}

/// Progress after each epoch.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Simulated time.
    pub time: Seconds,
    /// Served so far.
    pub served: usize,
    /// Ended (served or rejected) so far.
    pub ended: usize,
    /// Requests in the run.
    pub total: usize,
    /// Last epoch's dispatch wall time, s.
    pub epoch_s: f64,
}

/// Everything a run produces.
#[derive(Clone, Debug)]
pub struct SimResult {
    /// Per request, by id.
    pub requests: Vec<RequestRecord>,
    /// Per epoch.
    pub epochs: Vec<EpochRecord>,
    /// Summary (method and scenario fields filled by the caller).
    pub summary: Summary,
    /// First auditor messages, if any.
    pub audit_messages: Vec<String>,
    /// The snapshot captured at `RunParams::capture_at`.
    pub captured: Option<Snapshot>,
}

struct Table<'a> {
    requests: &'a [Request],
    state: &'a [ReqState],
    delta: Seconds,
}

impl PassengerInfo for Table<'_> {
    fn passenger(&self, r: RequestId) -> Passenger {
        let q = &self.requests[r.idx()];
        let s = &self.state[r.idx()];
        Passenger {
            request: r,
            destination: q.destination,
            deadline: q.time + s.direct + self.delta,
            ideal_dropoff: q.time + s.direct,
        }
    }
}

/// Runs a simulation. `requests` must be sorted by time with `requests[i].id == RequestId(i)`.
/// `stop` interrupts the run between epochs (the result is then marked incomplete).
#[allow(clippy::too_many_arguments)]
pub fn run(
    net: &RoadNetwork,
    oracle: &dyn TravelTimeOracle,
    dispatcher: &Dispatcher,
    requests: &[Request],
    fleet_start: &[NodeId],
    p: &RunParams,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> SimResult {
    let wall = Instant::now();
    let mut state: Vec<ReqState> = requests
        .iter()
        .map(|r| ReqState {
            phase: Phase::Future,
            direct: oracle.tt(r.origin, r.destination),
            vehicle: None,
            pickup: None,
            dropoff: None,
        })
        .collect();
    let mut fleet: Vec<Vehicle> = fleet_start
        .iter()
        .enumerate()
        .map(|(i, &n)| Vehicle::new(VehicleId(i as u32), p.capacity, n, p.window.start))
        .collect();
    let mut auditor = p.audit.then(|| {
        let reqs = requests
            .iter()
            .zip(&state)
            .map(|(r, s)| AuditRequest {
                origin: r.origin,
                destination: r.destination,
                time: r.time,
                direct: s.direct,
            })
            .collect();
        let start: Vec<(NodeId, u8)> = fleet_start.iter().map(|&n| (n, p.capacity)).collect();
        Auditor::new(net, reqs, p.omega, p.delta, &start, p.window.start)
    });
    let mut epochs = Vec::new();
    let (mut km, mut empty_km, mut rebal_km, mut pass_km) = (0.0, 0.0, 0.0, 0.0);
    let mut next = 0usize;
    let mut lo = 0usize;
    let mut ended = 0usize;
    let mut served = 0usize;
    let mut t = p.window.start;
    let mut events: Vec<Event> = Vec::new();
    let mut complete = true;
    let mut captured = None;
    loop {
        if stop.load(Ordering::Relaxed) {
            complete = false;
            break;
        }
        events.clear();
        // Arrivals.
        let first_new = next;
        while next < requests.len() && requests[next].time <= t {
            state[next].phase = Phase::Waiting;
            next += 1;
        }
        // Requests before `lo` are on board or ended: the scans below start there.
        while lo < next
            && matches!(
                state[lo].phase,
                Phase::Onboard(_) | Phase::Served | Phase::Rejected
            )
        {
            lo += 1;
        }
        // Rejections: unassigned requests whose pickup deadline has passed.
        for (i, s) in state.iter_mut().enumerate().take(next).skip(lo) {
            if s.phase == Phase::Waiting && requests[i].time + p.omega < t {
                s.phase = Phase::Rejected;
                ended += 1;
                events.push(Event::Reject {
                    request: RequestId(i as u32),
                    time: t,
                });
            }
        }
        // Pool and snapshot.
        let pool: Vec<PoolRequest> = state
            .iter()
            .enumerate()
            .take(next)
            .skip(lo)
            .filter_map(|(i, s)| {
                let assigned_to = match s.phase {
                    Phase::Waiting => None,
                    Phase::Assigned(v) => Some(v),
                    _ => return None,
                };
                let r = &requests[i];
                Some(PoolRequest {
                    id: r.id,
                    origin: r.origin,
                    destination: r.destination,
                    time: r.time,
                    direct: s.direct,
                    pickup_deadline: r.time + p.omega,
                    dropoff_deadline: r.time + s.direct + p.delta,
                    assigned_to,
                })
            })
            .collect();
        let occupancy = {
            let mut h = vec![0usize; p.capacity as usize + 1];
            for v in &fleet {
                h[v.onboard.len().min(p.capacity as usize)] += 1;
            }
            h.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(";")
        };
        let snap = Snapshot {
            now: t,
            vehicles: fleet.iter().map(|v| v.snapshot(t)).collect(),
            requests: pool,
            travel_time_version: 0,
        };
        if p.capture_at == Some(t) {
            captured = Some(snap.clone());
        }
        let t_dispatch = Instant::now();
        let plan = dispatcher.dispatch(&snap, oracle);
        let epoch_s = t_dispatch.elapsed().as_secs_f64();

        // Apply: routes, then rebalancing, then everyone else stops after the current edge.
        let mut has_plan = vec![false; fleet.len()];
        let mut now_assigned = vec![false; requests.len()];
        for vp in &plan.plans {
            let v = &mut fleet[vp.vehicle.idx()];
            v.set_route(oracle, net, &vp.route, &vp.requests, t);
            has_plan[vp.vehicle.idx()] = true;
            for r in &vp.requests {
                state[r.idx()].phase = Phase::Assigned(vp.vehicle);
                now_assigned[r.idx()] = true;
            }
        }
        for r in &snap.requests {
            if r.assigned_to.is_some() && !now_assigned[r.id.idx()] {
                state[r.id.idx()].phase = Phase::Waiting;
            }
        }
        for m in &plan.moves {
            let v = &mut fleet[m.vehicle.idx()];
            if !has_plan[m.vehicle.idx()] && v.onboard.is_empty() {
                v.set_rebalance(oracle, net, m.target, t);
                has_plan[m.vehicle.idx()] = true;
            }
        }
        for (i, v) in fleet.iter_mut().enumerate() {
            if !has_plan[i] && !v.rebalancing {
                v.stop_after_edge();
            }
        }
        let rebalancing_vehicles = fleet.iter().filter(|v| v.rebalancing).count();

        // Drive until the next epoch.
        let t_next = t + p.epoch;
        {
            let table = Table {
                requests,
                state: &state,
                delta: p.delta,
            };
            for v in &mut fleet {
                v.advance(t_next, &table, &mut events);
            }
        }
        for e in &events {
            match *e {
                Event::Move {
                    from,
                    to,
                    load,
                    purpose,
                    ..
                } => {
                    let len = net.edge_length_m(from, to).unwrap_or(0.0) / 1000.0;
                    km += len;
                    pass_km += len * load as f64;
                    if load == 0 {
                        empty_km += len;
                    }
                    if purpose == Purpose::Rebalancing {
                        rebal_km += len;
                    }
                }
                Event::Pickup {
                    vehicle,
                    request,
                    time,
                    ..
                } => {
                    let s = &mut state[request.idx()];
                    s.phase = Phase::Onboard(vehicle);
                    s.pickup = Some(time);
                    s.vehicle = Some(vehicle);
                }
                Event::Dropoff { request, time, .. } => {
                    let s = &mut state[request.idx()];
                    s.phase = Phase::Served;
                    s.dropoff = Some(time);
                    ended += 1;
                    served += 1;
                }
                Event::Reject { .. } => {}
            }
        }
        if let Some(a) = auditor.as_mut() {
            a.check(&events);
        }
        let st = &plan.stats;
        epochs.push(EpochRecord {
            time_s: t.as_secs_f64(),
            new_requests: next - first_new,
            pool: st.pool,
            rv_edges: st.rv_edges,
            rr_edges: st.rr_edges,
            trips_by_size: st
                .trips_by_size
                .iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(";"),
            ilp_columns: st.ilp_columns,
            ilp_rows: st.ilp_rows,
            ilp_status: st.ilp_status.clone(),
            ilp_fallback: st.ilp_fallback,
            ilp_gap: st.ilp_gap,
            greedy_objective: st.greedy_objective,
            objective: st.objective,
            assigned: st.assigned,
            idle_vehicles: st.idle_vehicles,
            rebalancing_vehicles,
            rebalancing_moves: st.rebalancing_moves,
            occupancy,
            search_nodes: st.search_nodes,
            lost_assigned: st.lost_assigned,
            rv_s: st.rv_s,
            rtv_s: st.rtv_s,
            ilp_s: st.ilp_s,
            rebalance_s: st.rebalance_s,
            epoch_s,
            rv_checks: st.rv_checks,
            rv_candidates: st.rv_candidates,
            shipped_kmeans: st.shipped_kmeans,
            shipped_round_robin: st.shipped_round_robin,
            virtual_targets: st.virtual_targets,
            trips_digest: format!("{:016x}", st.trips_digest),
            assignment_digest: format!("{:016x}", st.assignment_digest),
        });
        progress(&Progress {
            time: t_next,
            served,
            ended,
            total: requests.len(),
            epoch_s,
        });
        t = t_next;
        if t >= p.window.end && next == requests.len() && ended == requests.len() {
            break;
        }
        if t > p.window.end + Seconds::new(2 * 86_400) {
            // Cannot happen with consistent plans; never loop forever.
            complete = false;
            break;
        }
    }
    if let Some(a) = auditor.as_mut() {
        if complete {
            a.finish();
        }
    }
    let records: Vec<RequestRecord> = requests
        .iter()
        .zip(&state)
        .map(|(r, s)| {
            let status = if s.phase == Phase::Served {
                Status::Served
            } else {
                Status::Rejected
            };
            let wait = s.pickup.map(|pk| pk - r.time);
            let total = s.dropoff.map(|d| d - (r.time + s.direct));
            RequestRecord {
                id: r.id.0,
                source_id: r.source_id,
                request_time_s: r.time.as_secs_f64(),
                origin: net.external_id(r.origin),
                destination: net.external_id(r.destination),
                direct_s: s.direct.as_secs_f64(),
                status,
                vehicle: s.vehicle.map(|v| v.0),
                pickup_s: s.pickup.map(Seconds::as_secs_f64),
                dropoff_s: s.dropoff.map(Seconds::as_secs_f64),
                wait_s: wait.map(Seconds::as_secs_f64),
                in_vehicle_delay_s: total.zip(wait).map(|(a, b)| (a - b).as_secs_f64()),
                total_delay_s: total.map(Seconds::as_secs_f64),
            }
        })
        .collect();
    let served_recs: Vec<&RequestRecord> = records
        .iter()
        .filter(|r| r.status == Status::Served)
        .collect();
    let col = |f: fn(&RequestRecord) -> Option<f64>| {
        served_recs.iter().filter_map(|r| f(r)).collect::<Vec<_>>()
    };
    // Epoch times over the request window only (as a run that stops at the window's end would
    // see them); the drain after it, with an emptying pool, is left out.
    let window_end = p.window.end.as_secs_f64();
    let times: Vec<f64> = epochs
        .iter()
        .filter(|e| e.time_s < window_end)
        .map(|e| e.epoch_s)
        .collect();
    let summary = Summary {
        n_requests: records.len(),
        n_served: served_recs.len(),
        n_rejected: records.len() - served_recs.len(),
        service_rate: if records.is_empty() {
            f64::NAN
        } else {
            served_recs.len() as f64 / records.len() as f64
        },
        mean_wait_s: mean(&col(|r| r.wait_s)),
        mean_in_vehicle_delay_s: mean(&col(|r| r.in_vehicle_delay_s)),
        mean_total_delay_s: mean(&col(|r| r.total_delay_s)),
        n_epochs: epochs.len(),
        mean_epoch_s: mean(&times),
        p95_epoch_s: percentile(&times, 0.95),
        max_epoch_s: times.iter().copied().fold(f64::NAN, f64::max),
        vehicle_km: km,
        empty_km,
        rebalancing_km: rebal_km,
        mean_occupancy: if km > 0.0 { pass_km / km } else { 0.0 },
        audit_violations: auditor.as_ref().map_or(0, Auditor::total),
        audit_by_kind: auditor
            .as_ref()
            .map(|a| a.counts().clone())
            .unwrap_or_default(),
        audited: auditor.is_some(),
        ilp_fallbacks: epochs.iter().filter(|e| e.ilp_fallback).count(),
        search_nodes: epochs.iter().map(|e| e.search_nodes).sum(),
        rv_checks: epochs.iter().map(|e| e.rv_checks as u64).sum(),
        shipped_kmeans: epochs.iter().map(|e| e.shipped_kmeans as u64).sum(),
        shipped_round_robin: epochs.iter().map(|e| e.shipped_round_robin as u64).sum(),
        phase_s: [
            epochs.iter().map(|e| e.rv_s).sum(),
            epochs.iter().map(|e| e.rtv_s).sum(),
            epochs.iter().map(|e| e.ilp_s).sum(),
            epochs.iter().map(|e| e.rebalance_s).sum(),
        ],
        wall_s: wall.elapsed().as_secs_f64(),
        complete,
        ..Default::default()
    };
    SimResult {
        requests: records,
        epochs,
        summary,
        audit_messages: auditor.map(|a| a.messages().to_vec()).unwrap_or_default(),
        captured,
    }
}
