//! `ridepool serve` end to end, as a separate process on a free loopback port: every
//! endpoint's happy path and its errors, authentication and limits, the event stream, crash
//! recovery after SIGKILL, and `simulate --via` equal to the in-process run on real data.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

const FLEET: &str = "fleet-token-000000000001";
const REQUESTS: &str = "requests-token-0000000001";
const OTHER_REQUESTS: &str = "requests-token-0000000002";
const READ: &str = "read-token-00000000000001";

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_ridepool")
}

fn tokens(dir: &Path) -> PathBuf {
    let p = dir.join("tokens");
    std::fs::write(
        &p,
        format!(
            "# roles\nfleet {FLEET}\nrequests {REQUESTS}\nrequests {OTHER_REQUESTS}\nread {READ}\n"
        ),
    )
    .expect("tokens");
    p
}

/// A running server, killed when dropped.
struct Server {
    child: Child,
    url: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start(dir: &Path, data: &Path, extra: &[&str]) -> Server {
    let mut child = Command::new(bin())
        .args([
            "serve",
            "--clock",
            "driven",
            "--listen",
            "127.0.0.1:0",
            "--tokens",
        ])
        .arg(tokens(dir))
        .arg("--data")
        .arg(data)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn serve");
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut line)
        .expect("read");
    let Some(url) = line.trim().strip_prefix("ridepool serve: listening on ") else {
        let mut err = String::new();
        let _ = child
            .stderr
            .take()
            .expect("stderr")
            .read_to_string(&mut err);
        panic!("serve did not start: {line} {err}");
    };
    Server {
        url: url.to_string(),
        child,
    }
}

/// (status, JSON body) of a call; `token` empty for none.
fn call(method: &str, url: &str, token: &str, body: Option<&str>) -> (u16, serde_json::Value) {
    let mut req = ureq::request(method, url);
    if !token.is_empty() {
        req = req.set("Authorization", &format!("Bearer {token}"));
    }
    let resp = match body {
        Some(b) => req.set("Content-Type", "application/json").send_string(b),
        None => req.call(),
    };
    let (code, r) = match resp {
        Ok(r) => (r.status(), r),
        Err(ureq::Error::Status(code, r)) => (code, r),
        Err(e) => panic!("{method} {url}: {e}"),
    };
    let text = r.into_string().expect("body");
    (
        code,
        serde_json::from_str(&text).unwrap_or(serde_json::Value::String(text)),
    )
}

/// The service's next epoch time, s.
fn next_epoch_s(url: &str) -> f64 {
    call("GET", &format!("{url}/v1/health"), "", None).1["next_epoch_s"]
        .as_f64()
        .expect("next epoch")
}

