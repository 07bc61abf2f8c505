//! The decomposed assignment solver against HiGHS on the whole problem, and against brute
//! force on small random problems: same optimal objective.

mod common;
use common::Lcg;
use ridepool_dispatch::assign::decompose::Decomposing;
use ridepool_dispatch::assign::highs_solver::HighsSolver;
use ridepool_dispatch::assign::{
    greedy, AssignmentProblem, AssignmentSolver, Column, RowPrices, Selection, SolverError,
    SolverOutput,
};
use ridepool_dispatch::config::SolverConfig;

fn random_problem(rng: &mut Lcg, nv: usize, nr: usize, cols_per_v: usize) -> AssignmentProblem {
    let mut columns = Vec::new();
    for v in 0..nv {
        // Requests near this vehicle: a window of ids, so components stay local.
        let base = (v * nr / nv.max(1)) as u64;
        for t in 0..cols_per_v {
            let k = 1 + rng.below(3) as usize;
            let mut reqs: Vec<u32> = (0..k)
                .map(|_| ((base + rng.below(6)) % nr as u64) as u32)
                .collect();
            reqs.sort_unstable();
            reqs.dedup();
            columns.push(Column {
                vehicle: v as u32,
                trip: t as u32,
                requests: reqs,
                cost: rng.below(2000) as f64 / 7.0,
            });
        }
    }
    let slack = (0..nr).map(|_| Some(10_000.0)).collect();
    AssignmentProblem {
        n_vehicles: nv,
        n_requests: nr,
        columns,
        slack,
        hint: None,
    }
}

fn brute(p: &AssignmentProblem) -> f64 {
    common::valid_selections(p)
        .into_iter()
        .map(|(_, o)| o)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn decomposed_equals_whole_and_brute_force() {
    let cfg = SolverConfig::default();
    let mut rng = Lcg(99);
    for case in 0..200 {
        let (nv, nr) = if case < 100 { (4, 6) } else { (40, 60) };
        let p = random_problem(&mut rng, nv, nr, 3);
        let warm = greedy::solve(&p, &vec![false; p.columns.len()]);
        let whole = HighsSolver.solve(&p, &warm, &cfg).expect("highs");
        let dec = Decomposing::new(HighsSolver)
            .solve(&p, &warm, &cfg)
            .expect("decomposed");
        let ow = p
            .evaluate(&Selection {
                columns: whole.columns,
            })
            .expect("valid");
        let od = p
            .evaluate(&Selection {
                columns: dec.columns,
            })
            .expect("valid");
        assert!(
            (ow - od).abs() < 1e-6,
            "case {case}: whole {ow} vs decomposed {od}"
        );
        if case < 100 {
            let b = brute(&p);
            assert!(
                (ow - b).abs() < 1e-6,
                "case {case}: highs {ow} vs brute force {b}"
            );
        }
    }
}

/// Components solved apart (in parallel) and merged into one problem give the same objective,
/// and the answer apart does not depend on the number of threads.
#[test]
fn components_apart_equal_merged_on_any_thread_count() {
    let cfg = SolverConfig::default();
    let mut rng = Lcg(7);
    let mut multi = 0;
    for case in 0..60 {
        // Two requests per vehicle's window: neighbours share requests now and then, so
        // there are several multi-vehicle components.
        let p = random_problem(&mut rng, 60, 200, 3);
        let warm = greedy::solve(&p, &vec![false; p.columns.len()]);
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(|| Decomposing::new(HighsSolver).solve(&p, &warm, &cfg))
                .expect("apart")
        };
        let (one, two) = (on(1), on(2));
        assert_eq!(one, two, "case {case}: 1 vs 2 threads");
        let merged = Decomposing::merged(HighsSolver)
            .solve(&p, &warm, &cfg)
            .expect("merged");
        let obj = |columns: Vec<usize>| p.evaluate(&Selection { columns }).expect("valid");
        let (a, m) = (obj(one.columns), obj(merged.columns));
        assert!((a - m).abs() < 1e-6, "case {case}: apart {a} vs merged {m}");
        let parts: usize = one
            .status
            .split_once(" components by the solver")
            .and_then(|(head, _)| head.rsplit(['(', '[', ' ']).next()?.parse().ok())
            .unwrap_or(1);
        if parts >= 2 {
            multi += 1;
        }
    }
    assert!(
        multi >= 30,
        "only {multi} cases had several multi-vehicle components"
    );
}

