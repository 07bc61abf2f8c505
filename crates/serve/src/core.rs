//! The service's state machine, without I/O: the inputs it accepts ([`Input`], exactly what the
//! event log stores; [`crate::gate::Gate`] decides which are accepted) and their effect
//! ([`Core::apply`]) on an [`EpochLoop`] fed live. The state after a sequence
//! of inputs depends on nothing else — not on wall time, threads or timing — so replaying the
//! log rebuilds it exactly, and a driven run equals the simulator's.
//!
//! Epochs are inputs too: an `epoch` record is written when an epoch starts, so the requests
//! an epoch saw are exactly the requests logged before its record.

use ridepool_demand::RequestId;
use ridepool_dispatch::{Dispatcher, EpochPlan, StopKind, VehicleId};
use ridepool_network::snap::{SnapReject, Snapper};
use ridepool_network::{LatLon, NodeId, RoadNetwork, Seconds, TravelTimes};
use ridepool_sim::engine::{BegunEpoch, EpochLoop};
use ridepool_sim::{load::Loaded, RequestStatus, RunParams};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// One accepted input, as logged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Input {
    /// The first record: the service's start time and the digest of its configuration (a
    /// restart with another configuration is refused).
    Start {
        /// First epoch time, ms of the day.
        time_ms: i64,
        /// SHA-256 of the scenario text and network path.
        config: String,
        /// Wall-clock mode: the Unix time (ms) of the first epoch.
        unix_ms: Option<i64>,
    },
    /// A vehicle joins the fleet.
    Vehicle {
        /// The operator's id for it.
        key: String,
        /// Its node (dense index).
        node: u32,
        /// Seats.
        capacity: u8,
    },
    /// A registered vehicle's reported position.
    Position {
        /// The operator's id for it.
        key: String,
        /// The node it is at (dense index).
        node: u32,
    },
    /// A registered vehicle reports a stop it made.
    Report {
        /// The operator's id for the vehicle.
        key: String,
        /// The request.
        request: u32,
        /// `true`: picked up; `false`: dropped off.
        pickup: bool,
    },
    /// A ride request.
    Request {
        /// Origin node (dense index).
        origin: u32,
        /// Destination node (dense index).
        destination: u32,
        /// Request time, ms of the day.
        time_ms: i64,
        /// The client's id for it.
        external_id: Option<u64>,
        /// Digest of the token that submitted it (who may read it back).
        owner: Option<String>,
        /// Seats the party needs.
        #[serde(default = "ridepool_demand::request::one_seat")]
        seats: u8,
    },
    /// An epoch runs at this time.
    Epoch {
        /// Epoch time, ms of the day.
        time_ms: i64,
    },
}

/// Why an input is refused: the field and the reason (an HTTP 4xx).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct Refusal {
    /// The offending field (`origin`, `time`, `seats`, …).
    pub field: String,
    /// Why.
    pub reason: String,
    /// 404 (unknown thing), 409 (conflict with the state) or 422 (bad value).
    pub status: u16,
}

impl Refusal {
    pub(crate) fn new(status: u16, field: &str, reason: impl Into<String>) -> Self {
        Refusal {
            field: field.into(),
            reason: reason.into(),
            status,
        }
    }
}

/// What the service is built from, loaded once per process.
pub struct Setup {
    /// Network, oracle, history.
    pub loaded: Loaded,
    /// The dispatcher the scenario selects.
    pub dispatcher: Dispatcher,
    /// Epoch length, Ω, Δ, audit (the window is the service's: from its start, open-ended).
    pub params: RunParams,
    /// Snapping of lat/lon points to nodes.
    pub snapper: Snapper,
    /// Digest of the configuration.
    pub config: String,
    /// Largest capacity a vehicle may declare.
    pub max_capacity: u8,
}

