//! The HTTP API (`/v1`, JSON; documented in `docs/serve-openapi.json`).
//!
//! Every mutating call checks the input against the facts of the logged inputs
//! ([`Gate::check`]), appends it to the event log and `fsync`s it, and only then answers 2xx:
//! an acknowledged input is on disk. It is applied to the engine in log order, at once or
//! when the running epoch ends. Bad input is
//! a 4xx whose body names the field: `{"error": {"field": "origin", "reason": "…"}}`.
//!
//! Security: a bearer token from the tokens file on every call but `/v1/health` (401 without a
//! known token, 403 for the wrong role), bodies above the size limit are refused (413), each
//! token has a token-bucket rate limit (429), and a `requests` token sees only the requests it
//! submitted (a `read` token sees everything).

use crate::core::{Core, EpochFacts, Input, Place, PlanEvent, Refusal, Setup};
use crate::gate::Gate;
use crate::log::EventLog;
use crate::tokens::{Role, TokenId, Tokens};
use crate::ServeError;
use axum::body::Bytes;
use axum::extract::{DefaultBodyLimit, Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post, put};
use axum::{Json, Router};
use ridepool_network::Seconds;
use serde::Deserialize;
use serde_json::json;
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::convert::Infallible;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::watch;

/// How the service's clock moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClockMode {
    /// An epoch every `epoch_s` of real time.
    Wall,
    /// Epochs run when a client advances the clock (`POST /v1/clock`).
    Driven,
}

/// Limits of the HTTP layer.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Largest request body, bytes.
    pub body_bytes: usize,
    /// Sustained calls per second per token.
    pub rate_per_s: f64,
    /// Burst size per token.
    pub burst: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            body_bytes: 16 * 1024,
            rate_per_s: 500.0,
            burst: 1000.0,
        }
    }
}

/// The front: the log, the gate's facts and the inputs logged but not yet applied. Its lock
/// is held only to check, log and queue an input, never during an epoch's computation.
struct Front {
    gate: Gate,
    log: EventLog,
    /// Accepted inputs not yet applied to the engine, in log order.
    queue: Vec<Input>,
    /// The service clock (driven: the last time advanced to).
    clock: Seconds,
    /// Wall mode: service time = `start + (unix now − unix_start)`.
    wall: Option<(Seconds, i64)>,
}

impl Front {
    /// The service time now.
    fn now(&self) -> Seconds {
        match self.wall {
            Some((start, unix0)) => start + Seconds::from_millis(unix_ms() - unix0),
            None => self.clock,
        }
    }

    /// Checks, logs (durably) and queues one input; returns a request's id.
    fn accept(&mut self, input: Input) -> Result<Option<u32>, ApiError> {
        self.gate.check(&input)?;
        let bytes = serde_json::to_vec(&input).map_err(|e| ApiError::internal(e.to_string()))?;
        self.log
            .append(&bytes)
            .map_err(|e| ApiError::internal(e.to_string()))?;
        let id = self.gate.note(&input);
        self.queue.push(input);
        Ok(id)
    }
}

/// Figures for /metrics, updated by the engine, read without waiting for it.
#[derive(Clone, Copy, Debug, Default)]
struct Stats {
    last: EpochFacts,
    epoch_sum_s: f64,
    epoch_max_s: f64,
    late_epochs: u64,
    relocations: u64,
    stops_followed: u64,
}

/// Applies accepted inputs to the engine in order. The gate accepted them, so the loop should
/// too: a refusal here is a bug, reported, not a client error.
fn apply_inputs(engine: &mut Core, inputs: &[Input]) {
    for input in inputs {
        if let Err(e) = engine.apply(input) {
            tracing::error!("applying an accepted input failed: {e}");
        }
    }
}

fn unix_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

/// Digest of a token, as stored with the requests it submitted.
fn owner_of(token: &str) -> String {
    let d = Sha256::digest(token.as_bytes());
    d[..8].iter().map(|b| format!("{b:02x}")).collect()
}