/// Solves with HiGHS and returns its problem's hint as its prices, so that what comes back
/// shows where each part's hint came from.
struct Echo;

impl AssignmentSolver for Echo {
    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        let hint = p.hint.clone().expect("every part gets a hint");
        assert_eq!(
            (hint.vehicle.len(), hint.request.len()),
            (p.n_vehicles, p.n_requests)
        );
        Ok(SolverOutput {
            prices: Some(hint),
            ..HighsSolver.solve(p, warm, cfg)?
        })
    }
    fn name(&self) -> &'static str {
        "echo"
    }
}

/// The hint reaches each multi-vehicle component with its rows renumbered, and the
/// component's prices come back to the same rows of the whole problem; rows of the
/// single-vehicle components (enumerated, no LP) come back unknown.
#[test]
fn hints_go_to_their_parts_and_prices_come_back_to_their_rows() {
    let cfg = SolverConfig::default();
    let mut rng = Lcg(7);
    let mut multi_rows = 0;
    for _ in 0..30 {
        let mut p = random_problem(&mut rng, 40, 60, 2);
        // Distinct prices per row, a fifth unknown.
        let price = |rng: &mut Lcg, x: f64| (rng.below(5) != 0).then_some(x);
        p.hint = Some(RowPrices {
            vehicle: (0..p.n_vehicles)
                .map(|v| price(&mut rng, -1.0 - v as f64))
                .collect(),
            request: (0..p.n_requests)
                .map(|r| price(&mut rng, 0.5 + 10.0 * r as f64))
                .collect(),
        });
        // Components by brute union of rows that share a column (vehicles then requests).
        let nv = p.n_vehicles;
        let mut comp: Vec<usize> = (0..nv + p.n_requests).collect();
        loop {
            let mut changed = false;
            for c in &p.columns {
                let rows = std::iter::once(c.vehicle as usize)
                    .chain(c.requests.iter().map(|&r| nv + r as usize));
                let least = rows.clone().map(|x| comp[x]).min().expect("a vehicle row");
                for x in rows {
                    changed |= comp[x] != least;
                    comp[x] = least;
                }
            }
            if !changed {
                break;
            }
        }
        let vehicles_with_columns: std::collections::BTreeSet<usize> =
            p.columns.iter().map(|c| c.vehicle as usize).collect();
        let in_multi = |x: usize| {
            vehicles_with_columns
                .iter()
                .filter(|&&v| comp[v] == comp[x])
                .count()
                >= 2
        };
        let warm = greedy::solve(&p, &vec![false; p.columns.len()]);
        let out = Decomposing::new(Echo)
            .solve(&p, &warm, &cfg)
            .expect("decomposed");
        let back = out.prices.expect("prices");
        let hint = p.hint.as_ref().expect("hint");
        for v in 0..nv {
            let want = if in_multi(v) { hint.vehicle[v] } else { None };
            assert_eq!(back.vehicle[v], want, "vehicle {v}");
            multi_rows += usize::from(want.is_some());
        }
        for r in 0..p.n_requests {
            let want = if in_multi(nv + r) {
                hint.request[r]
            } else {
                None
            };
            assert_eq!(back.request[r], want, "request {r}");
            multi_rows += usize::from(want.is_some());
        }
    }
    assert!(multi_rows > 1000, "only {multi_rows} priced rows came back");
}
