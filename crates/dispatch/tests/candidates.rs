//! The candidate scan (asked vehicle by vehicle through `tt_from_within`) equals asking every
//! (request, vehicle) pair with `tt` directly, on the table and on plain Dijkstra (which uses
//! the trait's default `tt_from_within`), with and without the per-request cap, and with
//! vehicles of no capacity left out. The feasibility cache's narrower scan
//! (`rv::candidates_among`: requests seen before asked only about their cached vehicles)
//! equals the full scan intersected with those vehicles.

mod common;
use common::{request, vehicle, Lcg};
use ridepool_dispatch::rv;
use ridepool_dispatch::{DispatchConfig, Snapshot, VehicleId};
use ridepool_network::oracle::{self, Backend};
use ridepool_network::{import, Seconds, Times, TravelTimeOracle};
use std::sync::Arc;

/// Per request, the vehicles with `v.time + tt(v, origin) ≤ pickup deadline`; with a cap,
/// the `cap` earliest (ties: lower id); ascending ids.
fn direct(o: &dyn TravelTimeOracle, snap: &Snapshot, cap: usize) -> Vec<Vec<VehicleId>> {
    snap.requests
        .iter()
        .map(|r| {
            let mut c: Vec<(Seconds, VehicleId)> = snap
                .vehicles
                .iter()
                .filter(|v| v.capacity > 0)
                .map(|v| (v.time + o.tt(v.node, r.origin), v.id))
                .filter(|&(arrive, _)| arrive <= r.pickup_deadline)
                .collect();
            c.sort_unstable();
            if cap > 0 {
                c.truncate(cap);
            }
            let mut ids: Vec<VehicleId> = c.into_iter().map(|(_, v)| v).collect();
            ids.sort_unstable();
            ids
        })
        .collect()
}

#[test]
fn candidates_equal_every_pair_asked_directly() {
    let (net, _) =
        import::load("grid:12x12,block=120,speed=6,seed=4", &Default::default()).expect("grid");
    let net = Arc::new(net);
    let mut nonempty = 0;
    let mut narrowed = 0;
    for backend in [Backend::Matrix, Backend::Dijkstra] {
        let o = oracle::build(net.clone(), backend);
        let mut rng = Lcg(5);
        for case in 0..40 {
            let now = Seconds::new(3600);
            let vehicles = (0..30)
                .map(|i| {
                    let mut v = vehicle(o.as_ref(), &mut rng, i, now, 4, 2);
                    if rng.below(8) == 0 {
                        v.capacity = 0;
                    }
                    v
                })
                .collect();
            let omega = [60, 120, 300][case % 3];
            let requests = (0..25)
                .map(|i| request(o.as_ref(), &mut rng, i, now, omega, 600))
                .collect();
            let snap = Snapshot {
                now,
                vehicles,
                requests,
                travel_time_version: 0,
            };
            for cap in [0, 1, 3] {
                let mut cfg = DispatchConfig::default();
                cfg.tuning.max_vehicles_per_request = cap;
                let got = rv::candidates(&snap, &Times::fixed(o.as_ref()), &cfg);
                let want = direct(o.as_ref(), &snap, cap);
                assert_eq!(got, want, "{backend:?}, case {case}, cap {cap}");
                nonempty += got.iter().filter(|c| !c.is_empty()).count();
            }
            // Every other request known, with a random third of the fleet (sorted) cached.
            let sets: Vec<Vec<VehicleId>> = (0..snap.requests.len())
                .map(|_| {
                    (0..snap.vehicles.len() as u32)
                        .filter(|_| rng.below(3) == 0)
                        .map(VehicleId)
                        .collect()
                })
                .collect();
            let known: Vec<Option<&[VehicleId]>> = sets
                .iter()
                .enumerate()
                .map(|(r, s)| (r % 2 == 0).then_some(s.as_slice()))
                .collect();
            let full = direct(o.as_ref(), &snap, 0);
            let got = rv::candidates_among(&snap, &Times::fixed(o.as_ref()), &known);
            for (r, (g, f)) in got.iter().zip(&full).enumerate() {
                let want: Vec<VehicleId> = match known[r] {
                    Some(set) => f.iter().copied().filter(|v| set.contains(v)).collect(),
                    None => f.clone(),
                };
                assert_eq!(*g, want, "{backend:?}, case {case}, request {r}");
                narrowed += usize::from(known[r].is_some() && g.len() < f.len());
            }
        }
    }
    assert!(nonempty > 1000, "only {nonempty} requests had candidates");
    assert!(
        narrowed > 100,
        "only {narrowed} known requests lost candidates"
    );
}
