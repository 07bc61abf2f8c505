//! What decides whether an input is accepted: the facts of the logged inputs (vehicles, the
//! last request's time, the epochs logged), kept apart from the epoch loop so that a request
//! can be checked, logged and acknowledged while an epoch computes. Every accepted input is
//! noted here when it is logged and applied to the [`crate::core::Core`] later, in log order;
//! replay does the same, so the gate and the core agree after any prefix of the log.

use crate::core::{Input, Refusal, Setup};
use ridepool_network::{NodeId, Seconds};
use std::collections::HashMap;

/// A logged request, as a client sees it before its first epoch.
#[derive(Clone, Debug)]
pub struct Logged {
    /// Origin node.
    pub origin: NodeId,
    /// Destination node.
    pub destination: NodeId,
    /// Request time.
    pub time: Seconds,
    /// Shortest travel time origin → destination.
    pub direct: Seconds,
    /// Seats the party needs.
    pub seats: u8,
    /// Digest of the token that submitted it.
    pub owner: Option<String>,
}

/// A registered vehicle's facts.
#[derive(Clone, Copy, Debug)]
struct Registered {
    /// Seats.
    capacity: u8,
    /// The last registered or reported node (dense index).
    node: u32,
}

/// The facts of the logged inputs.
pub struct Gate {
    setup: &'static Setup,
    started: bool,
    /// Registered vehicles by key.
    vehicles: HashMap<String, Registered>,
    next_epoch: Seconds,
    epochs: u64,
    requests: Vec<Logged>,
}

impl Gate {
    /// Before any input: the first epoch at `start`.
    pub fn new(setup: &'static Setup, start: Seconds) -> Gate {
        Gate {
            setup,
            started: false,
            vehicles: HashMap::new(),
            next_epoch: start,
            epochs: 0,
            requests: Vec::new(),
        }
    }

    /// The next epoch's time.
    pub fn next_epoch(&self) -> Seconds {
        self.next_epoch
    }

    /// The last logged epoch's time.
    pub fn last_epoch_time(&self) -> Option<Seconds> {
        (self.epochs > 0).then(|| self.next_epoch - self.setup.params.epoch)
    }

    /// Epochs logged.
    pub fn epochs(&self) -> u64 {
        self.epochs
    }

    /// A registered vehicle's seats.
    pub fn capacity_of(&self, key: &str) -> Option<u8> {
        self.vehicles.get(key).map(|v| v.capacity)
    }

    /// Vehicles registered.
    pub fn vehicles(&self) -> usize {
        self.vehicles.len()
    }

    /// A logged request.
    pub fn request(&self, id: u32) -> Option<&Logged> {
        self.requests.get(id as usize)
    }

    /// Requests logged.
    pub fn requests(&self) -> usize {
        self.requests.len()
    }

    fn last_request_time(&self) -> Option<Seconds> {
        self.requests.last().map(|r| r.time)
    }

