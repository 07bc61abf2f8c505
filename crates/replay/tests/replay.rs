//! The replay's inputs and outputs: trajectories checked against the network and the run's
//! own summary, the page and the PNG, errors on bad run folders, and the page in a real
//! browser (Debian's chromium driven by playwright-core).

use ridepool_demand::Request;
use ridepool_network::Seconds;
use ridepool_replay::state::{counts, Index};
use ridepool_replay::{figure, html, ReplayError, Run};
use ridepool_sim::engine::EpochLoop;
use ridepool_sim::events::Purpose;
use ridepool_sim::hooks::{HookError, Hooks};
use ridepool_sim::{load, output, Scenario};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

fn small_scenario() -> Scenario {
    Scenario {
        trajectories: true,
        method: ridepool_sim::Method::Speedup,
        vehicles: 60,
        max_wait_s: 120.0,
        max_delay_s: 240.0,
        ..Scenario::default()
    }
}

/// A small run with trajectories: the embedded default scenario (a 20x20 grid, 15 minutes)
/// with 60 vehicles, Ω/Δ 120/240 s and the Speed-up method, so that some requests are
/// rejected and some vehicles rebalance (one-to-one).
fn small_run(dir: &Path) -> Scenario {
    let s = small_scenario();
    let inputs = load::load(&s).expect("inputs");
    let res = ridepool_sim::simulate(&s, &inputs, &AtomicBool::new(false), &mut |_| {})
        .expect("simulate");
    assert_eq!(res.summary.audit_violations, 0, "{:?}", res.audit_messages);
    output::write(dir, &res).expect("write");
    s
}

