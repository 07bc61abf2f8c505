//! The RV step's shared search ([`Planner::plan_each`]: each vehicle's passengers' drop-offs
//! ordered once for all its candidate requests) changes no RV edge on a real state: the paper
//! grid's `original` 1,000 × 10-seat Ω 300 cell (Manhattan, the synthesized Monday of 116,000
//! requests over 06:00–12:00) simulated from 08:00 and captured at 08:06, with vehicles of up
//! to ten passengers. For both deadline checks, every request's edges (vehicle and route) equal
//! what planning each candidate vehicle for it alone ([`Planner::plan`]) gives, and the shared
//! search spends fewer search nodes. Equal edges make equal trips, ILPs and assignments
//! downstream, so no epoch's objective changes.

mod common;

use ridepool_dispatch::config::Pruning;
use ridepool_dispatch::planner::Planner;
use ridepool_dispatch::rv;
use ridepool_dispatch::{PoolIdx, VehicleId};
use ridepool_network::Seconds;
use ridepool_sim::config::DemandSpec;
use ridepool_sim::{load, Method, Scenario};

#[test]
fn the_shared_rv_search_changes_no_edge_on_a_real_state() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let d = |p: &str| data.join(p);
    let base = Scenario {
        network: d("manhattan").to_string_lossy().into_owned(),
        demand: DemandSpec::Zones {
            zones: d("nyc-2018-zones/taxi_zones.geojson"),
            od: d("nyc-2018-zones/od_counts_15min.csv"),
            weekday: "mon".into(),
            total: Some(116_000.0),
            scale: None,
            day_window: Some("06:00-12:00".into()),
        },
        window: "08:00-08:07".into(),
        vehicles: 1000,
        capacity: 10,
        max_wait_s: 300.0,
        max_delay_s: 600.0,
        method: Method::Original,
        audit: false,
        ..Default::default()
    };
    let inputs = load::load(&base).expect("inputs");
    let snap = ridepool_sim::capture(&base, &inputs, Seconds::new(8 * 3600 + 360))
        .expect("warm-up")
        .expect("captured snapshot");
    let most = snap.vehicles.iter().map(|v| v.onboard.len()).max();
    assert!(most >= Some(6), "most passengers on board: {most:?}");
    let (from, to) = snap.horizon();
    let times = inputs.times.view(from, to);
    let cfg = base.dispatch_config().expect("config");
    let cands = rv::candidates(&snap, &times, &cfg);
    for pruning in [Pruning::AtArrival, Pruning::LookAhead] {
        let planner = Planner::new(&times, cfg.tuning.planner.clone(), pruning);
        let (g, stats) = rv::build(&planner, &snap, &cfg, None);
        let (mut edges, mut nodes) = (0, 0);
        for (r, vehicles) in cands.iter().enumerate() {
            let r = PoolIdx(r as u32);
            for &v in vehicles {
                let alone = planner.plan(snap.vehicle(v), &[snap.request(r)], &mut nodes);
                assert_eq!(g.edge(r, v), alone.as_ref(), "{pruning:?}: {r:?}, {v:?}");
                edges += usize::from(alone.is_some());
            }
        }
        assert_eq!(g.rv_edges(), edges, "{pruning:?}");
        assert!(edges > 1_000, "{pruning:?}: {edges} edges");
        // The same checks vehicle by vehicle, to count the shared search's nodes alone.
        let mut per_vehicle = vec![Vec::new(); snap.vehicles.len()];
        for (r, vehicles) in cands.iter().enumerate() {
            for v in vehicles {
                per_vehicle[v.idx()].push(snap.request(PoolIdx(r as u32)));
            }
        }
        let mut shared = 0;
        for (v, reqs) in per_vehicle.iter().enumerate() {
            let v = snap.vehicle(VehicleId(v as u32));
            let each = planner.plan_each(v, reqs, &mut shared);
            let alone: Vec<_> = reqs.iter().map(|r| planner.plan(v, &[r], &mut 0)).collect();
            assert_eq!(each, alone, "{pruning:?}: {:?}", v.id);
        }
        assert!(
            shared < nodes,
            "{pruning:?}: {shared} search nodes shared, {nodes} one by one"
        );
        eprintln!(
            "{pruning:?}: {} checks, {edges} edges, search nodes {shared} shared against {nodes} one by one",
            stats.checks
        );
    }
}
