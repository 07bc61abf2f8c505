//! Live inputs: a loop that starts with no request and no vehicle and is given them as they
//! come ([`EpochLoop::submit`], [`EpochLoop::add_vehicle`]) runs exactly the batch run — the
//! same `requests.csv` and the same per-epoch digests, also when epochs are begun, planned
//! apart and committed as the service runs them — and refuses inputs it could not honour.

mod common;

use ridepool_network::{NodeId, Seconds};
use ridepool_sim::engine::EpochLoop;
use ridepool_sim::{output, LiveError, RequestStatus, RunInputs};
use std::time::Instant;

#[test]
fn a_loop_fed_live_equals_the_batch_run() {
    let s = common::small_speedup();
    let (inputs, d, p) = common::prepare(&s);
    let batch = ridepool_sim::engine::run(
        inputs.run_inputs(),
        &d,
        &p,
        &Default::default(),
        &mut |_| {},
    );

    let all = inputs.run_inputs();
    let empty = RunInputs {
        requests: &[],
        fleet_start: &[],
        ..all
    };
    let mut lp = EpochLoop::new(empty, &d, &p);
    for &n in all.fleet_start {
        lp.add_vehicle(n, s.capacity).expect("vehicle");
    }
    let mut next = 0;
    let mut statuses_seen = 0;
    loop {
        while next < all.requests.len() && all.requests[next].time <= lp.now() {
            let r = &all.requests[next];
            let id = lp
                .submit(r.origin, r.destination, r.time, Some(r.source_id), r.seats)
                .expect("submit");
            assert_eq!(id, r.id);
            next += 1;
        }
        if next == all.requests.len() && lp.all_ended() {
            break;
        }
        // Every other epoch in three parts, as the service runs them: begin, the plan
        // computed without the loop, commit. In flight the loop refuses live inputs.
        if lp.epochs_run() % 2 == 1 {
            let begun = lp.begin_epoch().expect("begin");
            assert!(matches!(lp.begin_epoch(), Err(LiveError::EpochInFlight)));
            assert!(matches!(
                lp.submit(NodeId(0), NodeId(1), lp.now() + Seconds::new(1), None, 1),
                Err(LiveError::EpochInFlight)
            ));
            assert!(matches!(
                lp.relocate(ridepool_dispatch::VehicleId(0), NodeId(1)),
                Err(LiveError::EpochInFlight)
            ));
            let (plan, secs) =
                ridepool_sim::engine::dispatch_epoch(lp.dispatcher(), lp.times(), &begun);
            lp.commit_epoch(begun, plan, secs);
        } else {
            lp.step();
        }
        statuses_seen += (0..next)
            .filter(|&i| {
                matches!(
                    lp.request_status(ridepool_demand::RequestId(i as u32)),
                    Some(RequestStatus::Assigned(_) | RequestStatus::Onboard { .. })
                )
            })
            .count();
        assert!(!lp.overran());
    }
    assert!(
        statuses_seen > 0,
        "requests were assigned or on board between epochs"
    );
    let live = lp.finish(true, Instant::now());
    assert_eq!(
        live.summary.audit_violations, 0,
        "{:?}",
        live.audit_messages
    );
    assert!(
        live.summary.n_served > 0,
        "live {} of {}, batch {} of {}",
        live.summary.n_served,
        live.summary.n_requests,
        batch.summary.n_served,
        batch.summary.n_requests
    );
    assert_eq!(
        output::csv_bytes(&live.requests).expect("csv"),
        output::csv_bytes(&batch.requests).expect("csv"),
        "requests.csv"
    );
    let digests = |r: &ridepool_sim::SimResult| -> Vec<(String, String)> {
        r.epochs
            .iter()
            .map(|e| (e.trips_digest.clone(), e.assignment_digest.clone()))
            .collect()
    };
    assert_eq!(digests(&live), digests(&batch));
}

#[test]
fn live_inputs_that_cannot_be_honoured_are_refused() {
    let s = common::small_speedup();
    let (inputs, d, p) = common::prepare(&s);
    let empty = RunInputs {
        requests: &[],
        fleet_start: &[],
        ..inputs.run_inputs()
    };
    let mut lp = EpochLoop::new(empty, &d, &p);
    let far = NodeId(inputs.net.num_nodes() as u32);
    assert_eq!(lp.add_vehicle(far, 4), Err(LiveError::UnknownNode));
    let v = lp.add_vehicle(NodeId(0), 4).expect("vehicle");
    assert_eq!(v.0, 0);
    let t0 = lp.now();
    let a = lp
        .submit(NodeId(0), NodeId(5), t0 + Seconds::new(10), None, 1)
        .expect("first");
    assert_eq!(lp.request(a).expect("known").source_id, 1);
    assert!(matches!(
        lp.submit(NodeId(0), NodeId(5), t0 + Seconds::new(5), None, 1),
        Err(LiveError::OutOfOrder { .. })
    ));
    assert_eq!(
        lp.submit(far, NodeId(5), t0 + Seconds::new(20), None, 1),
        Err(LiveError::UnknownNode)
    );
    lp.step();
    lp.step();
    // The epoch at t0 + 30 s ran: a request at that time is too late for it.
    assert!(matches!(
        lp.submit(NodeId(0), NodeId(5), t0 + Seconds::new(30), None, 1),
        Err(LiveError::Late { .. })
    ));
    assert!(lp
        .submit(NodeId(0), NodeId(5), t0 + Seconds::new(61), None, 1)
        .is_ok());
    assert_eq!(lp.request_status(ridepool_demand::RequestId(7)), None);
}

