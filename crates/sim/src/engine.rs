//! The epoch loop.
//!
//! Every `epoch_s` the loop takes these steps, each a method of [`EpochLoop`]:
//!
//! 1. **admit arrivals**: requests whose time has come join the pool;
//! 2. **reject expired**: waiting (unassigned) requests whose pickup deadline has passed end;
//! 3. **snapshot**: vehicles at the next node they reach, the open requests;
//! 4. **dispatch**: the dispatcher assigns trips and rebalancing moves;
//! 5. **apply the plan**: routes first, then rebalancing moves; everyone else stops after the
//!    current edge;
//! 6. **drive** until the next epoch, picking up and dropping off at the exact times the
//!    routes reach the stops;
//! 7. **account events**: request phases, distances;
//! 8. **record** the epoch (and audit its events).
//!
//! After the window no request arrives and the loop runs on until every request has ended.
//! [`EpochLoop::finish`] then turns the state into per-request records and the summary.

use crate::audit::{AuditRequest, Auditor};
use crate::events::{Event, Purpose};
use crate::fleet::{PassengerInfo, Vehicle};
use crate::hooks::{validate_moves, HookError, Hooks, NoHooks, RebalanceView};
use crate::metrics::{join, EpochRecord, LoopFacts, RequestRecord, Status, Summary};
use crate::trajectory::{Recorder, Trajectories};
use rayon::prelude::*;
use ridepool_demand::{Request, RequestId, TimeWindow};
use ridepool_dispatch::config::ServiceLimits;
use ridepool_dispatch::{Dispatcher, EpochPlan, Passenger, PoolRequest, Snapshot, VehicleId};
use ridepool_network::oracle::hour_of;
use ridepool_network::{NodeId, RoadNetwork, Seconds, TravelTimes};
use std::borrow::Cow;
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
    Declined,
}

#[derive(Clone, Debug)]
struct ReqState {
    phase: Phase,
    direct: Seconds,
    vehicle: Option<VehicleId>,
    pickup: Option<Seconds>,
    dropoff: Option<Seconds>,
    rejected: Option<Seconds>,
}

impl ReqState {
    /// A request whose time has not come, `direct` its shortest travel time.
    fn future(direct: Seconds) -> Self {
        ReqState {
            phase: Phase::Future,
            direct,
            vehicle: None,
            pickup: None,
            dropoff: None,
            rejected: None,
        }
    }
}

/// Why a live input ([`EpochLoop::submit`], [`EpochLoop::add_vehicle`]) was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LiveError {
    /// A node index outside the network.
    #[error("node is not in the network")]
    UnknownNode,
    /// Requests must come in time order.
    #[error("request time {time} is before the last request's {last}")]
    OutOfOrder {
        /// The request's time.
        time: Seconds,
        /// The latest known request time.
        last: Seconds,
    },
    /// The epoch that should have seen the request already ran.
    #[error("request time {time} is not after the last epoch ({epoch})")]
    Late {
        /// The request's time.
        time: Seconds,
        /// The last epoch's time.
        epoch: Seconds,
    },
    /// A party size outside `1..=MAX_SEATS`.
    #[error("seats {0} is not in 1..={max}", max = ridepool_demand::MAX_SEATS)]
    Seats(u8),
    /// No such vehicle.
    #[error("no such vehicle")]
    UnknownVehicle,
    /// No such request.
    #[error("no such request")]
    UnknownRequest,
    /// A stop report for a request that is not assigned to (pickup) or on board (drop-off)
    /// this vehicle.
    #[error("the request is not assigned to this vehicle (pickup) or on board it (drop-off)")]
    NotThisVehiclesStop,
    /// Trajectories are recorded for a fixed fleet.
    #[error("the fleet is fixed while trajectories are recorded")]
    FixedFleet,
    /// An epoch is begun and not committed ([`EpochLoop::begin_epoch`]).
    #[error("an epoch is being dispatched")]
    EpochInFlight,
}

/// An epoch begun ([`EpochLoop::begin_epoch`]): arrivals admitted, expired requests rejected,
/// the dispatcher's input made. The plan for it may be computed anywhere (the loop is not
/// needed); [`EpochLoop::commit_epoch`] carries it out.
pub struct BegunEpoch {
    snap: Snapshot,
    /// `snap.horizon()`: the instants its legs can depart in.
    horizon: (Seconds, Seconds),
    new_requests: usize,
    occupancy: String,
}

/// Where a request stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RequestStatus {
    /// Not yet assigned (or its time has not come).
    Waiting,
    /// Assigned to a vehicle that has not picked it up yet.
    Assigned(VehicleId),
    /// On board since `pickup`.
    Onboard {
        /// The vehicle.
        vehicle: VehicleId,
        /// Pickup time.
        pickup: Seconds,
    },
    /// Dropped off.
    Served {
        /// The vehicle.
        vehicle: VehicleId,
        /// Pickup time.
        pickup: Seconds,
        /// Drop-off time.
        dropoff: Seconds,
    },
    /// Not picked up within Ω; rejected at this time.
    Rejected(Seconds),
    /// Declined on arrival by an acceptance rule.
    Declined,
}