/// [`small_run`] with an acceptance rule that declines every seventh request (stepped with
/// `sim::hooks`), so that the page's `declined` count is exercised too.
fn small_run_declining(dir: &Path) {
    struct EverySeventh;
    impl Hooks for EverySeventh {
        fn accept(&mut self, r: &Request, _: Seconds) -> Result<bool, HookError> {
            Ok(r.id.0 % 7 != 3)
        }
    }
    let s = small_scenario();
    let inputs = load::load(&s).expect("inputs");
    let d = ridepool_sim::dispatcher_for(&s, &inputs).expect("dispatcher");
    let p = ridepool_sim::run_params(&s, &inputs).expect("params");
    let mut lp = EpochLoop::new(inputs.run_inputs(), &d, &p);
    while !lp.all_ended() && !lp.overran() {
        lp.step_with(&mut EverySeventh).expect("step");
    }
    let mut res = lp.finish(true, std::time::Instant::now());
    ridepool_sim::fill_summary(&s, &inputs, &mut res);
    assert_eq!(res.summary.audit_violations, 0, "{:?}", res.audit_messages);
    assert!(res.summary.n_declined > 0);
    output::write(dir, &res).expect("write");
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn trajectories_drive_the_network_and_add_up_to_the_summary() {
    let dir = tempfile::tempdir().expect("tmp");
    small_run(dir.path());
    let run = Run::read(dir.path(), None).expect("read");
    assert!(!run.traj.legs.is_empty());
    let (mut km, mut empty, mut rebal) = (0.0, 0.0, 0.0);
    let index = Index::new(&run);
    for l in &run.traj.legs {
        let mut t = l.depart;
        for (w, &a) in l.nodes.windows(2).zip(&l.arrive) {
            let tt = run
                .net
                .edge_time(w[0], w[1])
                .unwrap_or_else(|| panic!("leg of vehicle {} uses a non-edge", l.vehicle));
            assert_eq!(a - t, tt, "edge time of vehicle {}'s leg", l.vehicle);
            t = a;
            let m = run.net.edge_length_m(w[0], w[1]).unwrap_or(0.0) / 1000.0;
            km += m;
            if l.load == 0 {
                empty += m;
            }
            if l.purpose == Purpose::Rebalancing {
                rebal += m;
            }
        }
        // The load a leg was driven with is the one requests.csv implies mid-leg.
        let mid = Seconds::from_millis((l.depart.millis() + l.end().1.millis()) / 2);
        let at = index.vehicle_at(&run, l.vehicle as usize, mid);
        assert_eq!(at.load, l.load as u32, "vehicle {} at {mid}", l.vehicle);
        assert!(at.moving);
    }
    let s = &run.summary;
    assert!(close(km, s.vehicle_km), "{km} vs {}", s.vehicle_km);
    assert!(close(empty, s.empty_km), "{empty} vs {}", s.empty_km);
    assert!(
        close(rebal, s.rebalancing_km),
        "{rebal} vs {}",
        s.rebalancing_km
    );
    // At the end every request is served or rejected, and nobody waits.
    let (_, end) = run.span();
    let c = counts(&run, &index.fleet_at(&run, end), end);
    assert_eq!(c.served, s.n_served);
    assert_eq!(c.rejected, s.n_rejected);
    assert_eq!((c.waiting, c.onboard), (0, 0));
    // Every planned stop names a request of the vehicle that planned it or one it lost later.
    for p in &run.traj.plans {
        for st in &p.stops {
            let r = &run.requests[st.request.idx()];
            assert!(
                r.time <= p.time,
                "request {} planned before it arrived",
                r.id
            );
        }
    }
}

#[test]
fn page_and_png_are_made_and_bad_folders_are_explained() {
    let dir = tempfile::tempdir().expect("tmp");
    small_run(dir.path());
    let run = Run::read(dir.path(), None).expect("read");
    let (from, to) = run.span();
    let (page, stats) = html::page(&run, from, to);
    assert!(page.contains("<canvas id=\"map\""));
    assert!(!page.contains("{{"), "every placeholder filled");
    assert!(
        !page.contains("http://") && !page.contains("https://"),
        "nothing from the network"
    );
    assert_eq!(stats.legs, run.traj.legs.len());
    // A partial range keeps fewer legs.
    let mid = Seconds::from_millis((from.millis() + to.millis()) / 2);
    let (_, part) = html::page(&run, mid, to);
    assert!(part.legs < stats.legs);
    assert!(ridepool_replay::range(&run, Some(to + Seconds::new(60)), None).is_err());

    if ridepool_experiment::plot::fonts_ready() {
        let png = dir.path().join("at.png");
        figure::write_png(&run, mid, 800, &png).expect("png");
        assert!(not_blank(&png), "the PNG shows something");
    }

    // Errors name the file, the line and the field.
    let traj = dir.path().join("trajectories.csv.gz");
    let text = "vehicle,purpose,load,depart_s,nodes,arrive_s\n0,service,0,28800,0;1,28790\n";
    std::fs::write(&traj, output::gzip(text)).expect("write");
    let e = Run::read(dir.path(), None)
        .err()
        .expect("arrival before departure");
    let msg = e.to_string();
    assert!(
        msg.contains("trajectories.csv.gz:2:") && msg.contains("arrive_s"),
        "{msg}"
    );
    std::fs::remove_file(&traj).expect("rm");
    let e = Run::read(dir.path(), None).err().expect("no trajectories");
    assert!(matches!(e, ReplayError::NoTrajectories(_)), "{e}");
    assert!(e.to_string().contains("--trajectories on"), "{e}");
}

/// More than 1 % of pixels differ from the corner's colour, in more than 5 colours.
fn not_blank(png: &Path) -> bool {
    let dec = png::Decoder::new(std::fs::File::open(png).expect("open"));
    let mut r = dec.read_info().expect("png");
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).expect("frame");
    let px = info.color_type.samples();
    let pixels: Vec<&[u8]> = buf[..info.buffer_size()].chunks(px).collect();
    let bg = pixels[0];
    let differ = pixels.iter().filter(|p| p[..3] != bg[..3]).count();
    let colours: std::collections::BTreeSet<&[u8]> = pixels.iter().map(|p| &p[..3]).collect();
    differ * 100 > pixels.len() && colours.len() > 5
}

fn browser_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/browser")
}