/// A point as given by a client: a node id (the network file's) or a coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(try_from = "PlaceFields")]
pub enum Place {
    /// `{"node": 12}`.
    Node {
        /// The node's id in the network files.
        node: i64,
    },
    /// `{"lat": 40.75, "lon": -73.98}`, snapped to the nearest node.
    Coord {
        /// Latitude.
        lat: f64,
        /// Longitude.
        lon: f64,
    },
}

/// The fields a place may have; exactly one of the two forms must be given.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlaceFields {
    node: Option<i64>,
    lat: Option<f64>,
    lon: Option<f64>,
}

impl TryFrom<PlaceFields> for Place {
    type Error = String;
    fn try_from(f: PlaceFields) -> Result<Place, String> {
        match (f.node, f.lat, f.lon) {
            (Some(node), None, None) => Ok(Place::Node { node }),
            (None, Some(lat), Some(lon)) => Ok(Place::Coord { lat, lon }),
            _ => Err(r#"a place is {"node": ID} or {"lat": LAT, "lon": LON}"#.into()),
        }
    }
}

impl Setup {
    /// Everything a service needs from a scenario: its loaded inputs (the demand is not used),
    /// its dispatcher and parameters; vehicles may declare up to `max_capacity` seats.
    pub fn build(
        s: &ridepool_sim::Scenario,
        loaded: Loaded,
        max_capacity: u8,
    ) -> Result<Setup, ridepool_sim::SimError> {
        use sha2::{Digest, Sha256};
        let dispatcher = ridepool_sim::dispatcher_for(s, &loaded)?;
        let params = ridepool_sim::run_params(s, &loaded)?;
        let snapper = Snapper::new(&loaded.net, s.max_snap_m);
        // The settings that shape the state (not the window or the demand, which a service
        // does not use, nor the thread count, which changes nothing).
        let mut shaping = s.clone();
        shaping.window = String::new();
        shaping.threads = 0;
        let text = toml::to_string(&shaping).unwrap_or_default();
        let config = Sha256::digest(format!("{text}\nmax_capacity={max_capacity}").as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        Ok(Setup {
            loaded,
            dispatcher,
            params,
            snapper,
            config,
            max_capacity,
        })
    }

    /// The network.
    pub fn net(&self) -> &RoadNetwork {
        &self.loaded.net
    }

    /// The travel times.
    pub fn times(&self) -> &TravelTimes {
        &self.loaded.times
    }

    /// The node a client's place means, or why it has none.
    pub fn resolve(&self, field: &str, p: Place) -> Result<NodeId, Refusal> {
        match p {
            Place::Node { node } => self.net().node_by_external(node).ok_or_else(|| {
                Refusal::new(422, field, format!("node {node} is not in the network"))
            }),
            Place::Coord { lat, lon } => self
                .snapper
                .snap(LatLon { lat, lon })
                .map(|s| s.node)
                .map_err(|e| {
                    let why = match e {
                        SnapReject::InvalidCoordinate => "not a valid WGS84 coordinate".to_string(),
                        SnapReject::TooFar(m) => format!(
                            "the nearest node is {m:.0} m away (limit {:.0} m)",
                            self.snapper.max_distance_m()
                        ),
                    };
                    Refusal::new(
                        422,
                        field,
                        format!("({lat}, {lon}) cannot be snapped: {why}"),
                    )
                }),
        }
    }
}

/// One stop of a vehicle's plan, for clients.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StopView {
    /// `pickup` or `dropoff`.
    pub kind: &'static str,
    /// Request id.
    pub request: u32,
    /// Node id (the network file's).
    pub node: i64,
    /// Planned arrival, seconds of the day.
    pub eta_s: f64,
}

/// A change of plan in an epoch, for the event stream.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanEvent {
    /// Sequence number (1-based, over the service's life).
    pub seq: u64,
    /// The epoch, seconds of the day.
    pub epoch_s: f64,
    /// The vehicle's key.
    pub vehicle: String,
    /// Its new stops.
    pub stops: Vec<StopView>,
}