/// The run's fixed parameters.
#[derive(Clone, Debug)]
pub struct RunParams {
    /// Simulated window.
    pub window: TimeWindow,
    /// Epoch length.
    pub epoch: Seconds,
    /// Ω and Δ.
    pub limits: ServiceLimits,
    /// Seats per vehicle.
    pub capacity: u8,
    /// Run the auditor.
    pub audit: bool,
    /// Keep a copy of the dispatcher's input at this epoch time (for benchmarks and studies).
    pub capture_at: Option<Seconds>,
    /// Record trajectories and plan changes ([`crate::trajectory`]).
    pub trajectories: bool,
}

/// Progress after each epoch.
#[derive(Clone, Copy, Debug, Default)]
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
    /// Legs and plan changes, when `RunParams::trajectories` asked for them.
    pub trajectories: Option<Trajectories>,
}

/// The inputs of a run.
#[derive(Clone, Copy)]
pub struct RunInputs<'a> {
    /// The network (edges and lengths).
    pub net: &'a RoadNetwork,
    /// Its travel times (fixed or hourly).
    pub times: &'a TravelTimes,
    /// Requests sorted by time, `requests[i].id == RequestId(i)`.
    pub requests: &'a [Request],
    /// Initial vehicle nodes.
    pub fleet_start: &'a [NodeId],
}

/// Passenger facts the fleet needs at pickup (deadline and ideal drop-off).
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
            seats: q.seats,
        }
    }
}

/// Distances driven so far, km.
#[derive(Clone, Copy, Debug, Default)]
struct Distances {
    all: f64,
    empty: f64,
    rebalancing: f64,
    /// Passenger-km (km × load).
    passenger: f64,
}

/// The loop's state between epochs.
pub struct EpochLoop<'a> {
    inp: RunInputs<'a>,
    /// The run's requests, `requests[i].id == RequestId(i)`: the input's, borrowed, plus any
    /// submitted live ([`EpochLoop::submit`]), which makes it owned.
    requests: Cow<'a, [Request]>,
    p: &'a RunParams,
    dispatcher: &'a Dispatcher,
    state: Vec<ReqState>,
    fleet: Vec<Vehicle>,
    auditor: Option<Auditor<'a>>,
    epochs: Vec<EpochRecord>,
    distances: Distances,
    /// Requests before `next` have arrived.
    next: usize,
    /// Requests before `lo` are on board or ended: the scans start there.
    lo: usize,
    ended: usize,
    served: usize,
    /// The epoch time.
    t: Seconds,
    /// This epoch's events.
    events: Vec<Event>,
    captured: Option<Snapshot>,
    recorder: Option<Recorder>,
    /// An epoch is begun and not committed: live inputs wait.
    in_flight: bool,
}

/// Step 4 of an epoch: the dispatcher's plan for `begun`, and its wall time in seconds.
pub fn dispatch_epoch(
    dispatcher: &Dispatcher,
    times: &TravelTimes,
    begun: &BegunEpoch,
) -> (EpochPlan, f64) {
    let t = Instant::now();
    let (from, to) = begun.horizon;
    let view = times.view(from, to);
    let mut plan = dispatcher.dispatch(&begun.snap, &view);
    plan.stats.travel_time_fallbacks = view.fallbacks();
    (plan, t.elapsed().as_secs_f64())
}

/// `t*_r` of every request: the direct time of the hour it is made in (asked hour by hour, so
/// that hourly times hold one hour's oracle at a time beyond the budget; each hour's requests
/// in parallel, which matters where a query is not a lookup: on the 250,000-node grid each
/// request's two CCH labels took ~0.8 ms, 3 s single-threaded for its 3,864 requests).
fn direct_times(times: &TravelTimes, requests: &[Request]) -> Vec<Seconds> {
    let mut out = vec![Seconds::ZERO; requests.len()];
    let mut by_hour: Vec<Vec<usize>> = vec![Vec::new(); 24];
    for (i, r) in requests.iter().enumerate() {
        by_hour[hour_of(r.time) as usize].push(i);
    }
    for (h, ids) in by_hour.iter().enumerate() {
        if ids.is_empty() {
            continue;
        }
        let o = times.oracle_for_hour(h as u8);
        let direct: Vec<Seconds> = ids
            .par_iter()
            .map(|&i| o.tt(requests[i].origin, requests[i].destination))
            .collect();
        for (&i, t) in ids.iter().zip(direct) {
            out[i] = t;
        }
    }
    out
}