/// Shared application state. Lock order: `epoch_turn`, then `engine`, then `front`. An epoch
/// holds `epoch_turn` throughout, and the engine only to begin and to commit: the plan is
/// computed with no lock, so meanwhile inputs are accepted (queued: the loop refuses them
/// in flight) and reads are answered from the state at the epoch's begin. A call that accepts
/// an input holds only `front`; one that must see the settled model (a stop report, an
/// `onboard` check) takes `epoch_turn` first.
pub struct App {
    setup: &'static Setup,
    front: Mutex<Front>,
    epoch_turn: Mutex<()>,
    engine: Mutex<Core>,
    stats: Mutex<Stats>,
    events: Mutex<Vec<PlanEvent>>,
    tokens: Tokens,
    limits: Limits,
    mode: ClockMode,
    buckets: Mutex<HashMap<TokenId, (f64, Instant)>>,
    /// Epochs run, for the event streams to wake on.
    epochs_tx: watch::Sender<u64>,
    http: Mutex<HashMap<(&'static str, u16), u64>>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Opens the data directory, replays its log (warning about a torn tail) and returns the
/// application, ready to serve.
pub fn open(
    setup: &'static Setup,
    data: &std::path::Path,
    tokens: Tokens,
    limits: Limits,
    mode: ClockMode,
    start: Seconds,
) -> Result<Arc<App>, ServeError> {
    let crate::log::Opened { log, records, torn } = EventLog::open(data)?;
    let log_path = data.join("events.log");
    if let Some(t) = &torn {
        tracing::warn!(
            "{}: a torn last record ({} bytes at offset {}: {}) was cut; it was never acknowledged",
            log_path.display(),
            t.bytes,
            t.offset,
            t.why
        );
    }
    let restored = crate::replay::rebuild(setup, &log_path, &records)?;
    let fresh = restored.is_none();
    let (gate, core, first_time, wall) = match restored {
        Some(r) => (r.gate, r.core, r.start, r.wall),
        None => {
            let wall = (mode == ClockMode::Wall).then(|| (start, unix_ms()));
            (
                Gate::new(setup, start),
                Core::new(setup, start),
                start,
                wall,
            )
        }
    };
    let clock = gate.last_epoch_time().unwrap_or(first_time);
    let stats = Stats {
        last: core.last_epoch.unwrap_or_default(),
        relocations: core.relocations,
        ..Stats::default()
    };
    let mut core = core;
    let events = core.take_events();
    let epochs = core.epochs;
    let app = Arc::new(App {
        setup,
        front: Mutex::new(Front {
            gate,
            log,
            queue: Vec::new(),
            clock,
            wall,
        }),
        epoch_turn: Mutex::new(()),
        engine: Mutex::new(core),
        stats: Mutex::new(stats),
        events: Mutex::new(events),
        tokens,
        limits,
        mode,
        buckets: Mutex::new(HashMap::new()),
        epochs_tx: watch::channel(epochs).0,
        http: Mutex::new(HashMap::new()),
    });
    if fresh {
        let start_input = Input::Start {
            time_ms: first_time.millis(),
            config: setup.config.clone(),
            unix_ms: wall.map(|w| w.1),
        };
        app.accept(start_input).map_err(|e| ServeError::Io {
            path: log_path.clone(),
            problem: e.reason,
        })?;
    }
    Ok(app)
}

/// An error answer.
#[derive(Debug)]
pub struct ApiError {
    status: StatusCode,
    field: String,
    reason: String,
}

impl ApiError {
    fn new(status: u16, field: &str, reason: impl Into<String>) -> Self {
        ApiError {
            status: StatusCode::from_u16(status).unwrap_or(StatusCode::BAD_REQUEST),
            field: field.into(),
            reason: reason.into(),
        }
    }
    fn internal(reason: String) -> Self {
        ApiError::new(500, "server", reason)
    }
}

impl From<Refusal> for ApiError {
    fn from(r: Refusal) -> Self {
        ApiError::new(r.status, &r.field, r.reason)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = Json(json!({"error": {"field": self.field, "reason": self.reason}}));
        let mut resp = (self.status, body).into_response();
        if self.status == StatusCode::UNAUTHORIZED {
            resp.headers_mut().insert(
                header::WWW_AUTHENTICATE,
                header::HeaderValue::from_static("Bearer"),
            );
        }
        resp
    }
}

impl App {
    /// Checks, logs and queues an input, then applies the queue if no epoch is computing
    /// (otherwise the epoch applies it when it ends); returns a request's id.
    fn accept(&self, input: Input) -> Result<Option<u32>, ApiError> {
        let id = lock(&self.front).accept(input)?;
        self.apply_queue_if_idle();
        Ok(id)
    }

    fn apply_queue_if_idle(&self) {
        let mut engine = match self.engine.try_lock() {
            Ok(g) => g,
            Err(std::sync::TryLockError::Poisoned(p)) => p.into_inner(),
            Err(std::sync::TryLockError::WouldBlock) => return,
        };
        self.apply_queue(&mut engine);
    }

    /// Applies every queued input, in order (the caller holds the engine); none while an
    /// epoch is in flight (its commit applies them).
    fn apply_queue(&self, engine: &mut Core) {
        if engine.epoch_in_flight() {
            return;
        }
        let queue = std::mem::take(&mut lock(&self.front).queue);
        apply_inputs(engine, &queue);
        self.publish_counts(engine);
    }

    /// Copies the engine's report counters to the figures /metrics reads.
    fn publish_counts(&self, engine: &Core) {
        let mut st = lock(&self.stats);
        st.relocations = engine.relocations;
        st.stops_followed = engine.stops_followed;
    }

    /// A stop report: checked against the model itself (so it waits for a running epoch's
    /// turn), with every earlier input applied first, then logged and applied at once, all
    /// under the locks so that log order stays apply order. Returns whether the model followed it
    /// (`false`: it had made that stop already).
    fn report(&self, input: Input) -> Result<bool, ApiError> {
        let Input::Report {
            key,
            request,
            pickup,
        } = &input
        else {
            return Err(ApiError::internal("not a report".into()));
        };
        let _turn = lock(&self.epoch_turn);
        let mut engine = lock(&self.engine);
        let mut f = lock(&self.front);
        apply_inputs(&mut engine, &std::mem::take(&mut f.queue));
        engine.check_report(key, *request, *pickup)?;
        let before = engine.stops_followed;
        f.accept(input)?;
        for now in std::mem::take(&mut f.queue) {
            engine.apply(&now)?;
        }
        self.publish_counts(&engine);
        Ok(engine.stops_followed > before)
    }

    /// Runs the next epoch: logs it and takes the queue under the front lock, applies the
    /// queue and begins the epoch holding the engine, computes the plan holding neither
    /// (inputs are accepted, reads answered), then commits it and applies what arrived
    /// meanwhile.
    /// Returns `false` (and runs nothing) when the next epoch is after service time `to`.
    fn run_epoch_if_due(&self, to: Seconds) -> Result<bool, ApiError> {
        let _turn = lock(&self.epoch_turn);
        let mut engine = lock(&self.engine);
        let (before, late) = {
            let mut f = lock(&self.front);
            let next = f.gate.next_epoch();
            if next > to {
                if f.wall.is_none() {
                    f.clock = f.clock.max(to);
                }
                return Ok(false);
            }
            let late = f.wall.is_some() && f.now() > next + engine.setup().params.epoch;
            f.accept(Input::Epoch {
                time_ms: next.millis(),
            })?;
            if f.wall.is_none() {
                f.clock = next;
            }
            (std::mem::take(&mut f.queue), late)
        };
        // The queue ends with the epoch's record: the inputs before it, then the epoch.
        let inputs = before.split_last().map_or(&[][..], |(_, rest)| rest);
        apply_inputs(&mut engine, inputs);
        let begun = engine.begin_epoch()?;
        drop(engine);
        let (plan, compute_s) = crate::core::dispatch(self.setup, &begun);
        let mut engine = lock(&self.engine);
        engine.commit_epoch(begun, plan, compute_s);
        {
            let mut st = lock(&self.stats);
            if let Some(e) = engine.last_epoch {
                st.last = e;
                st.epoch_sum_s += e.compute_s;
                st.epoch_max_s = st.epoch_max_s.max(e.compute_s);
            }
            st.late_epochs += u64::from(late);
        }
        lock(&self.events).extend(engine.take_events());
        let epochs = engine.epochs;
        self.apply_queue(&mut engine);
        drop(engine);
        self.epochs_tx.send_replace(epochs);
        Ok(true)
    }

    /// The caller's role and token id, after authentication, authorisation and rate limiting.
    fn auth(&self, headers: &HeaderMap, allowed: &[Role]) -> Result<(Role, String), ApiError> {
        let presented = headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "))
            .ok_or_else(|| ApiError::new(401, "authorization", "a bearer token is required"))?;
        let (role, id) = self
            .tokens
            .check(presented)
            .ok_or_else(|| ApiError::new(401, "authorization", "unknown token"))?;
        if !allowed.contains(&role) {
            return Err(ApiError::new(
                403,
                "authorization",
                format!(
                    "a `{}` token may not do this (needs {})",
                    role.name(),
                    allowed
                        .iter()
                        .map(|r| r.name())
                        .collect::<Vec<_>>()
                        .join(" or ")
                ),
            ));
        }
        self.take_rate(id)?;
        Ok((role, owner_of(presented)))
    }

    fn take_rate(&self, id: TokenId) -> Result<(), ApiError> {
        let mut b = lock(&self.buckets);
        let now = Instant::now();
        let (level, last) = b.entry(id).or_insert((self.limits.burst, now));
        *level = (*level + now.duration_since(*last).as_secs_f64() * self.limits.rate_per_s)
            .min(self.limits.burst);
        *last = now;
        if *level < 1.0 {
            return Err(ApiError::new(
                429,
                "authorization",
                format!("rate limit: {} calls/s per token", self.limits.rate_per_s),
            ));
        }
        *level -= 1.0;
        Ok(())
    }

    fn count(&self, route: &'static str, status: StatusCode) {
        *lock(&self.http)
            .entry((route, status.as_u16()))
            .or_default() += 1;
    }

    /// Runs every epoch due at service time `to`; returns how many ran.
    fn run_epochs_until(&self, to: Seconds) -> Result<u64, ApiError> {
        let mut ran = 0;
        while self.run_epoch_if_due(to)? {
            ran += 1;
        }
        Ok(ran)
    }
}

/// Parses a JSON body into `T`; an error names the field by its path (`origin`,
/// `destination.lat`) and says what was wrong (unknown fields are errors).
fn body<T: for<'de> Deserialize<'de>>(bytes: &Bytes) -> Result<T, ApiError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let parsed: Result<T, _> = serde_path_to_error::deserialize(de);
    parsed.map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." || path.is_empty() {
            // An unknown field is reported at its parent; serde names it in the message.
            let msg = e.inner().to_string();
            msg.strip_prefix("unknown field `")
                .and_then(|m| m.split('`').next())
                .unwrap_or("body")
                .to_string()
        } else {
            path
        };
        ApiError::new(422, &field, e.inner().to_string())
    })
}