/// The facts of the last epoch, for health and metrics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct EpochFacts {
    /// Epoch time, seconds of the day.
    pub time_s: f64,
    /// Requests in the pool.
    pub pool: usize,
    /// Dispatch wall time, seconds (not part of the state: differs between runs).
    pub compute_s: f64,
    /// Requests known and not yet ended (served, rejected) after the epoch.
    pub open: usize,
    /// Auditor violations so far.
    pub audit_violations: u64,
}

/// The dispatcher's plan for a begun epoch and its wall time, s; needs no lock on the
/// [`Core`], so the service computes it while inputs are accepted and reads are answered.
pub fn dispatch(setup: &Setup, begun: &BegunEpoch) -> (EpochPlan, f64) {
    ridepool_sim::engine::dispatch_epoch(&setup.dispatcher, setup.times(), begun)
}

/// The service's state.
pub struct Core {
    setup: &'static Setup,
    lp: EpochLoop<'static>,
    keys: Vec<String>,
    by_key: HashMap<String, VehicleId>,
    plans: Vec<Vec<(StopKind, RequestId)>>,
    /// Position reports that moved a vehicle in the model (it was not where the model had it).
    pub relocations: u64,
    /// Stop reports the model followed (it had not made that stop yet).
    pub stops_followed: u64,
    /// Epochs run.
    pub epochs: u64,
    /// Plan events issued so far (the next one is numbered `events_issued + 1`).
    pub events_issued: u64,
    /// Plan events not yet taken by [`Core::take_events`].
    new_events: Vec<PlanEvent>,
    /// The last epoch.
    pub last_epoch: Option<EpochFacts>,
}