/// Runs a simulation. `stop` interrupts the run between epochs (the result is then marked
/// incomplete).
pub fn run(
    inp: RunInputs<'_>,
    dispatcher: &Dispatcher,
    p: &RunParams,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> SimResult {
    let wall = Instant::now();
    let mut lp = EpochLoop::new(inp, dispatcher, p);
    let complete = loop {
        if stop.load(Ordering::Relaxed) {
            break false;
        }
        let pr = lp.step();
        progress(&pr);
        if lp.all_ended() {
            break true;
        }
        if lp.overran() {
            break false;
        }
    };
    lp.finish(complete, wall)
}

impl<'a> EpochLoop<'a> {
    /// The state at the window's start: every request in the future, the fleet at its start.
    pub fn new(inp: RunInputs<'a>, dispatcher: &'a Dispatcher, p: &'a RunParams) -> Self {
        let state: Vec<ReqState> = direct_times(inp.times, inp.requests)
            .into_iter()
            .map(ReqState::future)
            .collect();
        let fleet = inp
            .fleet_start
            .iter()
            .enumerate()
            .map(|(i, &n)| Vehicle::new(VehicleId(i as u32), p.capacity, n, p.window.start))
            .collect();
        let auditor = p.audit.then(|| {
            let reqs = inp
                .requests
                .iter()
                .zip(&state)
                .map(|(r, s)| AuditRequest {
                    origin: r.origin,
                    destination: r.destination,
                    time: r.time,
                    direct: s.direct,
                    seats: r.seats,
                })
                .collect();
            let start: Vec<(NodeId, u8)> =
                inp.fleet_start.iter().map(|&n| (n, p.capacity)).collect();
            Auditor::new(inp.times, reqs, p.limits, &start, p.window.start)
        });
        EpochLoop {
            inp,
            requests: Cow::Borrowed(inp.requests),
            p,
            dispatcher,
            state,
            fleet,
            auditor,
            epochs: Vec::new(),
            distances: Distances::default(),
            next: 0,
            lo: 0,
            ended: 0,
            served: 0,
            t: p.window.start,
            events: Vec::new(),
            captured: None,
            recorder: p
                .trajectories
                .then(|| Recorder::new(inp.fleet_start, p.window.start, p.capacity)),
            in_flight: false,
        }
    }

    /// Live inputs are refused between [`EpochLoop::begin_epoch`] and
    /// [`EpochLoop::commit_epoch`]: the plan being computed is for the state at the begin.
    fn settled(&self) -> Result<(), LiveError> {
        if self.in_flight {
            Err(LiveError::EpochInFlight)
        } else {
            Ok(())
        }
    }

    /// Whether an epoch is begun and not committed.
    pub fn epoch_in_flight(&self) -> bool {
        self.in_flight
    }

    /// Epochs committed so far.
    pub fn epochs_run(&self) -> usize {
        self.epochs.len()
    }

    /// Live use (a dispatch service): a request that arrives now or later, after every
    /// request already known, and is dispatched from the first epoch at or after its time.
    /// It gets the next id. Refused when its time is before the last known request's, or
    /// not after the last epoch run (that epoch could no longer see it).
    /// `source_id` is the caller's id for it (default: the 1-based order of submission);
    /// `seats` the party's size.
    pub fn submit(
        &mut self,
        origin: NodeId,
        destination: NodeId,
        time: Seconds,
        source_id: Option<u64>,
        seats: u8,
    ) -> Result<RequestId, LiveError> {
        self.settled()?;
        let n = self.net_nodes();
        if origin.idx() >= n || destination.idx() >= n {
            return Err(LiveError::UnknownNode);
        }
        if !(1..=ridepool_demand::MAX_SEATS).contains(&seats) {
            return Err(LiveError::Seats(seats));
        }
        if let Some(last) = self.requests.last() {
            if time < last.time {
                return Err(LiveError::OutOfOrder {
                    time,
                    last: last.time,
                });
            }
        }
        if !self.epochs.is_empty() {
            let ran = self.t - self.p.epoch;
            if time <= ran {
                return Err(LiveError::Late { time, epoch: ran });
            }
        }
        let id = RequestId(self.requests.len() as u32);
        let direct = self.inp.times.oracle_at(time).tt(origin, destination);
        let request = Request {
            id,
            source_id: source_id.unwrap_or(u64::from(id.0) + 1),
            time,
            origin,
            destination,
            origin_coord: None,
            destination_coord: None,
            date: None,
            seats,
        };
        self.requests.to_mut().push(request);
        self.state.push(ReqState::future(direct));
        if let Some(a) = self.auditor.as_mut() {
            a.add_request(AuditRequest {
                origin,
                destination,
                time,
                direct,
                seats,
            });
        }
        Ok(id)
    }

    /// Live use: a vehicle that joins the fleet now at `node`, idle; it gets the next id.
    /// Not available while trajectories are recorded (their files describe a fixed fleet).
    pub fn add_vehicle(&mut self, node: NodeId, capacity: u8) -> Result<VehicleId, LiveError> {
        self.settled()?;
        if node.idx() >= self.net_nodes() {
            return Err(LiveError::UnknownNode);
        }
        if self.recorder.is_some() {
            return Err(LiveError::FixedFleet);
        }
        let id = VehicleId(self.fleet.len() as u32);
        self.fleet.push(Vehicle::new(id, capacity, node, self.t));
        if let Some(a) = self.auditor.as_mut() {
            a.add_vehicle(node, capacity, self.t);
        }
        Ok(id)
    }

    /// Live use: a reported position — vehicle `v` is at `node`. If that is the node it last
    /// reached or the next one on its path, the model agrees and nothing changes (`false`).
    /// Otherwise the model follows the report: the vehicle stands at `node` from the next
    /// epoch, its path and any rebalancing trip dropped, its passengers and assigned requests
    /// kept for the next epoch to re-plan from there (`true`). The auditor is told, so the
    /// jump is not a movement it checks.
    pub fn relocate(&mut self, v: VehicleId, node: NodeId) -> Result<bool, LiveError> {
        self.settled()?;
        if node.idx() >= self.net_nodes() {
            return Err(LiveError::UnknownNode);
        }
        let veh = self.fleet.get(v.idx()).ok_or(LiveError::UnknownVehicle)?;
        if node == veh.pos || node == veh.next_node(self.t).0 {
            return Ok(false);
        }
        self.place(v, node);
        Ok(true)
    }

    /// Puts vehicle `v` at `node` now (a reported fact, told to the auditor), its path and any
    /// rebalancing trip dropped for the next epoch to re-plan.
    fn place(&mut self, v: VehicleId, node: NodeId) {
        let veh = &mut self.fleet[v.idx()];
        veh.pos = node;
        veh.pos_time = self.t;
        veh.plan.clear();
        veh.rebalancing = false;
        if let Some(a) = self.auditor.as_mut() {
            a.relocate(v, node, self.t);
        }
    }

    /// Live use: the vehicle reports that it picked `r` up (`pickup`) or dropped it off. A
    /// report the model already agrees with changes nothing (`Ok(false)`). Otherwise the model
    /// follows it: the vehicle is placed at the request's origin (destination) now and the
    /// stop is performed as an event the metrics and the auditor see (a late pickup is a
    /// violation like any other); its path is dropped for the next epoch to re-plan. Refused
    /// when the request is not this vehicle's to pick up (assigned to it) or to drop off (on
    /// board).
    pub fn report_stop(
        &mut self,
        v: VehicleId,
        r: RequestId,
        pickup: bool,
    ) -> Result<bool, LiveError> {
        self.settled()?;
        let s = self.state.get(r.idx()).ok_or(LiveError::UnknownRequest)?;
        if v.idx() >= self.fleet.len() {
            return Err(LiveError::UnknownVehicle);
        }
        let q = &self.requests[r.idx()];
        let (node, event) = match (pickup, s.phase) {
            // Already done in the model: it agrees.
            (true, Phase::Onboard(w)) if w == v => return Ok(false),
            (_, Phase::Served) if s.vehicle == Some(v) => return Ok(false),
            (true, Phase::Assigned(w)) if w == v => (
                q.origin,
                Event::Pickup {
                    vehicle: v,
                    request: r,
                    node: q.origin,
                    time: self.t,
                },
            ),
            (false, Phase::Onboard(w)) if w == v => (
                q.destination,
                Event::Dropoff {
                    vehicle: v,
                    request: r,
                    node: q.destination,
                    time: self.t,
                },
            ),
            _ => return Err(LiveError::NotThisVehiclesStop),
        };
        let passenger = Table {
            requests: &self.requests,
            state: &self.state,
            delta: self.p.limits.max_delay,
        }
        .passenger(r);
        self.place(v, node);
        let veh = &mut self.fleet[v.idx()];
        if pickup {
            veh.assigned.retain(|&x| x != r);
            veh.onboard.push(passenger);
        } else {
            veh.onboard.retain(|p| p.request != r);
        }
        self.absorb(vec![event]);
        Ok(true)
    }

    /// Accounts and audits events that happened outside an epoch's drive (reports), and adds
    /// them to the epoch's events.
    fn absorb(&mut self, events: Vec<Event>) {
        let epoch_events = std::mem::replace(&mut self.events, events);
        self.account_events();
        if let Some(a) = self.auditor.as_mut() {
            a.check(&self.events);
        }
        let outside = std::mem::replace(&mut self.events, epoch_events);
        self.events.extend(outside);
    }

    fn net_nodes(&self) -> usize {
        self.inp.net.num_nodes()
    }

    /// The phase of a request: what a service answers about it.
    pub fn request_status(&self, r: RequestId) -> Option<RequestStatus> {
        let s = self.state.get(r.idx())?;
        Some(match s.phase {
            Phase::Future | Phase::Waiting => RequestStatus::Waiting,
            Phase::Assigned(v) => RequestStatus::Assigned(v),
            Phase::Onboard(v) => RequestStatus::Onboard {
                vehicle: v,
                pickup: s.pickup.unwrap_or(self.t),
            },
            Phase::Served => RequestStatus::Served {
                vehicle: s.vehicle.unwrap_or(VehicleId(0)),
                pickup: s.pickup.unwrap_or(self.t),
                dropoff: s.dropoff.unwrap_or(self.t),
            },
            Phase::Rejected => RequestStatus::Rejected(s.rejected.unwrap_or(self.t)),
            Phase::Declined => RequestStatus::Declined,
        })
    }

    /// Auditor violations so far (0 without the auditor).
    pub fn audit_violations(&self) -> u64 {
        self.auditor.as_ref().map_or(0, |a| a.total())
    }

    /// Every request's record as it stands now (the rows `requests.csv` would have).
    pub fn records(&self) -> Vec<RequestRecord> {
        self.requests
            .iter()
            .zip(&self.state)
            .map(|(r, s)| self.request_record(r, s))
            .collect()
    }

    /// The request as known to the loop.
    pub fn request(&self, r: RequestId) -> Option<&Request> {
        self.requests.get(r.idx())
    }

    /// The epoch time.
    pub fn now(&self) -> Seconds {
        self.t
    }

    /// The last epoch's record.
    pub fn last_epoch(&self) -> Option<&EpochRecord> {
        self.epochs.last()
    }

    /// The fleet as it is now.
    pub fn vehicles(&self) -> &[Vehicle] {
        &self.fleet
    }

    /// The pool: requests that arrived and are neither on board nor ended, each with the
    /// vehicle it is assigned to, if any.
    pub fn pool(&self) -> impl Iterator<Item = (&Request, Option<VehicleId>)> + '_ {
        (self.lo..self.next).filter_map(|i| match self.state[i].phase {
            Phase::Waiting => Some((&self.requests[i], None)),
            Phase::Assigned(v) => Some((&self.requests[i], Some(v))),
            _ => None,
        })
    }

    /// Whether the loop should stop even though requests are open (two days past the window:
    /// cannot happen with consistent plans; never loop forever).
    pub fn overran(&self) -> bool {
        self.t > self.p.window.end + Seconds::new(2 * 86_400)
    }

    /// Whether the window is over and every request has ended.
    pub fn all_ended(&self) -> bool {
        let n = self.requests.len();
        self.t >= self.p.window.end && self.next == n && self.ended == n
    }

    /// One epoch, all steps, the dispatcher deciding everything; returns the progress after it.
    pub fn step(&mut self) -> Progress {
        // `NoHooks` never fails.
        self.step_with(&mut NoHooks).unwrap_or_default()
    }

    /// One epoch with user decisions ([`crate::hooks`]). An acceptance error returns before
    /// anything changed; a rebalancing error completes the epoch with the dispatcher's own
    /// moves and then returns the error.
    pub fn step_with(&mut self, hooks: &mut dyn Hooks) -> Result<Progress, HookError> {
        let declined = self.ask_acceptance(hooks)?;
        let begun = self.begin(&declined);
        let (mut plan, epoch_s) = dispatch_epoch(self.dispatcher, self.inp.times, &begun);
        let hook_error = self.ask_rebalancing(hooks, &begun.snap, &mut plan).err();
        let progress = self.commit_epoch(begun, plan, epoch_s);
        match hook_error {
            Some(e) => Err(e),
            None => Ok(progress),
        }
    }

    /// Live use, where the plan is computed without holding the loop: steps 1–3 of an epoch
    /// ([`EpochLoop::step`] is `begin_epoch`, [`dispatch_epoch`], `commit_epoch`). Until the
    /// commit, live inputs are refused ([`LiveError::EpochInFlight`]) and reads show the
    /// state at the begin.
    pub fn begin_epoch(&mut self) -> Result<BegunEpoch, LiveError> {
        self.settled()?;
        Ok(self.begin(&[]))
    }

    fn begin(&mut self, declined: &[usize]) -> BegunEpoch {
        self.events.clear();
        let new_requests = self.admit_arrivals(declined);
        self.reject_expired();
        let occupancy = self.occupancy();
        let snap = self.snapshot();
        self.in_flight = true;
        BegunEpoch {
            horizon: snap.horizon(),
            snap,
            new_requests,
            occupancy,
        }
    }

    /// Steps 5–7 of the epoch `begun`: carries out `plan` (the dispatcher's answer for
    /// `begun`'s snapshot, computed in `epoch_s` seconds), drives to the next epoch, audits
    /// and records; returns the progress after it.
    pub fn commit_epoch(&mut self, begun: BegunEpoch, plan: EpochPlan, epoch_s: f64) -> Progress {
        let BegunEpoch {
            snap,
            horizon,
            new_requests,
            occupancy,
        } = begun;
        self.in_flight = false;
        let t_next = self.t + self.p.epoch;
        self.apply_plan(&snap, horizon, &plan, t_next);
        if let Some(r) = self.recorder.as_mut() {
            r.record_plans(self.t, &self.fleet);
        }
        let rebalancing_vehicles = self.fleet.iter().filter(|v| v.rebalancing).count();
        self.drive(t_next);
        self.account_events();
        if let Some(a) = self.auditor.as_mut() {
            a.planned_at(self.t);
            a.check(&self.events);
        }
        if let Some(r) = self.recorder.as_mut() {
            r.record_events(&self.events);
        }
        self.record(
            plan,
            LoopFacts {
                new_requests,
                rebalancing_vehicles,
                occupancy,
                epoch_s,
            },
        );
        self.t = t_next;
        Progress {
            time: t_next,
            served: self.served,
            ended: self.ended,
            total: self.requests.len(),
            epoch_s,
        }
    }

    /// The dispatcher the loop plans with.
    pub fn dispatcher(&self) -> &'a Dispatcher {
        self.dispatcher
    }

    /// The travel times.
    pub fn times(&self) -> &'a TravelTimes {
        self.inp.times
    }

    /// The requests arriving this epoch that the acceptance rule declines (nothing changes
    /// if it fails).
    fn ask_acceptance(&mut self, hooks: &mut dyn Hooks) -> Result<Vec<usize>, HookError> {
        let reqs = &self.requests;
        let mut declined = Vec::new();
        let mut i = self.next;
        while i < reqs.len() && reqs[i].time <= self.t {
            if !hooks.accept(&reqs[i], self.t)? {
                declined.push(i);
            }
            i += 1;
        }
        Ok(declined)
    }

    /// Lets the hooks replace the dispatcher's rebalancing moves, after checking them.
    fn ask_rebalancing(
        &self,
        hooks: &mut dyn Hooks,
        snap: &Snapshot,
        plan: &mut EpochPlan,
    ) -> Result<(), HookError> {
        if !hooks.steers_rebalancing() {
            return Ok(());
        }
        let mut busy = vec![false; self.fleet.len()];
        for vp in &plan.plans {
            busy[vp.vehicle.idx()] = true;
        }
        let idle = snap
            .vehicles
            .iter()
            .filter(|v| !busy[v.id.idx()] && v.onboard.is_empty())
            .map(|v| (v.id, v.node))
            .collect();
        let unassigned: std::collections::HashSet<RequestId> =
            plan.unassigned.iter().copied().collect();
        let view = RebalanceView {
            now: self.t,
            idle,
            unserved: snap
                .requests
                .iter()
                .filter(|r| unassigned.contains(&r.id))
                .collect(),
            proposed: &plan.moves,
        };
        if let Some(answer) = hooks.rebalance(&view)? {
            plan.moves = validate_moves(&view, &answer, self.inp.net.num_nodes())?;
        }
        Ok(())
    }

    /// Step 1: requests whose time has come wait in the pool, but for the `declined` ones
    /// (indices, ascending), which end here; returns how many arrived.
    fn admit_arrivals(&mut self, declined: &[usize]) -> usize {
        let first_new = self.next;
        let reqs = &self.requests;
        let mut declined = declined.iter().peekable();
        while self.next < reqs.len() && reqs[self.next].time <= self.t {
            let s = &mut self.state[self.next];
            if declined.next_if_eq(&&self.next).is_some() {
                s.phase = Phase::Declined;
                self.ended += 1;
                self.events.push(Event::Decline {
                    request: RequestId(self.next as u32),
                    time: self.t,
                });
            } else {
                s.phase = Phase::Waiting;
            }
            self.next += 1;
        }
        while self.lo < self.next
            && matches!(
                self.state[self.lo].phase,
                Phase::Onboard(_) | Phase::Served | Phase::Rejected | Phase::Declined
            )
        {
            self.lo += 1;
        }
        self.next - first_new
    }

    /// Step 2: unassigned requests whose pickup deadline has passed are rejected.
    fn reject_expired(&mut self) {
        let omega = self.p.limits.max_wait;
        for i in self.lo..self.next {
            let s = &mut self.state[i];
            if s.phase == Phase::Waiting && self.requests[i].time + omega < self.t {
                s.phase = Phase::Rejected;
                s.rejected = Some(self.t);
                self.ended += 1;
                self.events.push(Event::Reject {
                    request: RequestId(i as u32),
                    time: self.t,
                });
            }
        }
    }

    /// Vehicles by seats occupied, `;`-separated (0 first; one seat per passenger unless
    /// requests carry party sizes).
    fn occupancy(&self) -> String {
        let cap = self.p.capacity as usize;
        let mut h = vec![0usize; cap + 1];
        for v in &self.fleet {
            h[usize::from(v.load()).min(cap)] += 1;
        }
        join(&h)
    }

    /// Step 3: the dispatcher's input (kept if this is the epoch to capture).
    fn snapshot(&mut self) -> Snapshot {
        let limits = self.p.limits;
        let requests = (self.lo..self.next)
            .filter_map(|i| {
                let s = &self.state[i];
                let assigned_to = match s.phase {
                    Phase::Waiting => None,
                    Phase::Assigned(v) => Some(v),
                    _ => return None,
                };
                let r = &self.requests[i];
                Some(PoolRequest {
                    id: r.id,
                    origin: r.origin,
                    destination: r.destination,
                    time: r.time,
                    direct: s.direct,
                    pickup_deadline: r.time + limits.max_wait,
                    dropoff_deadline: r.time + s.direct + limits.max_delay,
                    seats: r.seats,
                    assigned_to,
                })
            })
            .collect();
        let snap = Snapshot {
            now: self.t,
            vehicles: self.fleet.iter().map(|v| v.snapshot(self.t)).collect(),
            requests,
            travel_time_version: 0,
        };
        if self.p.capture_at == Some(self.t) {
            self.captured = Some(snap.clone());
        }
        snap
    }

    /// Step 5: routes, then rebalancing moves; everyone else stops after the current edge.
    /// Requests assigned before and not now are waiting again. In the same parallel pass,
    /// every vehicle's pending legs that start by `until` (the drive's end) get their paths.
    fn apply_plan(
        &mut self,
        snap: &Snapshot,
        horizon: (Seconds, Seconds),
        plan: &EpochPlan,
        until: Seconds,
    ) {
        let t = self.t;
        let times = self.inp.times.view(horizon.0, horizon.1);
        // Which route (the last one given) and which move (the first applicable) each vehicle
        // takes; then the paths, independent per vehicle, in parallel.
        let mut route_of: Vec<Option<usize>> = vec![None; self.fleet.len()];
        let mut now_assigned = vec![false; self.requests.len()];
        for (i, vp) in plan.plans.iter().enumerate() {
            route_of[vp.vehicle.idx()] = Some(i);
            for r in &vp.requests {
                self.state[r.idx()].phase = Phase::Assigned(vp.vehicle);
                now_assigned[r.idx()] = true;
            }
        }
        for r in &snap.requests {
            if r.assigned_to.is_some() && !now_assigned[r.id.idx()] {
                self.state[r.id.idx()].phase = Phase::Waiting;
            }
        }
        let mut move_of: Vec<Option<NodeId>> = vec![None; self.fleet.len()];
        for m in &plan.moves {
            let i = m.vehicle.idx();
            if route_of[i].is_none() && move_of[i].is_none() && self.fleet[i].onboard.is_empty() {
                move_of[i] = Some(m.target);
            }
        }
        self.fleet
            .par_iter_mut()
            .zip(route_of.par_iter().zip(&move_of))
            .for_each(|(v, (route, target))| {
                match (route, target) {
                    (Some(i), _) => {
                        let vp = &plan.plans[*i];
                        v.set_route(&times, &vp.route, &vp.requests, t);
                    }
                    (None, Some(target)) => v.set_rebalance(&times, *target, t),
                    (None, None) if !v.rebalancing => v.stop_after_edge(),
                    (None, None) => {}
                }
                v.expand_through(&times, until);
            });
    }

    /// Step 6: every vehicle drives until `until`, emitting its events.
    fn drive(&mut self, until: Seconds) {
        let table = Table {
            requests: &self.requests,
            state: &self.state,
            delta: self.p.limits.max_delay,
        };
        for v in &mut self.fleet {
            v.advance(until, &table, &mut self.events);
        }
    }

    /// Step 7: request phases and distances from this epoch's events.
    fn account_events(&mut self) {
        for e in &self.events {
            match *e {
                Event::Move {
                    from,
                    to,
                    load,
                    purpose,
                    ..
                } => {
                    let km = self.inp.net.edge_length_m(from, to).unwrap_or(0.0) / 1000.0;
                    let d = &mut self.distances;
                    d.all += km;
                    d.passenger += km * load as f64;
                    if load == 0 {
                        d.empty += km;
                    }
                    if purpose == Purpose::Rebalancing {
                        d.rebalancing += km;
                    }
                }
                Event::Pickup {
                    vehicle,
                    request,
                    time,
                    ..
                } => {
                    let s = &mut self.state[request.idx()];
                    s.phase = Phase::Onboard(vehicle);
                    s.pickup = Some(time);
                    s.vehicle = Some(vehicle);
                }
                Event::Dropoff { request, time, .. } => {
                    let s = &mut self.state[request.idx()];
                    s.phase = Phase::Served;
                    s.dropoff = Some(time);
                    self.ended += 1;
                    self.served += 1;
                }
                Event::Reject { .. } | Event::Decline { .. } => {}
            }
        }
    }

    /// Step 8: the epoch's row of `epochs.csv`.
    fn record(&mut self, plan: EpochPlan, facts: LoopFacts) {
        self.epochs
            .push(EpochRecord::new(self.t, plan.stats, facts));
    }

    /// Per-request records, the summary and the audit's verdict.
    pub fn finish(mut self, complete: bool, wall: Instant) -> SimResult {
        if complete {
            if let Some(a) = self.auditor.as_mut() {
                a.finish();
            }
        }
        let records: Vec<RequestRecord> = self
            .requests
            .iter()
            .zip(&self.state)
            .map(|(r, s)| self.request_record(r, s))
            .collect();
        let d = self.distances;
        let mut summary = Summary::from_records(&records, &self.epochs, self.p.window.end);
        summary.vehicle_km = d.all;
        summary.empty_km = d.empty;
        summary.rebalancing_km = d.rebalancing;
        summary.mean_occupancy = if d.all > 0.0 {
            d.passenger / d.all
        } else {
            0.0
        };
        if let Some(a) = &self.auditor {
            summary.audited = true;
            summary.audit_violations = a.total();
            summary.audit_by_kind = a.counts().clone();
        }
        summary.wall_s = wall.elapsed().as_secs_f64();
        summary.complete = complete;
        SimResult {
            requests: records,
            epochs: self.epochs,
            summary,
            audit_messages: self
                .auditor
                .map(|a| a.messages().to_vec())
                .unwrap_or_default(),
            captured: self.captured,
            trajectories: self.recorder.map(|r| r.finish(self.inp.net)),
        }
    }

    fn request_record(&self, r: &Request, s: &ReqState) -> RequestRecord {
        let net = self.inp.net;
        let status = match s.phase {
            Phase::Served => Status::Served,
            Phase::Declined => Status::Declined,
            _ => Status::Rejected,
        };
        let wait = s.pickup.map(|pk| pk - r.time);
        let total = s.dropoff.map(|d| d - (r.time + s.direct));
        RequestRecord {
            id: r.id.0,
            source_id: r.source_id,
            request_time_s: r.time.as_secs_f64(),
            origin: net.external_id(r.origin),
            destination: net.external_id(r.destination),
            seats: r.seats,
            direct_s: s.direct.as_secs_f64(),
            status,
            vehicle: s.vehicle.map(|v| v.0),
            pickup_s: s.pickup.map(Seconds::as_secs_f64),
            dropoff_s: s.dropoff.map(Seconds::as_secs_f64),
            wait_s: wait.map(Seconds::as_secs_f64),
            in_vehicle_delay_s: total.zip(wait).map(|(a, b)| (a - b).as_secs_f64()),
            total_delay_s: total.map(Seconds::as_secs_f64),
            rejected_s: s.rejected.map(Seconds::as_secs_f64),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ridepool_dispatch::DispatchConfig;
    use ridepool_network::import;
    use ridepool_network::oracle::{self, Backend};
    use std::sync::Arc;

    /// A 4x4 two-way grid, two requests (at 100 s and 200 s), one vehicle far from both.
    fn setup() -> (Arc<RoadNetwork>, TravelTimes, Vec<Request>) {
        let (net, _) =
            import::load("grid:4x4,oneway=two-way,jitter=0", &Default::default()).expect("grid");
        let net = Arc::new(net);
        let o = TravelTimes::fixed(oracle::build(net.clone(), Backend::Matrix));
        let req = |i: u32, t: i64, a: u32, b: u32| Request {
            id: RequestId(i),
            source_id: i as u64,
            time: Seconds::new(t),
            origin: NodeId(a),
            destination: NodeId(b),
            origin_coord: None,
            destination_coord: None,
            date: None,
            seats: 1,
        };
        (net, o, vec![req(0, 100, 0, 3), req(1, 200, 12, 15)])
    }

    fn params(omega: i64) -> RunParams {
        RunParams {
            window: TimeWindow {
                start: Seconds::new(90),
                end: Seconds::new(300),
            },
            epoch: Seconds::new(30),
            limits: ServiceLimits {
                max_wait: Seconds::new(omega),
                max_delay: Seconds::new(2 * omega),
            },
            capacity: 2,
            audit: true,
            capture_at: None,
            trajectories: true,
        }
    }

    #[test]
    fn arrivals_join_the_pool_at_their_time_and_expire_after_omega() {
        let (net, o, reqs) = setup();
        let p = params(60);
        let d = Dispatcher::new(DispatchConfig::default(), None).expect("dispatcher");
        // The steps are run by hand, without dispatching, so nothing is ever assigned.
        let inp = RunInputs {
            net: &net,
            times: &o,
            requests: &reqs,
            fleet_start: &[NodeId(5)],
        };
        let mut lp = EpochLoop::new(inp, &d, &p);
        assert_eq!(lp.admit_arrivals(&[]), 0, "nothing arrives before 100 s");
        lp.t = Seconds::new(100);
        assert_eq!(
            lp.admit_arrivals(&[]),
            1,
            "request 0 arrives at exactly 100 s"
        );
        assert_eq!(lp.snapshot().requests.len(), 1);
        lp.t = Seconds::new(160);
        lp.reject_expired();
        assert_eq!(lp.ended, 0, "at t_r + Ω the request may still be picked up");
        lp.t = Seconds::new(161);
        lp.reject_expired();
        assert_eq!(lp.ended, 1, "after t_r + Ω it is rejected");
        assert!(matches!(
            lp.events[..],
            [Event::Reject {
                request: RequestId(0),
                ..
            }]
        ));
        assert!(lp.snapshot().requests.is_empty());
    }

    #[test]
    fn stepping_to_the_end_equals_run() {
        let (net, o, reqs) = setup();
        let p = params(300);
        let fleet = [NodeId(5)];
        let inp = RunInputs {
            net: &net,
            times: &o,
            requests: &reqs,
            fleet_start: &fleet,
        };
        let d = Dispatcher::new(DispatchConfig::default(), None).expect("dispatcher");
        let whole = run(inp, &d, &p, &AtomicBool::new(false), &mut |_| {});
        let d = Dispatcher::new(DispatchConfig::default(), None).expect("dispatcher");
        let mut lp = EpochLoop::new(inp, &d, &p);
        while !lp.all_ended() {
            lp.step();
        }
        let stepped = lp.finish(true, Instant::now());
        assert_eq!(whole.requests, stepped.requests);
        assert_eq!(whole.summary.n_served, 2, "both requests are served");
        assert_eq!(stepped.summary.audit_violations, 0);
        assert_eq!(whole.epochs.len(), stepped.epochs.len());
    }
}