/// Debian's chromium, node and the test's `node_modules` (`npm ci` in tests/browser, which
/// scripts/install-deps.sh runs), or why not.
fn browser_tools() -> Result<(), String> {
    let chromium = std::env::var("RIDEPOOL_CHROMIUM").unwrap_or("/usr/bin/chromium".into());
    if !Path::new(&chromium).exists() {
        return Err(format!(
            "no browser at {chromium} (apt-get install chromium)"
        ));
    }
    if Command::new("node").arg("--version").output().is_err() {
        return Err("no node".into());
    }
    if !browser_dir().join("node_modules/playwright-core").exists() {
        return Err(format!(
            "no playwright-core: run `npm ci` in {}",
            browser_dir().display()
        ));
    }
    Ok(())
}

#[test]
fn the_page_in_a_real_browser_shows_the_outputs_counts() {
    if let Err(why) = browser_tools() {
        // CI sets RIDEPOOL_BROWSER_TESTS=1 (and installs the tools): there, missing is a failure.
        assert!(
            std::env::var("RIDEPOOL_BROWSER_TESTS").is_err(),
            "browser test cannot run: {why}"
        );
        eprintln!("skipped: {why}");
        return;
    }
    let dir = tempfile::tempdir().expect("tmp");
    small_run_declining(dir.path());
    let run = Run::read(dir.path(), None).expect("read");
    let (from, to) = run.span();
    let (page, _) = html::page(&run, from, to);
    let page_path = dir.path().join("replay.html");
    std::fs::write(&page_path, page).expect("write page");
    // Three instants (counts computed from the outputs by the Rust side): early, the one with
    // the most vehicles rebalancing, and one after rejections began.
    let index = Index::new(&run);
    let at = |t: Seconds| counts(&run, &index.fleet_at(&run, t), t);
    let candidates: Vec<Seconds> = (0..)
        .map(|k| from + Seconds::new(37 + 30 * k))
        .take_while(|&t| t <= run.requests.last().expect("requests").time)
        .collect();
    let busiest = *candidates
        .iter()
        .max_by_key(|&&t| at(t).rebalancing)
        .expect("times");
    let late = candidates[candidates.len() * 3 / 4];
    let times = [candidates[2], busiest, late];
    let seen: Vec<_> = times.iter().map(|&t| at(t)).collect();
    assert!(seen.iter().any(|c| c.rebalancing > 0), "{seen:?}");
    assert!(seen.iter().any(|c| c.rejected > 0), "{seen:?}");
    assert!(seen.iter().any(|c| c.declined > 0), "{seen:?}");
    assert!(
        seen.iter().all(|c| c.waiting > 0 && c.in_service > 0),
        "{seen:?}"
    );
    let expect: Vec<serde_json::Value> = times
        .iter()
        .map(|&t| {
            let c = counts(&run, &index.fleet_at(&run, t), t);
            serde_json::json!({"ms": t.millis(), "clock": figure::clock(t), "counts": c})
        })
        .collect();
    // The vehicle to click: the one farthest from any other at the last instant.
    let t = times[2];
    let (x, y) = ridepool_replay::blob::project(&run);
    let pos: Vec<(f64, f64)> = index
        .fleet_at(&run, t)
        .iter()
        .map(|v| {
            let (a, b) = (v.from.idx(), v.to.idx());
            (
                x[a] as f64 + (x[b] - x[a]) as f64 * v.frac,
                y[a] as f64 + (y[b] - y[a]) as f64 * v.frac,
            )
        })
        .collect();
    let nearest = |i: usize| {
        pos.iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, p)| (p.0 - pos[i].0).powi(2) + (p.1 - pos[i].1).powi(2))
            .fold(f64::MAX, f64::min)
    };
    let click = (0..pos.len())
        .max_by(|&a, &b| nearest(a).total_cmp(&nearest(b)))
        .expect("vehicles");
    let expect_path = dir.path().join("expect.json");
    let body = serde_json::json!({"times": expect, "click_vehicle": click});
    std::fs::write(&expect_path, body.to_string()).expect("write");
    let shot = dir.path().join("shot.png");
    let out = Command::new("node")
        .arg(browser_dir().join("replay.test.mjs"))
        .arg(&page_path)
        .arg(&expect_path)
        .arg(&shot)
        .current_dir(browser_dir())
        .output()
        .expect("node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "browser test failed:\n{stdout}\n{stderr}"
    );
    eprintln!("{stdout}");
    assert!(not_blank(&shot), "the screenshot shows the map");
}