impl Core {
    /// A service that starts at `start` (its first epoch time).
    pub fn new(setup: &'static Setup, start: Seconds) -> Core {
        let inputs = ridepool_sim::RunInputs {
            net: setup.net(),
            times: setup.times(),
            requests: &[],
            fleet_start: &[],
        };
        let params: &'static RunParams = Box::leak(Box::new(RunParams {
            window: ridepool_demand::TimeWindow {
                start,
                end: start + Seconds::new(1),
            },
            ..setup.params.clone()
        }));
        Core {
            setup,
            lp: EpochLoop::new(inputs, &setup.dispatcher, params),
            keys: Vec::new(),
            by_key: HashMap::new(),
            plans: Vec::new(),
            relocations: 0,
            stops_followed: 0,
            epochs: 0,
            events_issued: 0,
            new_events: Vec::new(),
            last_epoch: None,
        }
    }

    /// The setup.
    pub fn setup(&self) -> &'static Setup {
        self.setup
    }

    /// Applies an accepted input; returns the request id for a request.
    /// (The [`crate::gate::Gate`] decides what is accepted; an input it let through that the
    /// loop still refuses is a bug, reported as a refusal rather than a panic.)
    pub fn apply(&mut self, input: &Input) -> Result<Option<u32>, Refusal> {
        let internal = |e: ridepool_sim::LiveError| Refusal::new(422, "input", e.to_string());
        match input {
            Input::Start { .. } => Ok(None),
            Input::Vehicle {
                key,
                node,
                capacity,
            } => {
                let id = self
                    .lp
                    .add_vehicle(NodeId(*node), *capacity)
                    .map_err(internal)?;
                self.by_key.insert(key.clone(), id);
                self.keys.push(key.clone());
                self.plans.push(Vec::new());
                Ok(None)
            }
            Input::Position { key, node } => {
                let v = self.by_key[key];
                if self.lp.relocate(v, NodeId(*node)).map_err(internal)? {
                    self.relocations += 1;
                }
                Ok(None)
            }
            Input::Report {
                key,
                request,
                pickup,
            } => {
                let v = self.by_key[key];
                if self
                    .lp
                    .report_stop(v, RequestId(*request), *pickup)
                    .map_err(|e| Refusal::new(409, "request", e.to_string()))?
                {
                    self.stops_followed += 1;
                }
                Ok(None)
            }
            Input::Request {
                origin,
                destination,
                time_ms,
                external_id,
                seats,
                ..
            } => {
                let id = self
                    .lp
                    .submit(
                        NodeId(*origin),
                        NodeId(*destination),
                        Seconds::from_millis(*time_ms),
                        *external_id,
                        *seats,
                    )
                    .map_err(internal)?;
                Ok(Some(id.0))
            }
            Input::Epoch { .. } => {
                self.step();
                Ok(None)
            }
        }
    }

    fn step(&mut self) {
        // Not in flight: the gate logs an epoch only after the last one was committed.
        if let Ok(begun) = self.begin_epoch() {
            let (plan, compute_s) = dispatch(self.setup, &begun);
            self.commit_epoch(begun, plan, compute_s);
        }
    }

    /// Begins the epoch at the loop's time ([`EpochLoop::begin_epoch`]); until
    /// [`Core::commit_epoch`], inputs are refused and reads show the state at the begin.
    pub fn begin_epoch(&mut self) -> Result<BegunEpoch, Refusal> {
        self.lp
            .begin_epoch()
            .map_err(|e| Refusal::new(409, "epoch", e.to_string()))
    }

    /// The plan events issued since the last call, in sequence order (the service keeps
    /// them for its event streams; after a replay, every event of the log).
    pub fn take_events(&mut self) -> Vec<PlanEvent> {
        std::mem::take(&mut self.new_events)
    }

    /// Whether an epoch is begun and not committed.
    pub fn epoch_in_flight(&self) -> bool {
        self.lp.epoch_in_flight()
    }

    /// Carries out the plan computed for `begun` (by [`dispatch`]) and records the epoch's
    /// facts and plan events.
    pub fn commit_epoch(&mut self, begun: BegunEpoch, plan: EpochPlan, compute_s: f64) {
        let t = self.lp.now();
        let pr = self.lp.commit_epoch(begun, plan, compute_s);
        self.epochs += 1;
        self.last_epoch = Some(EpochFacts {
            time_s: t.as_secs_f64(),
            pool: self.lp.last_epoch().map_or(0, |e| e.pool),
            compute_s: pr.epoch_s,
            open: pr.total - pr.ended,
            audit_violations: self.lp.audit_violations(),
        });
        for (i, v) in self.lp.vehicles().iter().enumerate() {
            let stops: Vec<(StopKind, RequestId)> = v
                .plan
                .iter()
                .filter_map(|w| w.stop.map(|s| (s.kind, s.request)))
                .collect();
            if stops != self.plans[i] {
                let view = self.plan_of(VehicleId(i as u32));
                self.plans[i] = stops;
                self.events_issued += 1;
                let seq = self.events_issued;
                self.new_events.push(PlanEvent {
                    seq,
                    epoch_s: t.as_secs_f64(),
                    vehicle: self.keys[i].clone(),
                    stops: view,
                });
            }
        }
    }

    fn plan_of(&self, v: VehicleId) -> Vec<StopView> {
        let net = self.setup.net();
        self.lp.vehicles()[v.idx()]
            .plan
            .iter()
            .filter_map(|w| {
                let s = w.stop?;
                Some(StopView {
                    kind: match s.kind {
                        StopKind::Pickup => "pickup",
                        StopKind::Dropoff => "dropoff",
                    },
                    request: s.request.0,
                    node: net.external_id(w.node),
                    eta_s: w.arrive.as_secs_f64(),
                })
            })
            .collect()
    }

    /// Whether a stop report can be applied now (the request is this vehicle's to pick up or
    /// drop off, or the model already made that stop); the refusal names the field.
    pub fn check_report(&self, key: &str, request: u32, pickup: bool) -> Result<(), Refusal> {
        let v = *self
            .by_key
            .get(key)
            .ok_or_else(|| Refusal::new(404, "id", format!("no vehicle {key}")))?;
        let status = self
            .lp
            .request_status(RequestId(request))
            .ok_or_else(|| Refusal::new(404, "request", format!("no request {request}")))?;
        let ok = match (pickup, status) {
            (true, RequestStatus::Assigned(w))
            | (true, RequestStatus::Onboard { vehicle: w, .. }) => w == v,
            (false, RequestStatus::Onboard { vehicle: w, .. }) => w == v,
            (_, RequestStatus::Served { vehicle: w, .. }) => w == v,
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(Refusal::new(
                409,
                "request",
                format!(
                    "request {request} is not {} vehicle {key}",
                    if pickup { "assigned to" } else { "on board" }
                ),
            ))
        }
    }

    /// The requests on board a vehicle, ascending (`None` for an unknown key).
    pub fn onboard_of(&self, key: &str) -> Option<Vec<u32>> {
        let v = self.by_key.get(key)?;
        let mut on: Vec<u32> = self.lp.vehicles()[v.idx()]
            .onboard
            .iter()
            .map(|p| p.request.0)
            .collect();
        on.sort_unstable();
        Some(on)
    }

    /// A vehicle's plan (`None` for an unknown key).
    pub fn vehicle_plan(&self, key: &str) -> Option<serde_json::Value> {
        let &v = self.by_key.get(key)?;
        let veh = &self.lp.vehicles()[v.idx()];
        let net = self.setup.net();
        Some(serde_json::json!({
            "id": key,
            "node": net.external_id(veh.pos),
            "capacity": veh.capacity,
            "onboard": veh.onboard.iter().map(|p| p.request.0).collect::<Vec<_>>(),
            "rebalancing": veh.rebalancing,
            "stops": self.plan_of(v),
        }))
    }

    /// A request's status, headed by its logged facts (`None` for a request the loop has not
    /// seen).
    pub fn request_view(&self, id: u32, logged: &crate::gate::Logged) -> Option<serde_json::Value> {
        let status = self.lp.request_status(RequestId(id))?;
        let key = |v: VehicleId| self.keys.get(v.idx()).cloned().unwrap_or_default();
        let mut out = crate::gate::request_head(self.setup, id, logged);
        let planned_pickup = |v: VehicleId| {
            self.plan_of(v)
                .into_iter()
                .find(|s| s.kind == "pickup" && s.request == id)
                .map(|s| s.eta_s)
        };
        let extra = match status {
            RequestStatus::Waiting => serde_json::json!({"status": "waiting"}),
            RequestStatus::Assigned(v) => serde_json::json!({
                "status": "assigned", "vehicle": key(v), "planned_pickup_s": planned_pickup(v)
            }),
            RequestStatus::Onboard { vehicle, pickup } => serde_json::json!({
                "status": "picked_up", "vehicle": key(vehicle), "pickup_s": pickup.as_secs_f64()
            }),
            RequestStatus::Served {
                vehicle,
                pickup,
                dropoff,
            } => serde_json::json!({
                "status": "dropped_off", "vehicle": key(vehicle),
                "pickup_s": pickup.as_secs_f64(), "dropoff_s": dropoff.as_secs_f64()
            }),
            RequestStatus::Rejected(at) => serde_json::json!({
                "status": "rejected", "rejected_s": at.as_secs_f64(),
                "reason": "no vehicle could pick it up within the maximum wait"
            }),
            RequestStatus::Declined => {
                serde_json::json!({"status": "rejected", "reason": "declined"})
            }
        };
        if let (Some(o), serde_json::Value::Object(e)) = (out.as_object_mut(), extra) {
            o.extend(e);
        }
        Some(out)
    }

    /// The loop, for the simulator's records (`requests.csv`) at the end of a driven run.
    pub fn finish(self) -> ridepool_sim::SimResult {
        self.lp.finish(true, std::time::Instant::now())
    }

    /// The request records so far (the rows of `requests.csv`).
    pub fn records(&self) -> Vec<ridepool_sim::metrics::RequestRecord> {
        self.lp.records()
    }
}
