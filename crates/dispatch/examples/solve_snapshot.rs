//! Dispatches a dumped snapshot (see `RIDEPOOL_DUMP_SNAPSHOT` in ridepool-sim) with the given
//! network and prints each phase's time: a tool for studying one hard epoch.
//! `cargo run --release -p ridepool-dispatch --example solve_snapshot -- NETWORK SNAPSHOT.json`
//! (`NO_MIP_CUTS=1`: the solver with its MIP stages built without the LP's cuts,
//! `Steps::MIP_WITHOUT_CUTS`).
#![allow(missing_docs)]

use ridepool_dispatch::{DispatchConfig, Dispatcher, Snapshot};
use ridepool_network::{import, oracle};
use std::sync::Arc;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (net, _) = import::load(&args[1], &Default::default()).expect("network");
    let o = oracle::build(Arc::new(net), oracle::Backend::Matrix);
    let snap: Snapshot =
        serde_json::from_slice(&std::fs::read(&args[2]).expect("read")).expect("json");
    let mut cfg = DispatchConfig::default();
    let tuning = &mut cfg.tuning;
    if let Some(g) = args.get(3) {
        tuning.solver.mip_gap = g.parse().expect("gap");
    }
    if let Ok(v) = std::env::var("VCAP") {
        tuning.max_vehicles_per_request = v.parse().expect("VCAP");
    }
    if let Ok(v) = std::env::var("RCAP") {
        tuning.max_requests_per_vehicle = v.parse().expect("RCAP");
    }
    if let Some(t) = args.get(4) {
        tuning.solver.time_limit_s = t.parse().expect("time");
    }
    let d = if std::env::var("NO_MIP_CUTS").is_ok() {
        use ridepool_dispatch::assign::decompose::Decomposing;
        use ridepool_dispatch::assign::highs_solver::{HighsWith, Steps};
        Dispatcher::with_solver(
            cfg,
            None,
            Box::new(Decomposing::new(HighsWith(Steps::MIP_WITHOUT_CUTS))),
        )
        .expect("dispatcher")
    } else {
        Dispatcher::new(cfg, None).expect("dispatcher")
    };
    let p = d.dispatch(&snap, &ridepool_network::Times::fixed(o.as_ref()));
    let s = &p.stats;
    println!(
        "pool {} cols {} rows {} status {} | rv {:.3} rtv {:.3} ilp {:.3} | greedy {:.1} objective {:.1} gap {:.2e}",
        s.pool, s.ilp_columns, s.ilp_rows, s.ilp_status, s.rv_s, s.rtv_s, s.ilp_s, s.greedy_objective, s.objective, s.ilp_gap
    );
}