/// Drives the clock to `to` s: the status and the answer.
fn clock_to(url: &str, to: f64) -> (u16, serde_json::Value) {
    call(
        "POST",
        &format!("{url}/v1/clock"),
        FLEET,
        Some(&format!(r#"{{"to": {to}}}"#)),
    )
}

fn field(v: &serde_json::Value) -> &str {
    v["error"]["field"].as_str().unwrap_or("")
}

#[test]
fn endpoints_answer_and_refuse_clearly() {
    let dir = tempfile::tempdir().expect("tmp");
    let srv = start(dir.path(), &dir.path().join("data"), &["--max-body", "512"]);
    let u = |p: &str| format!("{}{p}", srv.url);

    let (code, h) = call("GET", &u("/v1/health"), "", None);
    assert_eq!((code, h["clock"].as_str()), (200, Some("driven")));

    // Vehicles: register, refuse a second registration, bad bodies, wrong role.
    let v = r#"{"position": {"node": 0}, "capacity": 4}"#;
    assert_eq!(call("PUT", &u("/v1/vehicles/car-1"), FLEET, Some(v)).0, 201);
    // Registered: a PUT is a position report; where the model has it changes nothing, a
    // seat count that differs is a conflict, another node moves it.
    let (code, p) = call("PUT", &u("/v1/vehicles/car-1"), FLEET, Some(v));
    assert_eq!((code, p["node"].as_i64()), (200, Some(0)));
    let (code, e) = call(
        "PUT",
        &u("/v1/vehicles/car-1"),
        FLEET,
        Some(r#"{"position": {"node": 0}, "capacity": 3}"#),
    );
    assert_eq!((code, field(&e)), (409, "capacity"));
    let (code, p) = call(
        "PUT",
        &u("/v1/vehicles/car-1"),
        FLEET,
        Some(r#"{"position": {"node": 57}, "capacity": 4}"#),
    );
    assert_eq!((code, p["node"].as_i64()), (200, Some(57)));
    let (code, e) = call("PUT", &u("/v1/vehicles/car-2"), REQUESTS, Some(v));
    assert_eq!((code, field(&e)), (403, "authorization"));
    let (code, e) = call(
        "PUT",
        &u("/v1/vehicles/car-2"),
        FLEET,
        Some(r#"{"position": {"node": 0}, "capacity": 40}"#),
    );
    assert_eq!((code, field(&e)), (422, "capacity"));
    let (code, e) = call(
        "PUT",
        &u("/v1/vehicles/car-2"),
        FLEET,
        Some(r#"{"position": {"node": 0, "lat": 1.0}, "capacity": 4}"#),
    );
    assert_eq!((code, field(&e)), (422, "position"), "{e}");
    assert_eq!(call("PUT", &u("/v1/vehicles/car-2"), FLEET, Some(v)).0, 201);
    let (code, plan) = call("GET", &u("/v1/vehicles/car-2/plan"), READ, None);
    assert_eq!((code, plan["id"].as_str()), (200, Some("car-2")));
    assert_eq!(call("GET", &u("/v1/vehicles/nope/plan"), READ, None).0, 404);

    // Requests: authentication first.
    let good = r#"{"origin": {"node": 12}, "destination": {"node": 300}}"#;
    let (code, e) = call("POST", &u("/v1/requests"), "", Some(good));
    assert_eq!((code, field(&e)), (401, "authorization"));
    assert_eq!(
        call("POST", &u("/v1/requests"), "not-a-token-at-all", Some(good)).0,
        401
    );
    assert_eq!(call("POST", &u("/v1/requests"), READ, Some(good)).0, 403);
    // Bad bodies name the field.
    for (body, status, name) in [
        ("{\"origin\": 5", 422, "origin"),
        (r#"{"origin": {"node": 12}}"#, 422, "body"),
        (
            r#"{"origin": {"node": 12}, "destination": {"node": 300}, "colour": 1}"#,
            422,
            "colour",
        ),
        (
            r#"{"origin": {"node": 99999}, "destination": {"node": 300}}"#,
            422,
            "origin",
        ),
        (
            r#"{"origin": {"node": 12}, "destination": {"lat": 0.0, "lon": 0.0}}"#,
            422,
            "destination",
        ),
        (
            r#"{"origin": {"node": 12}, "destination": {"node": 300}, "seats": 9}"#,
            422,
            "seats",
        ),
        (
            r#"{"origin": {"node": 12}, "destination": {"node": 300}, "time": "25:99"}"#,
            422,
            "time",
        ),
    ] {
        let (code, e) = call("POST", &u("/v1/requests"), REQUESTS, Some(body));
        assert_eq!((code, field(&e)), (status, name), "{body}: {e}");
    }
    let big = format!(
        r#"{{"origin": {{"node": 12}}, "destination": {{"node": 300}}, "pad": "{}"}}"#,
        "x".repeat(1000)
    );
    assert_eq!(
        call("POST", &u("/v1/requests"), REQUESTS, Some(&big)).0,
        413
    );

    // A good request, both forms of a place.
    let (code, r) = call(
        "POST",
        &u("/v1/requests"),
        REQUESTS,
        Some(
            r#"{"origin": {"node": 12}, "destination": {"lat": 40.75, "lon": -73.98}, "external_id": 77}"#,
        ),
    );
    assert_eq!(code, 201, "{r}");
    let id = r["id"].as_u64().expect("id");
    assert!(r["pickup_deadline_s"].as_f64() > r["time_s"].as_f64());
    let (code, st) = call("GET", &u(&format!("/v1/requests/{id}")), REQUESTS, None);
    assert_eq!((code, st["status"].as_str()), (200, Some("waiting")));
    // Another requests token cannot see it; a read token can; unknown ids are 404.
    assert_eq!(
        call(
            "GET",
            &u(&format!("/v1/requests/{id}")),
            OTHER_REQUESTS,
            None
        )
        .0,
        404
    );
    assert_eq!(
        call("GET", &u(&format!("/v1/requests/{id}")), READ, None).0,
        200
    );
    assert_eq!(call("GET", &u("/v1/requests/999"), READ, None).0, 404);
    assert_eq!(call("GET", &u("/v1/requests/x"), READ, None).0, 422);

    // The clock: an epoch assigns the request; the plan and the event stream show it.
    let now = h["next_epoch_s"].as_f64().expect("next epoch");
    let (code, c) = clock_to(&srv.url, now + 60.0);
    assert_eq!((code, c["epochs_run"].as_u64()), (200, Some(3)), "{c}");
    let (_, st) = call("GET", &u(&format!("/v1/requests/{id}")), READ, None);
    assert!(
        matches!(
            st["status"].as_str(),
            Some("assigned" | "picked_up" | "dropped_off")
        ),
        "{st}"
    );
    let vehicle = st["vehicle"].as_str().expect("vehicle").to_string();
    let mut onboard_checked = false;
    // The vehicle reports the pickup (and then the drop-off); the model follows or agrees.
    let other = if vehicle == "car-1" { "car-2" } else { "car-1" };
    let pickup = format!(r#"{{"kind": "pickup", "request": {id}}}"#);
    let (code, e) = call(
        "POST",
        &u(&format!("/v1/vehicles/{other}/events")),
        FLEET,
        Some(&pickup),
    );
    assert_eq!(
        (code, field(&e)),
        (409, "request"),
        "another vehicle's pickup: {e}"
    );
    let (code, e) = call(
        "POST",
        &u(&format!("/v1/vehicles/{vehicle}/events")),
        REQUESTS,
        Some(&pickup),
    );
    assert_eq!((code, field(&e)), (403, "authorization"));
    let (code, e) = call(
        "POST",
        &u(&format!("/v1/vehicles/{vehicle}/events")),
        FLEET,
        Some(r#"{"kind": "beam", "request": 0}"#),
    );
    assert_eq!((code, field(&e)), (422, "kind"), "{e}");
    let (code, e) = call(
        "POST",
        &u(&format!("/v1/vehicles/{vehicle}/events")),
        FLEET,
        Some(r#"{"kind": "pickup", "request": 999}"#),
    );
    assert_eq!((code, field(&e)), (404, "request"));
    let (code, r) = call(
        "POST",
        &u(&format!("/v1/vehicles/{vehicle}/events")),
        FLEET,
        Some(&pickup),
    );
    assert_eq!(code, 200, "{r}");
    let (_, st) = call("GET", &u(&format!("/v1/requests/{id}")), READ, None);
    assert!(
        matches!(st["status"].as_str(), Some("picked_up" | "dropped_off")),
        "{st}"
    );
    if st["status"] == "picked_up" {
        // The operator's view of who is on board is checked against the model's.
        let node = call(
            "GET",
            &u(&format!("/v1/vehicles/{vehicle}/plan")),
            READ,
            None,
        )
        .1["node"]
            .as_i64()
            .expect("node");
        let wrong = format!(r#"{{"position": {{"node": {node}}}, "capacity": 4, "onboard": []}}"#);
        let (code, e) = call(
            "PUT",
            &u(&format!("/v1/vehicles/{vehicle}")),
            FLEET,
            Some(&wrong),
        );
        assert_eq!((code, field(&e)), (409, "onboard"), "{e}");
        let right =
            format!(r#"{{"position": {{"node": {node}}}, "capacity": 4, "onboard": [{id}]}}"#);
        assert_eq!(
            call(
                "PUT",
                &u(&format!("/v1/vehicles/{vehicle}")),
                FLEET,
                Some(&right)
            )
            .0,
            200
        );
        onboard_checked = true;
    }
    let dropoff = format!(r#"{{"kind": "dropoff", "request": {id}}}"#);
    let (code, r) = call(
        "POST",
        &u(&format!("/v1/vehicles/{vehicle}/events")),
        FLEET,
        Some(&dropoff),
    );
    assert_eq!(code, 200, "{r}");
    let (_, st) = call("GET", &u(&format!("/v1/requests/{id}")), READ, None);
    assert_eq!(st["status"].as_str(), Some("dropped_off"), "{st}");
    let (code, r) = call(
        "POST",
        &u(&format!("/v1/vehicles/{vehicle}/events")),
        FLEET,
        Some(&dropoff),
    );
    assert_eq!(
        (code, r["model"].as_str()),
        (200, Some("agreed")),
        "a repeated report agrees"
    );
    // (Deterministic: the driven clock and the inputs fix where the passenger is.)
    assert!(
        onboard_checked,
        "the pickup report left the passenger on board"
    );
    let (code, e) = call("POST", &u("/v1/clock"), FLEET, Some(r#"{"to": 10}"#));
    assert_eq!((code, field(&e)), (422, "to"));
    let (code, e) = call(
        "POST",
        &u("/v1/requests"),
        REQUESTS,
        Some(&format!(
            r#"{{"origin": {{"node": 12}}, "destination": {{"node": 300}}, "time": {now}}}"#
        )),
    );
    assert_eq!(
        (code, field(&e)),
        (422, "time"),
        "a time before the last epoch"
    );
    let stream = ureq::get(&u("/v1/events?after=0"))
        .set("Authorization", &format!("Bearer {READ}"))
        .call()
        .expect("events");
    let mut lines = BufReader::new(stream.into_reader()).lines();
    let mut got = Vec::new();
    while got.len() < 3 {
        got.push(lines.next().expect("line").expect("read"));
    }
    assert!(got.iter().any(|l| l == "event: plan"), "{got:?}");
    assert!(got.iter().any(|l| l == "id: 1"), "{got:?}");
    let data = got
        .iter()
        .find_map(|l| l.strip_prefix("data: "))
        .expect("data");
    let ev: serde_json::Value = serde_json::from_str(data).expect("json");
    assert_eq!(ev["vehicle"].as_str(), Some(vehicle.as_str()));

    let metrics = ureq::get(&u("/metrics"))
        .set("Authorization", &format!("Bearer {READ}"))
        .call()
        .expect("metrics")
        .into_string()
        .expect("text");
    assert!(metrics.contains("ridepool_epochs_total 3"), "{metrics}");
    assert!(metrics.contains("ridepool_audit_violations 0"));
    assert!(
        metrics.contains("ridepool_relocations_total 1"),
        "{metrics}"
    );
    assert_eq!(call("GET", &u("/metrics"), FLEET, None).0, 403);
    assert_eq!(call("GET", &u("/v1/nothing"), READ, None).0, 404);

    // The committed OpenAPI file and the routes agree: every documented path and method is
    // served (not the fallback's "no such endpoint").
    let spec: serde_json::Value = serde_json::from_slice(
        &std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../docs/serve-openapi.json"
        ))
        .expect("openapi"),
    )
    .expect("json");
    let paths = spec["paths"].as_object().expect("paths");
    assert!(paths.len() >= 9);
    for (path, methods) in paths {
        for method in methods.as_object().expect("methods").keys() {
            if path == "/v1/events" {
                continue; // a stream: checked above
            }
            let concrete = path.replace("{id}", "car-1");
            let (_, e) = call(&method.to_uppercase(), &u(&concrete), READ, Some("{}"));
            assert_ne!(
                field(&e),
                "path",
                "{method} {path} is documented but not served"
            );
        }
    }
}

#[test]
fn each_token_is_rate_limited() {
    let dir = tempfile::tempdir().expect("tmp");
    let srv = start(dir.path(), &dir.path().join("data"), &["--rate", "5"]);
    let url = format!("{}/v1/vehicles/none/plan", srv.url);
    let codes: Vec<u16> = (0..30).map(|_| call("GET", &url, READ, None).0).collect();
    assert!(codes.contains(&429), "{codes:?}");
    assert_eq!(codes[0], 404);
    // Another token has its own budget.
    assert_eq!(call("GET", &url, FLEET, None).0, 404);
}

#[test]
fn a_killed_server_restarts_with_every_acknowledged_request_and_nothing_else() {
    let dir = tempfile::tempdir().expect("tmp");
    let data = dir.path().join("data");
    let mut srv = start(dir.path(), &data, &[]);
    let v = r#"{"position": {"node": 0}, "capacity": 4}"#;
    assert_eq!(
        call("PUT", &format!("{}/v1/vehicles/a", srv.url), FLEET, Some(v)).0,
        201
    );
    let start_s = next_epoch_s(&srv.url);
    // A client thread streams requests; the server is killed in the middle of the stream.
    let url = srv.url.clone();
    let client = std::thread::spawn(move || {
        let mut acked: Vec<(u64, u64)> = Vec::new();
        for k in 0..100_000u64 {
            let body = format!(
                r#"{{"origin": {{"node": {}}}, "destination": {{"node": {}}}, "time": {start_s}, "external_id": {k}}}"#,
                k % 300,
                (k * 7 + 1) % 300 + 50
            );
            let r = ureq::post(&format!("{url}/v1/requests"))
                .set("Authorization", &format!("Bearer {REQUESTS}"))
                .send_string(&body);
            match r {
                Ok(resp) => {
                    let v: serde_json::Value = resp.into_json().expect("json");
                    acked.push((v["id"].as_u64().expect("id"), k));
                }
                Err(ureq::Error::Status(..)) => {}
                Err(_) => break, // the server is gone
            }
        }
        acked
    });
    std::thread::sleep(std::time::Duration::from_millis(700));
    // SIGKILL: no chance to flush or clean up.
    srv.child.kill().expect("kill");
    let _ = srv.child.wait();
    let acked = client.join().expect("client");
    assert!(
        acked.len() > 10,
        "only {} requests acknowledged before the kill",
        acked.len()
    );
    let srv = start(dir.path(), &data, &[]);
    let csv = ureq::get(&format!("{}/v1/export/requests.csv", srv.url))
        .set("Authorization", &format!("Bearer {READ}"))
        .call()
        .expect("csv")
        .into_string()
        .expect("text");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    // Every acknowledged request is there with its id and the client's id; at most one more
    // (written and synced, killed before its answer was sent) and nothing else.
    assert!(
        rows.len() == acked.len() || rows.len() == acked.len() + 1,
        "{} rows for {} acknowledged",
        rows.len(),
        acked.len()
    );
    for (id, k) in &acked {
        let row: Vec<&str> = rows[*id as usize].split(',').collect();
        assert_eq!(
            (row[0], row[1]),
            (id.to_string().as_str(), k.to_string().as_str())
        );
    }
    // Their status as the API answers it (the first and last acknowledged: the rate limit
    // would refuse thousands of reads).
    for (id, _) in [acked[0], acked[acked.len() - 1]] {
        let (code, st) = call("GET", &format!("{}/v1/requests/{id}", srv.url), READ, None);
        assert_eq!(
            (code, st["status"].as_str()),
            (200, Some("waiting")),
            "{st}"
        );
    }
    // The vehicle survived too, and the service goes on numbering after the last record.
    assert_eq!(
        call(
            "GET",
            &format!("{}/v1/vehicles/a/plan", srv.url),
            READ,
            None
        )
        .0,
        200
    );
    let (code, r) = call(
        "POST",
        &format!("{}/v1/requests", srv.url),
        REQUESTS,
        Some(&format!(
            r#"{{"origin": {{"node": 1}}, "destination": {{"node": 99}}, "time": {start_s}}}"#
        )),
    );
    assert_eq!(code, 201, "{r}");
    assert_eq!(r["id"].as_u64(), Some(rows.len() as u64));
}

/// Manhattan (real network and trips): the simulator driving the service over HTTP writes the
/// same `requests.csv` as the in-process run, byte for byte, and so does the live log replayed
/// offline; with one seat per request and with parties of one to three.
#[test]
fn simulate_via_http_equals_the_in_process_run() {
    let shared = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if !shared.join("manhattan").is_dir() {
        eprintln!("skipped: {} not present", shared.display());
        return;
    }
    let scenario = |dir: &Path, requests: &Path| {
        let path = dir.join("s.toml");
        std::fs::write(
            &path,
            format!(
                "network = {:?}\nrequests = {:?}\nwindow = \"07:30-07:45\"\nvehicles = 120\nmethod = \"speedup\"\nmax_wait_s = 120\nmax_delay_s = 240\n",
                shared.join("manhattan"),
                requests
            ),
        )
        .expect("scenario");
        path
    };
    let singles = tempfile::tempdir().expect("tmp");
    let trips = shared.join("nyc-2016-01/requests_10.csv");
    let single_scenario = scenario(singles.path(), &trips);
    via_equals_in_process(singles.path(), &single_scenario);
    // The same requests as parties of 1, 2, 1, 3, ... seats, in a node-id trip file.
    let parties = tempfile::tempdir().expect("tmp");
    let s = ridepool_sim::Scenario::from_file(&single_scenario).expect("scenario");
    let inputs = ridepool_sim::load::load(&s).expect("inputs");
    let reqs: Vec<ridepool_demand::Request> = inputs
        .demand
        .requests
        .iter()
        .enumerate()
        .map(|(i, r)| ridepool_demand::Request {
            seats: [1, 2, 1, 3][i % 4],
            ..r.clone()
        })
        .collect();
    let file = parties.path().join("parties.csv");
    ridepool_demand::write::write_node_csv(&file, &reqs, &inputs.net).expect("write");
    via_equals_in_process(parties.path(), &scenario(parties.path(), &file));
    let csv = std::fs::read_to_string(parties.path().join("via/requests.csv")).expect("csv");
    let seats_col = csv
        .lines()
        .next()
        .and_then(|h| h.split(',').position(|c| c == "seats"))
        .expect("seats column");
    assert!(
        csv.lines()
            .skip(1)
            .any(|l| l.split(',').nth(seats_col) == Some("3")),
        "no party of three in the service's requests.csv"
    );
}

/// `simulate --via` a driven service on `scenario`, the in-process run, and `serve-replay` of
/// the service's log give the same `requests.csv`; the replay's audit is clean.
fn via_equals_in_process(dir: &Path, scenario: &Path) {
    let srv = start(
        dir,
        &dir.join("data"),
        &["--config", scenario.to_str().expect("path")],
    );
    let via = dir.join("via");
    let inproc = dir.join("inproc");
    let ok = Command::new(bin())
        .args(["simulate", "--config"])
        .arg(scenario)
        .args(["--via", &srv.url, "--via-tokens"])
        .arg(dir.join("tokens"))
        .arg("--out")
        .arg(&via)
        .status()
        .expect("via");
    assert!(ok.success());
    let ok = Command::new(bin())
        .args(["simulate", "--config"])
        .arg(scenario)
        .arg("--out")
        .arg(&inproc)
        .stdout(Stdio::null())
        .status()
        .expect("in process");
    assert!(ok.success());
    let a = std::fs::read(via.join("requests.csv")).expect("via csv");
    let b = std::fs::read(inproc.join("requests.csv")).expect("csv");
    assert!(a.len() > 1000 && a.iter().filter(|&&c| c == b'\n').count() > 100);
    assert!(
        a == b,
        "requests.csv differs between --via and the in-process run"
    );
    let (_, m) = call("GET", &format!("{}/v1/health", srv.url), "", None);
    assert!(m["epochs"].as_u64() > Some(20));
    // The live log, replayed offline through the dispatcher and the auditor: the same run.
    let replayed = dir.join("replayed");
    let out = Command::new(bin())
        .args(["serve-replay"])
        .arg(dir.join("data"))
        .arg("--config")
        .arg(scenario)
        .arg("--out")
        .arg(&replayed)
        .output()
        .expect("serve-replay");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let c = std::fs::read(replayed.join("requests.csv")).expect("replayed csv");
    assert!(
        c == a,
        "serve-replay's requests.csv differs from the live run's"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(replayed.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["audited"].as_bool(), Some(true));
    assert_eq!(summary["audit_violations"].as_u64(), Some(0));
}

/// Requests are accepted (logged, answered 201) while an epoch computes: a heavy epoch (the
/// PNAS method, hundreds of requests on 40 vehicles) is still running when the answer comes;
/// so are reads of plans and of requests the epoch took in.
#[test]
fn requests_are_accepted_while_an_epoch_computes() {
    let dir = tempfile::tempdir().expect("tmp");
    let srv = start(dir.path(), &dir.path().join("data"), &["--rate", "100000"]);
    let u = |p: &str| format!("{}{p}", srv.url);
    for v in 0..40 {
        let body = format!(r#"{{"position": {{"node": {}}}, "capacity": 4}}"#, v * 9);
        assert_eq!(
            call("PUT", &u(&format!("/v1/vehicles/v{v}")), FLEET, Some(&body)).0,
            201
        );
    }
    for k in 0..400u64 {
        let body = format!(
            r#"{{"origin": {{"node": {}}}, "destination": {{"node": {}}}}}"#,
            k % 397,
            (k * 13 + 101) % 397
        );
        let (code, r) = call("POST", &u("/v1/requests"), REQUESTS, Some(&body));
        assert!(code == 201 || field(&r) == "destination", "{r}");
    }
    let to = next_epoch_s(&srv.url);
    let url = srv.url.clone();
    let clock = std::thread::spawn(move || clock_to(&url, to));
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(
        !clock.is_finished(),
        "the epoch was too quick to test anything"
    );
    let (code, r) = call(
        "POST",
        &u("/v1/requests"),
        REQUESTS,
        Some(r#"{"origin": {"node": 3}, "destination": {"node": 250}}"#),
    );
    // Reads do not wait for the plan either: a plan and a request the epoch has taken in
    // are answered from the state at the epoch's begin.
    let (plan_code, plan) = call("GET", &u("/v1/vehicles/v3/plan"), READ, None);
    let (seen_code, seen) = call("GET", &u("/v1/requests/0"), READ, None);
    // What arrives during the epoch is not in the loop yet; it is answered from the log.
    let new_id = r["id"].as_u64().expect("id");
    let (new_code, new) = call("GET", &u(&format!("/v1/requests/{new_id}")), READ, None);
    let late_car = r#"{"position": {"node": 44}, "capacity": 4}"#;
    let (car_code, _) = call("PUT", &u("/v1/vehicles/late"), FLEET, Some(late_car));
    let (late_code, late) = call("GET", &u("/v1/vehicles/late/plan"), READ, None);
    let answered_during_epoch = !clock.is_finished();
    assert_eq!(
        (new_code, new["status"].as_str()),
        (200, Some("waiting")),
        "{new}"
    );
    assert_eq!(car_code, 201);
    assert_eq!(
        (late_code, late["node"].as_i64()),
        (200, Some(44)),
        "{late}"
    );
    assert_eq!(code, 201, "{r}");
    assert_eq!(r["status"].as_str(), Some("waiting"));
    assert_eq!(
        (plan_code, plan["id"].as_str()),
        (200, Some("v3")),
        "{plan}"
    );
    assert_eq!(
        (seen_code, seen["status"].as_str()),
        (200, Some("waiting")),
        "{seen}"
    );
    assert!(answered_during_epoch, "a call waited for the epoch");
    // The answer came after the epoch's record: its time is after that epoch.
    assert!(r["time_s"].as_f64() > Some(to), "{r}");
    let (code, h) = call("GET", &u("/v1/health"), "", None);
    assert_eq!((code, h["epochs"].as_u64()), (200, Some(1)));
    drop(srv); // the epoch need not finish
    let _ = clock.join();
}

fn metric(url: &str, name: &str) -> f64 {
    let text = ureq::get(&format!("{url}/metrics"))
        .set("Authorization", &format!("Bearer {READ}"))
        .call()
        .expect("metrics")
        .into_string()
        .expect("text");
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{name} ")))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{name} not in {text}"))
}

/// The first `n` server-sent events after `after` (as `id`/`data` pairs).
fn sse(
    url: &str,
    after: Option<u64>,
    last_event_id: Option<u64>,
    n: usize,
) -> Vec<(String, String)> {
    let mut req = ureq::get(&format!(
        "{url}/v1/events{}",
        after.map_or(String::new(), |a| format!("?after={a}"))
    ))
    .set("Authorization", &format!("Bearer {READ}"));
    if let Some(id) = last_event_id {
        req = req.set("Last-Event-ID", &id.to_string());
    }
    let mut lines = BufReader::new(req.call().expect("events").into_reader()).lines();
    let mut out = Vec::new();
    let mut id = String::new();
    while out.len() < n {
        let l = lines.next().expect("line").expect("read");
        if let Some(v) = l.strip_prefix("id: ") {
            id = v.to_string();
        } else if let Some(v) = l.strip_prefix("data: ") {
            out.push((id.clone(), v.to_string()));
        }
    }
    out
}

/// A restart on the same data directory gives the same state: requests, plans, plan events
/// with their sequence numbers; the event stream resumes from a sequence number.
#[test]
fn a_restart_restores_plans_and_event_sequence_numbers() {
    let dir = tempfile::tempdir().expect("tmp");
    let data = dir.path().join("data");
    let srv = start(dir.path(), &data, &[]);
    let u = |p: &str| format!("{}{p}", srv.url);
    for v in 0..10 {
        let body = format!(r#"{{"position": {{"node": {}}}, "capacity": 4}}"#, v * 37);
        assert_eq!(
            call("PUT", &u(&format!("/v1/vehicles/v{v}")), FLEET, Some(&body)).0,
            201
        );
    }
    for k in 0..30u64 {
        let body = format!(
            r#"{{"origin": {{"node": {}}}, "destination": {{"node": {}}}}}"#,
            (k * 31) % 397,
            (k * 17 + 200) % 397
        );
        call("POST", &u("/v1/requests"), REQUESTS, Some(&body));
    }
    let t0 = next_epoch_s(&srv.url);
    let (code, _) = clock_to(&srv.url, t0 + 90.0);
    assert_eq!(code, 200);
    let n = metric(&srv.url, "ridepool_plan_events_total") as usize;
    assert!(n >= 3, "{n} plan events");
    let events = sse(&srv.url, Some(0), None, n);
    assert_eq!(events[0].0, "1");
    assert_eq!(events[n - 1].0, n.to_string());
    // Resuming: after=k and Last-Event-ID: k both start at k + 1.
    assert_eq!(sse(&srv.url, Some(1), None, 1)[0], events[1]);
    assert_eq!(sse(&srv.url, None, Some(2), 1)[0], events[2]);
    let plans: Vec<serde_json::Value> = (0..10)
        .map(|v| call("GET", &u(&format!("/v1/vehicles/v{v}/plan")), READ, None).1)
        .collect();
    let csv = |url: &str| {
        ureq::get(&format!("{url}/v1/export/requests.csv"))
            .set("Authorization", &format!("Bearer {READ}"))
            .call()
            .expect("csv")
            .into_string()
            .expect("text")
    };
    let before = csv(&srv.url);
    drop(srv);
    let srv = start(dir.path(), &data, &[]);
    assert_eq!(csv(&srv.url), before);
    for (v, p) in plans.iter().enumerate() {
        let (_, q) = call(
            "GET",
            &format!("{}/v1/vehicles/v{v}/plan", srv.url),
            READ,
            None,
        );
        assert_eq!(&q, p, "plan of v{v}");
    }
    assert_eq!(metric(&srv.url, "ridepool_plan_events_total") as usize, n);
    assert_eq!(sse(&srv.url, Some(0), None, n), events);
    let (_, h) = call("GET", &format!("{}/v1/health", srv.url), "", None);
    assert_eq!(h["next_epoch_s"].as_f64(), Some(t0 + 120.0));
}

/// The wall clock runs epochs by itself.
#[test]
fn the_wall_clock_runs_epochs_on_time() {
    let dir = tempfile::tempdir().expect("tmp");
    let scenario = dir.path().join("s.toml");
    std::fs::write(&scenario, "epoch_s = 1\n").expect("scenario");
    let mut child = Command::new(bin())
        .args(["serve", "--listen", "127.0.0.1:0", "--tokens"])
        .arg(tokens(dir.path()))
        .arg("--data")
        .arg(dir.path().join("data"))
        .arg("--config")
        .arg(&scenario)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut line)
        .expect("read");
    let srv = Server {
        url: line
            .trim()
            .trim_start_matches("ridepool serve: listening on ")
            .to_string(),
        child,
    };
    std::thread::sleep(std::time::Duration::from_millis(3500));
    let (_, h) = call("GET", &format!("{}/v1/health", srv.url), "", None);
    assert_eq!(h["clock"].as_str(), Some("wall"));
    let epochs = h["epochs"].as_u64().expect("epochs");
    assert!(
        (2..=5).contains(&epochs),
        "{epochs} epochs in 3.5 s of 1 s epochs"
    );
    let (code, e) = clock_to(&srv.url, 1.0);
    assert_eq!((code, field(&e)), (409, "clock"));
}

/// A party of three rides in the 4-seat car, not in the 2-seat car that stands beside it
/// (registered first, so it would win a tie); a party of five exceeds every capacity.
#[test]
fn a_party_rides_where_its_seats_fit() {
    let dir = tempfile::tempdir().expect("tmp");
    let srv = start(dir.path(), &dir.path().join("data"), &[]);
    let u = |p: &str| format!("{}{p}", srv.url);
    for (key, cap) in [("small", 2), ("big", 4)] {
        let body = format!(r#"{{"position": {{"node": 12}}, "capacity": {cap}}}"#);
        let put = call(
            "PUT",
            &u(&format!("/v1/vehicles/{key}")),
            FLEET,
            Some(&body),
        );
        assert_eq!(put.0, 201, "{}", put.1);
    }
    let (code, e) = call(
        "POST",
        &u("/v1/requests"),
        REQUESTS,
        Some(r#"{"origin": {"node": 12}, "destination": {"node": 300}, "seats": 5}"#),
    );
    assert_eq!((code, field(&e)), (422, "seats"), "{e}");
    let (code, r) = call(
        "POST",
        &u("/v1/requests"),
        REQUESTS,
        Some(r#"{"origin": {"node": 12}, "destination": {"node": 300}, "seats": 3}"#),
    );
    assert_eq!((code, r["seats"].as_u64()), (201, Some(3)), "{r}");
    let id = r["id"].as_u64().expect("id");
    let (code, c) = clock_to(&srv.url, next_epoch_s(&srv.url));
    assert_eq!(code, 200, "{c}");
    let (_, st) = call("GET", &u(&format!("/v1/requests/{id}")), READ, None);
    // Both cars stand at the origin: the big one picks the party up at the epoch.
    assert_eq!(
        (
            st["status"].as_str(),
            st["vehicle"].as_str(),
            st["seats"].as_u64()
        ),
        (Some("picked_up"), Some("big"), Some(3)),
        "{st}"
    );
    let (_, plan) = call("GET", &u("/v1/vehicles/small/plan"), READ, None);
    assert!(
        plan["stops"].as_array().is_none_or(|s| s.is_empty()),
        "{plan}"
    );
}