    /// Whether the input may be accepted; the refusal names the field.
    pub fn check(&self, input: &Input) -> Result<(), Refusal> {
        let nodes = self.setup.net().num_nodes() as u32;
        match input {
            Input::Start { .. } if self.started => {
                Err(Refusal::new(409, "start", "the service has started"))
            }
            Input::Start { .. } => Ok(()),
            _ if !self.started => Err(Refusal::new(409, "start", "the log has no start")),
            Input::Vehicle {
                key,
                node,
                capacity,
            } => {
                if self.vehicles.contains_key(key) {
                    return Err(Refusal::new(
                        409,
                        "id",
                        format!("vehicle {key} is registered"),
                    ));
                }
                if *node >= nodes {
                    return Err(Refusal::new(422, "position", "not a node"));
                }
                if *capacity == 0 || *capacity > self.setup.max_capacity {
                    return Err(Refusal::new(
                        422,
                        "capacity",
                        format!("must be in 1..={}", self.setup.max_capacity),
                    ));
                }
                Ok(())
            }
            Input::Position { key, node } => {
                if !self.vehicles.contains_key(key) {
                    return Err(Refusal::new(404, "id", format!("no vehicle {key}")));
                }
                if *node >= nodes {
                    return Err(Refusal::new(422, "position", "not a node"));
                }
                Ok(())
            }
            Input::Report { key, request, .. } => {
                if !self.vehicles.contains_key(key) {
                    return Err(Refusal::new(404, "id", format!("no vehicle {key}")));
                }
                if *request as usize >= self.requests.len() {
                    return Err(Refusal::new(
                        404,
                        "request",
                        format!("no request {request}"),
                    ));
                }
                Ok(())
            }
            Input::Request {
                origin,
                destination,
                time_ms,
                seats,
                ..
            } => {
                if *seats == 0 || *seats > self.setup.max_capacity {
                    return Err(Refusal::new(
                        422,
                        "seats",
                        format!(
                            "must be in 1..={} (the largest capacity a vehicle may have)",
                            self.setup.max_capacity
                        ),
                    ));
                }
                if *origin >= nodes {
                    return Err(Refusal::new(422, "origin", "not a node"));
                }
                if *destination >= nodes {
                    return Err(Refusal::new(422, "destination", "not a node"));
                }
                if origin == destination {
                    return Err(Refusal::new(
                        422,
                        "destination",
                        "is the origin's node (nothing to drive)",
                    ));
                }
                let t = Seconds::from_millis(*time_ms);
                if let Some(ran) = self.last_epoch_time() {
                    if t <= ran {
                        return Err(Refusal::new(
                            422,
                            "time",
                            format!("the epoch at {} s already ran", ran.as_secs_f64()),
                        ));
                    }
                }
                if let Some(last) = self.last_request_time() {
                    if t < last {
                        return Err(Refusal::new(
                            422,
                            "time",
                            format!(
                                "before the last request's ({} s): requests are taken in time order",
                                last.as_secs_f64()
                            ),
                        ));
                    }
                }
                Ok(())
            }
            Input::Epoch { time_ms } => {
                if Seconds::from_millis(*time_ms) != self.next_epoch {
                    return Err(Refusal::new(409, "time", "not the next epoch's time"));
                }
                Ok(())
            }
        }
    }

    /// Notes an accepted (checked and logged) input; returns a request's id.
    pub fn note(&mut self, input: &Input) -> Option<u32> {
        match input {
            Input::Start { .. } => self.started = true,
            Input::Vehicle {
                key,
                capacity,
                node,
            } => {
                self.vehicles.insert(
                    key.clone(),
                    Registered {
                        capacity: *capacity,
                        node: *node,
                    },
                );
            }
            Input::Position { key, node } => {
                if let Some(v) = self.vehicles.get_mut(key) {
                    v.node = *node;
                }
            }
            Input::Report { .. } => {}
            Input::Request {
                origin,
                destination,
                time_ms,
                owner,
                seats,
                ..
            } => {
                let (o, d) = (NodeId(*origin), NodeId(*destination));
                self.requests.push(Logged {
                    origin: o,
                    destination: d,
                    time: Seconds::from_millis(*time_ms),
                    direct: self
                        .setup
                        .times()
                        .oracle_at(Seconds::from_millis(*time_ms))
                        .tt(o, d),
                    seats: *seats,
                    owner: owner.clone(),
                });
                return Some(self.requests.len() as u32 - 1);
            }
            Input::Epoch { .. } => {
                self.epochs += 1;
                self.next_epoch += self.setup.params.epoch;
            }
        }
        None
    }

    /// The plan of a vehicle the loop has not seen yet (registered while an epoch computes):
    /// where it was registered or last reported, empty.
    pub fn pending_plan(&self, key: &str) -> Option<serde_json::Value> {
        let Registered { capacity, node } = *self.vehicles.get(key)?;
        Some(serde_json::json!({
            "id": key,
            "node": self.setup.net().external_id(NodeId(node)),
            "capacity": capacity,
            "onboard": [],
            "rebalancing": false,
            "stops": [],
        }))
    }

    /// The answer about a request the loop has not seen yet (it waits for its first epoch).
    pub fn waiting_view(&self, id: u32) -> Option<serde_json::Value> {
        let mut view = request_head(self.setup, id, self.request(id)?);
        view["status"] = "waiting".into();
        Some(view)
    }
}

/// What every answer about a request starts with: its id, ends, time, seats and deadlines.
pub(crate) fn request_head(setup: &Setup, id: u32, r: &Logged) -> serde_json::Value {
    let net = setup.net();
    let limits = setup.params.limits;
    serde_json::json!({
        "id": id,
        "origin": net.external_id(r.origin),
        "destination": net.external_id(r.destination),
        "time_s": r.time.as_secs_f64(),
        "seats": r.seats,
        "pickup_deadline_s": (r.time + limits.max_wait).as_secs_f64(),
        "dropoff_deadline_s": (r.time + r.direct + limits.max_delay).as_secs_f64(),
    })
}
