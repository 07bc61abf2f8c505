//! A bounded load test of a running `ridepool serve` on loopback (documented in
//! docs/serve.md, not run in CI): `V` vehicles each report their position every 5 s (a read of
//! their plan, then a PUT of the node it names: what a fleet that follows its plans sends),
//! and requests arrive at `R` per second between random nodes, for `S` seconds. Prints p50,
//! p99 and max latency per endpoint, the answers by status, and the service's epoch figures
//! from /metrics.
//!
//! ```sh
//! cargo run --release -p ridepool-serve --example load -- \
//!   URL TOKENS_FILE NETWORK VEHICLES REQUESTS_PER_S SECONDS
//! ```

// ureq 2's error type is large; these closures only hand it straight back.
#![allow(clippy::result_large_err)]

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

type Samples = Arc<Mutex<BTreeMap<&'static str, Vec<f64>>>>;
type Codes = Arc<Mutex<BTreeMap<(&'static str, u16), u64>>>;

fn timed(
    samples: &Samples,
    codes: &Codes,
    name: &'static str,
    f: impl FnOnce() -> Result<ureq::Response, ureq::Error>,
) -> Option<serde_json::Value> {
    let t = Instant::now();
    let r = f();
    let ms = t.elapsed().as_secs_f64() * 1000.0;
    let (code, body) = match r {
        Ok(resp) => (resp.status(), resp.into_json().ok()),
        Err(ureq::Error::Status(c, _)) => (c, None),
        Err(_) => (0, None),
    };
    if let Ok(mut s) = samples.lock() {
        s.entry(name).or_default().push(ms);
    }
    if let Ok(mut c) = codes.lock() {
        *c.entry((name, code)).or_default() += 1;
    }
    body
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 7 {
        eprintln!("usage: load URL TOKENS NETWORK VEHICLES REQUESTS_PER_S SECONDS");
        std::process::exit(2);
    }
    let url = args[1].trim_end_matches('/').to_string();
    let ridepool_serve::tokens::ClientTokens {
        fleet,
        requests,
        read,
    } = ridepool_serve::tokens::ClientTokens::read(std::path::Path::new(&args[2]))
        .unwrap_or_else(|e| panic!("{e}"));
    let (net, _) = ridepool_network::import::load(&args[3], &Default::default()).expect("network");
    let ids: Vec<i64> = (0..net.num_nodes())
        .map(|i| net.external_id(ridepool_network::NodeId(i as u32)))
        .collect();
    let vehicles: usize = args[4].parse().expect("vehicles");
    let rate: f64 = args[5].parse().expect("rate");
    let seconds: u64 = args[6].parse().expect("seconds");
    let samples: Samples = Arc::default();
    let codes: Codes = Arc::default();
    let agent = ureq::AgentBuilder::new().max_idle_connections(64).build();
    let auth = |t: &str| format!("Bearer {t}");
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    eprintln!("registering {vehicles} vehicles ...");
    for v in 0..vehicles {
        let node = ids[(next() % ids.len() as u64) as usize];
        timed(&samples, &codes, "PUT vehicle (register)", || {
            agent
                .put(&format!("{url}/v1/vehicles/v{v}"))
                .set("Authorization", &auth(&fleet))
                .send_json(serde_json::json!({"position": {"node": node}, "capacity": 4}))
        });
    }
    let stop = Arc::new(AtomicBool::new(false));
    let start = Instant::now();
    let mut handles = Vec::new();
    let threads = 8;
    for k in 0..threads {
        let (agent, samples, codes, stop) =
            (agent.clone(), samples.clone(), codes.clone(), stop.clone());
        let (url, fleet, read) = (url.clone(), fleet.clone(), read.clone());
        handles.push(std::thread::spawn(move || {
            let mine: Vec<usize> = (k..vehicles).step_by(threads).collect();
            let period = Duration::from_secs(5);
            let mut round = 0u32;
            while !stop.load(Ordering::Relaxed) {
                let due = start + period * round;
                for (j, v) in mine.iter().enumerate() {
                    // Spread each thread's vehicles over the 5 s.
                    let at = due + period.mul_f64(j as f64 / mine.len().max(1) as f64);
                    if let Some(w) = at.checked_duration_since(Instant::now()) {
                        std::thread::sleep(w);
                    }
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    let plan = timed(&samples, &codes, "GET plan", || {
                        agent
                            .get(&format!("{url}/v1/vehicles/v{v}/plan"))
                            .set("Authorization", &format!("Bearer {read}"))
                            .call()
                    });
                    if let Some(node) = plan.and_then(|p| p["node"].as_i64()) {
                        timed(&samples, &codes, "PUT vehicle (position)", || {
                            agent
                                .put(&format!("{url}/v1/vehicles/v{v}"))
                                .set("Authorization", &format!("Bearer {fleet}"))
                                .send_json(
                                    serde_json::json!({"position": {"node": node}, "capacity": 4}),
                                )
                        });
                    }
                }
                round += 1;
            }
        }));
    }
    {
        let (agent, samples, codes, stop) =
            (agent.clone(), samples.clone(), codes.clone(), stop.clone());
        let (url, requests) = (url.clone(), requests.clone());
        let ids = ids.clone();
        handles.push(std::thread::spawn(move || {
            let mut n = 0u64;
            while !stop.load(Ordering::Relaxed) {
                let at = start + Duration::from_secs_f64(n as f64 / rate);
                if let Some(w) = at.checked_duration_since(Instant::now()) {
                    std::thread::sleep(w);
                }
                let (o, d) = (ids[(next() % ids.len() as u64) as usize], ids[(next() % ids.len() as u64) as usize]);
                if o != d {
                    timed(&samples, &codes, "POST request", || {
                        agent
                            .post(&format!("{url}/v1/requests"))
                            .set("Authorization", &format!("Bearer {requests}"))
                            .send_json(serde_json::json!({"origin": {"node": o}, "destination": {"node": d}}))
                    });
                }
                n += 1;
            }
        }));
    }
    std::thread::sleep(Duration::from_secs(seconds));
    stop.store(true, Ordering::SeqCst);
    for h in handles {
        let _ = h.join();
    }
    let wall = start.elapsed().as_secs_f64();
    println!("load for {wall:.0} s: {vehicles} vehicles reporting every 5 s, {rate} requests/s\n");
    println!("| endpoint | calls | calls/s | p50 (ms) | p99 (ms) | max (ms) |\n|---|---|---|---|---|---|");
    for (name, v) in samples.lock().expect("samples").iter_mut() {
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        let per_s = if name.contains("register") {
            f64::NAN
        } else {
            v.len() as f64 / wall
        };
        println!(
            "| {name} | {} | {per_s:.0} | {:.2} | {:.2} | {:.2} |",
            v.len(),
            q(0.5),
            q(0.99),
            q(1.0)
        );
    }
    println!("\nanswers by status: {:?}", codes.lock().expect("codes"));
    let m = agent
        .get(&format!("{url}/metrics"))
        .set("Authorization", &format!("Bearer {read}"))
        .call()
        .ok()
        .and_then(|r| r.into_string().ok())
        .unwrap_or_default();
    for l in m
        .lines()
        .filter(|l| !l.starts_with('#') && !l.contains("http_responses"))
    {
        println!("{l}");
    }
}