#[test]
fn reported_positions_move_the_model_and_nobody_is_lost() {
    let s = common::small_speedup();
    let (inputs, d, p) = common::prepare(&s);
    let mut lp = EpochLoop::new(inputs.run_inputs(), &d, &p);
    let n = inputs.net.num_nodes() as u32;
    // Agreeing with the model changes nothing.
    let at = lp.vehicles()[0].pos;
    assert_eq!(lp.relocate(ridepool_dispatch::VehicleId(0), at), Ok(false));
    assert_eq!(
        lp.relocate(ridepool_dispatch::VehicleId(999), at),
        Err(LiveError::UnknownVehicle)
    );
    let mut moved_loaded = 0;
    let mut epoch = 0;
    while !lp.all_ended() && !lp.overran() {
        lp.step();
        epoch += 1;
        if epoch % 5 == 0 {
            // Every fifth epoch, two vehicles are reported elsewhere: one with passengers.
            let loaded = lp.vehicles().iter().position(|v| !v.onboard.is_empty());
            let idle = lp
                .vehicles()
                .iter()
                .position(|v| v.onboard.is_empty() && v.assigned.is_empty());
            for (i, v) in [loaded, idle].into_iter().flatten().enumerate() {
                let to = NodeId((v as u32 * 37 + epoch * 11 + i as u32) % n);
                if lp.relocate(ridepool_dispatch::VehicleId(v as u32), to) == Ok(true) {
                    assert_eq!(lp.vehicles()[v].pos, to);
                    assert!(lp.vehicles()[v].plan.is_empty());
                    moved_loaded += usize::from(i == 0 && loaded.is_some());
                }
            }
        }
    }
    assert!(
        lp.all_ended(),
        "every request ends although vehicles jumped"
    );
    assert!(moved_loaded > 3, "{moved_loaded}");
    let res = lp.finish(true, Instant::now());
    // Passengers on board when their vehicle jumped are still delivered.
    assert_eq!(
        res.summary.n_served + res.summary.n_rejected,
        res.summary.n_requests
    );
    // The auditor takes the jumps as facts: anything it flags is a late delivery of a
    // passenger whose vehicle was moved, never an impossible movement or a lost passenger.
    for (kind, count) in &res.summary.audit_by_kind {
        assert!(
            matches!(
                kind,
                ridepool_sim::audit::Violation::Wait | ridepool_sim::audit::Violation::Delay
            ),
            "{kind:?}: {count} ({:?})",
            res.audit_messages
        );
    }
}

#[test]
fn reported_pickups_and_dropoffs_are_followed_and_audited() {
    use ridepool_dispatch::VehicleId;
    use ridepool_sim::engine::RequestStatus as St;
    let s = common::small_speedup();
    let (inputs, d, p) = common::prepare(&s);
    let mut lp = EpochLoop::new(inputs.run_inputs(), &d, &p);
    let (mut picked, mut dropped) = (Vec::new(), 0);
    while !lp.all_ended() && !lp.overran() {
        lp.step();
        // Every epoch one vehicle reports an early pickup, another an early drop-off.
        let assigned = lp
            .vehicles()
            .iter()
            .find_map(|v| v.assigned.first().map(|&r| (v.id, r)));
        if let Some((v, r)) = assigned {
            assert_eq!(
                lp.report_stop(VehicleId(v.0 + 1), r, true),
                Err(LiveError::NotThisVehiclesStop)
            );
            assert_eq!(
                lp.report_stop(v, r, false),
                Err(LiveError::NotThisVehiclesStop)
            );
            assert_eq!(lp.report_stop(v, r, true), Ok(true));
            assert!(
                matches!(lp.request_status(r), Some(St::Onboard { vehicle, .. }) if vehicle == v)
            );
            assert_eq!(lp.vehicles()[v.idx()].pos, lp.request(r).expect("r").origin);
            // Reporting it again agrees with the model.
            assert_eq!(lp.report_stop(v, r, true), Ok(false));
            picked.push((v, r));
        }
        let onboard = lp
            .vehicles()
            .iter()
            .find_map(|v| v.onboard.first().map(|p| (v.id, p.request)));
        if let Some((v, r)) = onboard {
            assert_eq!(lp.report_stop(v, r, false), Ok(true));
            assert!(
                matches!(lp.request_status(r), Some(St::Served { vehicle, .. }) if vehicle == v)
            );
            assert_eq!(lp.report_stop(v, r, false), Ok(false));
            dropped += 1;
        }
    }
    assert!(
        picked.len() > 5 && dropped > 5,
        "{} {dropped}",
        picked.len()
    );
    let res = lp.finish(true, Instant::now());
    // Early stops keep every promise: the auditor finds nothing.
    assert_eq!(res.summary.audit_violations, 0, "{:?}", res.audit_messages);
    for (v, r) in picked {
        let rec = &res.requests[r.idx()];
        assert_eq!(rec.vehicle, Some(v.0), "picked up by the reporting vehicle");
        assert!(rec.dropoff_s.is_some(), "and delivered");
    }
}