/// A time given by a client: seconds of the day or `H:MM:SS`.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
enum TimeOfDay {
    Seconds(f64),
    Clock(String),
}

impl TimeOfDay {
    fn resolve(&self, field: &str) -> Result<Seconds, ApiError> {
        match self {
            TimeOfDay::Seconds(s) if s.is_finite() && *s >= 0.0 => Ok(Seconds::from_secs_f64(*s)),
            TimeOfDay::Seconds(s) => Err(ApiError::new(422, field, format!("{s} is not a time"))),
            TimeOfDay::Clock(c) => ridepool_demand::window::parse_time_of_day(c)
                .ok_or_else(|| ApiError::new(422, field, format!("`{c}` is not H:MM[:SS]"))),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleBody {
    position: Place,
    capacity: u8,
    #[serde(default)]
    onboard: Option<Vec<u32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RequestBody {
    origin: Place,
    destination: Place,
    #[serde(default)]
    time: Option<TimeOfDay>,
    #[serde(default)]
    seats: Option<u32>,
    #[serde(default)]
    external_id: Option<u64>,
}

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum StopKind {
    Pickup,
    Dropoff,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ReportBody {
    kind: StopKind,
    request: u32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ClockBody {
    to: TimeOfDay,
}

#[derive(Deserialize)]
struct EventsQuery {
    after: Option<u64>,
}

async fn health(State(app): State<Arc<App>>) -> Response {
    let f = lock(&app.front);
    Json(json!({
        "status": "ok",
        "clock": match app.mode { ClockMode::Wall => "wall", ClockMode::Driven => "driven" },
        "now_s": f.now().as_secs_f64(),
        "next_epoch_s": f.gate.next_epoch().as_secs_f64(),
        "epochs": f.gate.epochs(),
    }))
    .into_response()
}

/// Whether a read may see the state at a running epoch's begin, or must see the settled model.
#[derive(Clone, Copy, PartialEq, Eq)]
enum View {
    /// Never waits for the plan: during an epoch, the state at its begin.
    Current,
    /// Waits for a running epoch to commit.
    Settled,
}

/// Runs `f` on the engine with every accepted input applied (for [`View::Current`] while an
/// epoch is in flight: on the state at its begin). Off the async workers: an epoch may hold
/// the engine for a moment to begin or commit, or (for [`View::Settled`]) its turn throughout.
async fn with_engine<R: Send + 'static>(
    app: &Arc<App>,
    view: View,
    f: impl FnOnce(&Core) -> R + Send + 'static,
) -> Result<R, ApiError> {
    let app = app.clone();
    tokio::task::spawn_blocking(move || {
        let _turn = (view == View::Settled).then(|| lock(&app.epoch_turn));
        let mut engine = lock(&app.engine);
        app.apply_queue(&mut engine);
        f(&engine)
    })
    .await
    .map_err(|e| ApiError::internal(e.to_string()))
}

async fn put_vehicle(
    State(app): State<Arc<App>>,
    Path(key): Path<String>,
    headers: HeaderMap,
    bytes: Bytes,
) -> Result<Response, ApiError> {
    let r = put_vehicle_checked(&app, key, &headers, &bytes).await;
    app.count(
        "put_vehicle",
        r.as_ref().map_or_else(|e| e.status, |r| r.status()),
    );
    r
}

/// The operator's view of who is on board is compared with the model's (a registered
/// vehicle; at registration it must be empty): a difference is a 409 that lists the model's
/// passengers, so the operator reports the missing pickups or drop-offs.
async fn put_vehicle_checked(
    app: &Arc<App>,
    key: String,
    headers: &HeaderMap,
    bytes: &Bytes,
) -> Result<Response, ApiError> {
    app.auth(headers, &[Role::Fleet])?;
    let b: VehicleBody = body(bytes)?;
    let known = lock(&app.front).gate.capacity_of(&key).is_some();
    match (&b.onboard, known) {
        (Some(list), false) if !list.is_empty() => {
            return Err(ApiError::new(
                422,
                "onboard",
                "a vehicle joins empty: passengers on board at registration are not supported",
            ))
        }
        (Some(list), true) => {
            let mut theirs = list.clone();
            theirs.sort_unstable();
            let k = key.clone();
            let ours = with_engine(app, View::Settled, move |core| core.onboard_of(&k)).await?;
            if ours.as_ref() != Some(&theirs) {
                return Err(ApiError::new(
                    409,
                    "onboard",
                    format!(
                        "the model has {:?} on board vehicle {key}: report pickups and drop-offs at /v1/vehicles/{key}/events",
                        ours.unwrap_or_default()
                    ),
                ));
            }
        }
        _ => {}
    }
    put_vehicle_inner(app, key, b)
}

fn put_vehicle_inner(app: &App, key: String, b: VehicleBody) -> Result<Response, ApiError> {
    if key.is_empty()
        || key.len() > 64
        || !key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        return Err(ApiError::new(
            422,
            "id",
            "1 to 64 characters of A-Z a-z 0-9 - _ .",
        ));
    }
    let setup = app.setup;
    let node = setup.resolve("position", b.position)?;
    let known = lock(&app.front).gate.capacity_of(&key);
    // A known vehicle: a position report (the model follows it if it disagrees).
    let (input, status) = match known {
        Some(cap) if cap != b.capacity => {
            return Err(ApiError::new(
                409,
                "capacity",
                format!("vehicle {key} has {cap} seats; capacity cannot change"),
            ))
        }
        Some(_) => (
            Input::Position {
                key: key.clone(),
                node: node.0,
            },
            StatusCode::OK,
        ),
        None => (
            Input::Vehicle {
                key: key.clone(),
                node: node.0,
                capacity: b.capacity,
            },
            StatusCode::CREATED,
        ),
    };
    app.accept(input)?;
    let answer = json!({
        "id": key,
        "node": setup.net().external_id(node),
        "capacity": b.capacity,
        "accepted": if status == StatusCode::CREATED { "registered" } else { "position" },
    });
    Ok((status, Json(answer)).into_response())
}

async fn post_report(
    State(app): State<Arc<App>>,
    Path(key): Path<String>,
    headers: HeaderMap,
    bytes: Bytes,
) -> Result<Response, ApiError> {
    app.auth(&headers, &[Role::Fleet])?;
    let b: ReportBody = body(&bytes)?;
    let pickup = matches!(b.kind, StopKind::Pickup);
    let input = Input::Report {
        key: key.clone(),
        request: b.request,
        pickup,
    };
    let a = app.clone();
    let followed = tokio::task::spawn_blocking(move || a.report(input))
        .await
        .map_err(|e| ApiError::internal(e.to_string()))??;
    Ok(Json(json!({
        "vehicle": key,
        "request": b.request,
        "kind": if pickup { "pickup" } else { "dropoff" },
        "model": if followed { "followed" } else { "agreed" },
    }))
    .into_response())
}

async fn post_request(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
    bytes: Bytes,
) -> Result<Response, ApiError> {
    let r = post_request_inner(&app, &headers, &bytes);
    app.count(
        "post_request",
        r.as_ref().map_or_else(|e| e.status, |r| r.status()),
    );
    r
}

fn post_request_inner(app: &App, headers: &HeaderMap, bytes: &Bytes) -> Result<Response, ApiError> {
    let (_, owner) = app.auth(headers, &[Role::Requests])?;
    let b: RequestBody = body(bytes)?;
    let setup = app.setup;
    let origin = setup.resolve("origin", b.origin)?;
    let destination = setup.resolve("destination", b.destination)?;
    // Larger than any capacity: the gate refuses it with its range.
    let seats = u8::try_from(b.seats.unwrap_or(1)).unwrap_or(u8::MAX);
    let given = b.time.as_ref().map(|t| t.resolve("time")).transpose()?;
    let view = {
        let mut f = lock(&app.front);
        // Against the service's clock, not the next epoch's time, which lags while epochs
        // run late; this check is the front's (a clock reading), not the log's.
        let ahead = f.now() + setup.params.epoch;
        if given.is_some_and(|t| t > ahead) {
            return Err(ApiError::new(
                422,
                "time",
                format!(
                    "more than one epoch ahead of the service's clock ({} s; pre-booking is not supported)",
                    f.now().as_secs_f64()
                ),
            ));
        }
        let time = given.unwrap_or_else(|| {
            let after_last_epoch = f
                .gate
                .last_epoch_time()
                .map_or(Seconds::from_millis(0), |t| t + Seconds::from_millis(1));
            f.now().max(after_last_epoch)
        });
        let id = f
            .accept(Input::Request {
                origin: origin.0,
                destination: destination.0,
                time_ms: time.millis(),
                external_id: b.external_id,
                owner: Some(owner),
                seats,
            })?
            .ok_or_else(|| ApiError::internal("no id".into()))?;
        f.gate.waiting_view(id)
    };
    app.apply_queue_if_idle();
    Ok((StatusCode::CREATED, Json(view)).into_response())
}

async fn get_request(
    State(app): State<Arc<App>>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let (role, owner) = app.auth(&headers, &[Role::Requests, Role::Read])?;
    let id: u32 = id
        .parse()
        .map_err(|_| ApiError::new(422, "id", format!("`{id}` is not a request id")))?;
    let unknown = || ApiError::new(404, "id", format!("no request {id}"));
    let logged = {
        let f = lock(&app.front);
        let logged = f.gate.request(id).ok_or_else(unknown)?;
        if role == Role::Requests && logged.owner.as_deref() != Some(owner.as_str()) {
            // Another token's request answers like an unknown one: nothing is revealed.
            return Err(unknown());
        }
        logged.clone()
    };
    // A request accepted while an epoch computes is not in the loop yet: the log's facts.
    let view = match with_engine(&app, View::Current, move |core| {
        core.request_view(id, &logged)
    })
    .await?
    {
        Some(v) => v,
        None => lock(&app.front).gate.waiting_view(id).ok_or_else(unknown)?,
    };
    Ok(Json(view).into_response())
}

async fn get_plan(
    State(app): State<Arc<App>>,
    Path(key): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    app.auth(&headers, &[Role::Fleet, Role::Read])?;
    if lock(&app.front).gate.capacity_of(&key).is_none() {
        return Err(ApiError::new(404, "id", format!("no vehicle {key}")));
    }
    let k = key.clone();
    // A vehicle registered while an epoch computes is not in the loop yet: the log's facts.
    let plan = match with_engine(&app, View::Current, move |core| core.vehicle_plan(&k)).await? {
        Some(p) => p,
        None => lock(&app.front)
            .gate
            .pending_plan(&key)
            .ok_or_else(|| ApiError::new(404, "id", format!("no vehicle {key}")))?,
    };
    Ok(Json(plan).into_response())
}

async fn post_clock(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
    bytes: Bytes,
) -> Result<Response, ApiError> {
    app.auth(&headers, &[Role::Fleet])?;
    if app.mode != ClockMode::Driven {
        return Err(ApiError::new(
            409,
            "clock",
            "the clock is the wall clock (start with --clock driven)",
        ));
    }
    let b: ClockBody = body(&bytes)?;
    let to = b.to.resolve("to")?;
    {
        let f = lock(&app.front);
        if to < f.clock {
            return Err(ApiError::new(
                422,
                "to",
                format!("the clock is at {} s already", f.clock.as_secs_f64()),
            ));
        }
    }
    let app2 = app.clone();
    let ran = tokio::task::spawn_blocking(move || app2.run_epochs_until(to))
        .await
        .map_err(|e| ApiError::internal(e.to_string()))??;
    let (now, next) = {
        let f = lock(&app.front);
        (f.clock, f.gate.next_epoch())
    };
    let last = lock(&app.stats).last;
    Ok(Json(json!({
        "epochs_run": ran,
        "now_s": now.as_secs_f64(),
        "next_epoch_s": next.as_secs_f64(),
        "last_epoch": last,
    }))
    .into_response())
}

async fn events(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
    Query(q): Query<EventsQuery>,
) -> Result<Response, ApiError> {
    app.auth(&headers, &[Role::Read, Role::Fleet])?;
    let resume = headers
        .get("last-event-id")
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    let after = resume.or(q.after).unwrap_or(0);
    let rx = app.epochs_tx.subscribe();
    let stream = futures_util::stream::unfold(
        (app.clone(), rx, after),
        |(app, mut rx, after)| async move {
            loop {
                let batch: Vec<Event> = lock(&app.events)
                    .get(after as usize..)
                    .unwrap_or_default()
                    .iter()
                    .take(1000)
                    .map(|e| {
                        Event::default()
                            .id(e.seq.to_string())
                            .event("plan")
                            .data(serde_json::to_string(e).unwrap_or_default())
                    })
                    .collect();
                if !batch.is_empty() {
                    let n = batch.len() as u64;
                    let items: Vec<Result<Event, Infallible>> = batch.into_iter().map(Ok).collect();
                    return Some((futures_util::stream::iter(items), (app, rx, after + n)));
                }
                if rx.changed().await.is_err() {
                    return None;
                }
            }
        },
    );
    use futures_util::StreamExt;
    Ok(Sse::new(stream.flatten())
        .keep_alive(KeepAlive::new().interval(Duration::from_secs(15)))
        .into_response())
}

/// Every request's record as `requests.csv` (the simulator's format), for read tokens.
async fn requests_csv(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    app.auth(&headers, &[Role::Read])?;
    let records = with_engine(&app, View::Current, |core| core.records()).await?;
    let bytes =
        ridepool_sim::output::csv_bytes(&records).map_err(|e| ApiError::internal(e.to_string()))?;
    Ok(([(header::CONTENT_TYPE, "text/csv")], bytes).into_response())
}

async fn metrics(State(app): State<Arc<App>>, headers: HeaderMap) -> Result<Response, ApiError> {
    app.auth(&headers, &[Role::Read])?;
    let st = *lock(&app.stats);
    let (epochs, requests, vehicles, records, queued) = {
        let f = lock(&app.front);
        (
            f.gate.epochs(),
            f.gate.requests(),
            f.gate.vehicles(),
            f.log.len(),
            f.queue.len(),
        )
    };
    let mut out = String::new();
    let mut line = |name: &str, help: &str, kind: &str, v: f64| {
        out.push_str(&format!(
            "# HELP {name} {help}\n# TYPE {name} {kind}\n{name} {v}\n"
        ));
    };
    line(
        "ridepool_epochs_total",
        "Epochs started (logged; one that is computing counts).",
        "counter",
        epochs as f64,
    );
    line(
        "ridepool_epoch_compute_seconds_sum",
        "Dispatch time of all epochs.",
        "counter",
        st.epoch_sum_s,
    );
    line(
        "ridepool_epoch_compute_seconds_max",
        "Longest epoch dispatch time.",
        "gauge",
        st.epoch_max_s,
    );
    line(
        "ridepool_epoch_compute_seconds_last",
        "Last epoch's dispatch time.",
        "gauge",
        st.last.compute_s,
    );
    line(
        "ridepool_epochs_late_total",
        "Wall-clock epochs that started more than one epoch late.",
        "counter",
        st.late_epochs as f64,
    );
    line(
        "ridepool_pool_requests",
        "Requests in the pool at the last epoch.",
        "gauge",
        st.last.pool as f64,
    );
    line(
        "ridepool_open_requests",
        "Requests not yet ended after the last epoch.",
        "gauge",
        st.last.open as f64,
    );
    line(
        "ridepool_requests_total",
        "Requests accepted.",
        "counter",
        requests as f64,
    );
    line(
        "ridepool_vehicles",
        "Vehicles registered.",
        "gauge",
        vehicles as f64,
    );
    line(
        "ridepool_audit_violations",
        "Auditor violations (0 when the auditor is off).",
        "counter",
        st.last.audit_violations as f64,
    );
    line(
        "ridepool_relocations_total",
        "Position reports that moved a vehicle in the model.",
        "counter",
        st.relocations as f64,
    );
    line(
        "ridepool_stop_reports_followed_total",
        "Pickup and drop-off reports that the model had not made yet and followed.",
        "counter",
        st.stops_followed as f64,
    );
    line(
        "ridepool_plan_events_total",
        "Plan events (sequence numbers issued).",
        "counter",
        lock(&app.events).len() as f64,
    );
    line(
        "ridepool_log_records",
        "Records in the event log.",
        "counter",
        records as f64,
    );
    line(
        "ridepool_queued_inputs",
        "Accepted inputs waiting for a running epoch to end.",
        "gauge",
        queued as f64,
    );
    out.push_str("# HELP ridepool_http_responses_total HTTP responses by route and status.\n# TYPE ridepool_http_responses_total counter\n");
    if let Ok(m) = app.http.lock() {
        let mut rows: Vec<_> = m.iter().collect();
        rows.sort();
        for ((route, code), n) in rows {
            out.push_str(&format!(
                "ridepool_http_responses_total{{route=\"{route}\",code=\"{code}\"}} {n}\n"
            ));
        }
    }
    Ok(([(header::CONTENT_TYPE, "text/plain; version=0.0.4")], out).into_response())
}

async fn not_found() -> ApiError {
    ApiError::new(404, "path", "no such endpoint")
}

/// The routes.
pub fn router(app: Arc<App>) -> Router {
    let limit = app.limits.body_bytes;
    Router::new()
        .route("/v1/health", get(health))
        .route("/v1/vehicles/{id}", put(put_vehicle))
        .route("/v1/vehicles/{id}/plan", get(get_plan))
        .route("/v1/vehicles/{id}/events", post(post_report))
        .route("/v1/requests", post(post_request))
        .route("/v1/requests/{id}", get(get_request))
        .route("/v1/export/requests.csv", get(requests_csv))
        .route("/v1/clock", post(post_clock))
        .route("/v1/events", get(events))
        .route("/metrics", get(metrics))
        .fallback(not_found)
        .layer(DefaultBodyLimit::max(limit))
        .with_state(app)
}

/// Serves until `shutdown` resolves; in wall mode runs the epochs on time.
pub async fn serve(
    app: Arc<App>,
    listener: tokio::net::TcpListener,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<(), ServeError> {
    if app.mode == ClockMode::Wall {
        let app = app.clone();
        tokio::spawn(async move {
            loop {
                let (now, next) = {
                    let f = lock(&app.front);
                    (f.now(), f.gate.next_epoch())
                };
                if now < next {
                    let wait = (next - now).millis().max(1) as u64;
                    tokio::time::sleep(Duration::from_millis(wait)).await;
                    continue;
                }
                let a = app.clone();
                let r = tokio::task::spawn_blocking(move || a.run_epochs_until(now)).await;
                if let Ok(Err(e)) = r {
                    tracing::error!("epoch failed: {}", e.reason);
                    tokio::time::sleep(Duration::from_secs(1)).await;
                }
            }
        });
    }
    axum::serve(listener, router(app))
        .with_graceful_shutdown(shutdown)
        .await
        .map_err(|e| ServeError::Listen(e.to_string()))
}
