//! Reduced-cost fixing and the fixing-based HiGHS path against brute force.
//!
//! * For random problems, random row prices and a random valid "known" selection, every
//!   optimal selection (found by enumeration) uses only columns that fixing keeps, and the
//!   bound is at most the optimum: the theorem in `assign::fixing`, for any prices.
//! * On problems built to have fractional LP relaxations (odd cycles of pair trips), the
//!   HiGHS solver (LP, support MIP, fixing, reduced MIP) returns the brute-force optimum,
//!   with and without a time limit, and the fractional path is exercised.
//! * Pricing (the LPs over a few columns, adding those of negative reduced cost) reaches the
//!   objective of the LP over all columns, with and without cuts, from any start, and the
//!   solver with it returns the brute-force optimum.

mod common;
use common::{valid_selections, Lcg};
use ridepool_dispatch::assign::cuts::{OddSet, RowIndex};
use ridepool_dispatch::assign::fixing::{fix, Prices};
use ridepool_dispatch::assign::highs_solver::{
    lp_relaxation, HighsSolver, HighsWith, Pricing,
    Resolve::{Dual, DualAtUpper, DualBounded},
    Steps,
};
use ridepool_dispatch::assign::Selection;
use ridepool_dispatch::assign::{greedy, AssignmentProblem, AssignmentSolver, Column, RowPrices};
use ridepool_dispatch::config::SolverConfig;

fn col(vehicle: usize, requests: &[u32], cost: f64) -> Column {
    Column {
        vehicle: vehicle as u32,
        trip: 0,
        requests: requests.to_vec(),
        cost,
    }
}

/// One to `most` distinct random requests of `n_requests`, sorted.
fn random_requests(rng: &mut Lcg, n_requests: usize, most: u64) -> Vec<u32> {
    let mut reqs: Vec<u32> = (0..1 + rng.below(most))
        .map(|_| rng.below(n_requests as u64) as u32)
        .collect();
    reqs.sort_unstable();
    reqs.dedup();
    reqs
}

/// Random small problem; some requests must be covered (no slack) where a column covers them.
fn random_problem(rng: &mut Lcg) -> AssignmentProblem {
    let (nv, nr) = (2 + rng.below(4) as usize, 2 + rng.below(5) as usize);
    let mut columns = Vec::new();
    for v in 0..nv {
        for _ in 0..1 + rng.below(3) {
            let reqs = random_requests(rng, nr, 3);
            columns.push(col(v, &reqs, rng.below(400) as f64 / 3.0));
        }
    }
    let slack = (0..nr)
        .map(|_| Some(20.0 + rng.below(300) as f64))
        .collect();
    problem(nv, nr, columns, slack)
}

fn problem(
    nv: usize,
    nr: usize,
    columns: Vec<Column>,
    slack: Vec<Option<f64>>,
) -> AssignmentProblem {
    AssignmentProblem {
        n_vehicles: nv,
        n_requests: nr,
        columns,
        slack,
        hint: None,
    }
}

#[test]
fn fixing_keeps_every_optimum_for_any_prices() {
    let mut rng = Lcg(2024);
    let mut dropped = 0usize;
    for case in 0..3000 {
        let p = random_problem(&mut rng);
        let all = valid_selections(&p);
        let opt = all.iter().map(|(_, o)| *o).fold(f64::INFINITY, f64::min);
        // The known selection: the optimum itself (strongest fixing) or a random valid one.
        let known = if case % 2 == 0 {
            opt
        } else {
            all[rng.below(all.len() as u64) as usize].1
        };
        // Prices: arbitrary in a third of the cases, otherwise near-dual ones (a random share
        // of each request's cheapest per-request cost, at most its slack), which make the
        // bound tight enough to fix columns.
        let y = if case % 3 == 0 {
            Prices {
                request: (0..p.n_requests)
                    .map(|_| rng.below(300) as f64 - 50.0)
                    .collect(),
                vehicle: (0..p.n_vehicles)
                    .map(|_| -(rng.below(100) as f64))
                    .collect(),
                cuts: Vec::new(),
            }
        } else {
            let mut cheapest: Vec<f64> = p.slack.iter().map(|s| s.unwrap_or(f64::MAX)).collect();
            for c in &p.columns {
                for &r in &c.requests {
                    let share = c.cost / c.requests.len() as f64;
                    cheapest[r as usize] = cheapest[r as usize].min(share);
                }
            }
            Prices {
                request: cheapest
                    .iter()
                    .map(|&m| m * (50 + rng.below(51)) as f64 / 100.0)
                    .collect(),
                vehicle: vec![0.0; p.n_vehicles],
                cuts: Vec::new(),
            }
        };
        // Half the cases also price up to three odd-set cuts over three or five random rows
        // (any price, either sign: the theorem holds for every price).
        let mut y = y;
        if case % 2 == 1 {
            let index = RowIndex::new(&p);
            let n_rows = (p.n_vehicles + p.n_requests) as u64;
            for _ in 0..1 + rng.below(3) {
                let size = if rng.below(2) == 0 { 3 } else { 5 };
                let mut rows: Vec<u32> = (0..size).map(|_| rng.below(n_rows) as u32).collect();
                rows.sort_unstable();
                rows.dedup();
                let price = rng.below(120) as f64 - 100.0;
                if let [a, b, c] = rows[..] {
                    y.cuts
                        .push((OddSet::triangle(&p, &index, [a, b, c]), price));
                } else if rows.len() == 5 {
                    y.cuts.push((OddSet::new(&p, &index, rows), price));
                }
            }
        }
        let kept = fix(&p, &y, known);
        assert!(kept.bound <= opt + 1e-9, "case {case}: bound above optimum");
        dropped += kept.columns.iter().filter(|k| !**k).count();
        for (sel, o) in &all {
            if *o > opt + 1e-9 {
                continue;
            }
            let mut covered = vec![false; p.n_requests];
            for &c in &sel.columns {
                assert!(
                    kept.columns[c],
                    "case {case}: optimal column {c} fixed to 0"
                );
                for &r in &p.columns[c].requests {
                    covered[r as usize] = true;
                }
            }
            for (r, &cov) in covered.iter().enumerate() {
                assert!(
                    cov || kept.slacks[r],
                    "case {case}: needed slack {r} dropped"
                );
            }
        }
    }
    // The check is not vacuous: fixing did remove columns.
    assert!(dropped > 1000, "only {dropped} columns fixed");
}

/// Odd cycles of requests (three or five), each consecutive pair served cheaply by its own
/// vehicle: the LP takes every pair trip at 1/2. Triangle cuts make a three-cycle's LP
/// integral; a five-cycle violates no triangle cut, so it still needs the MIP. Plus random
/// singles and noise.
fn odd_cycle_problem(rng: &mut Lcg) -> AssignmentProblem {
    let cycles: Vec<usize> = (0..1 + rng.below(2))
        .map(|_| if rng.below(3) == 0 { 5 } else { 3 })
        .collect();
    let in_cycles: usize = cycles.iter().sum();
    let nr = in_cycles + rng.below(3) as usize;
    let mut columns = Vec::new();
    let mut v = 0;
    let mut first = 0u32;
    for &len in &cycles {
        for k in 0..len as u32 {
            let pair = [first + k, first + (k + 1) % len as u32];
            let mut sorted = pair;
            sorted.sort_unstable();
            columns.push(col(v, &sorted, 10.0 + rng.below(20) as f64));
            columns.push(col(v, &[pair[0]], 60.0 + rng.below(60) as f64));
            v += 1;
        }
        first += len as u32;
    }
    let nv = v + 1 + rng.below(2) as usize;
    for _ in 0..rng.below(4) {
        let r = rng.below(nr as u64) as u32;
        columns.push(col(
            rng.below(nv as u64) as usize,
            &[r],
            30.0 + rng.below(90) as f64,
        ));
    }
    let slack = (0..nr)
        .map(|_| Some(100.0 + rng.below(100) as f64))
        .collect();
    problem(nv, nr, columns, slack)
}

/// The solver without cuts, with triangle cuts only and with odd-set cuts returns the
/// brute-force optimum, with and without a time limit, on problems whose LPs are fractional;
/// each path is exercised: the MIP stages without cuts, triangle cuts alone (an integral LP
/// after cuts), triangle cuts followed by the MIP stages (five-cycles), where fixing uses the
/// cuts' prices and both MIPs hold the cuts as rows (`Steps::mip_cuts`; a cut row one below
/// its right-hand side fails here), and the odd sets that make those five-cycles integral.
#[test]
fn highs_with_fixing_equals_brute_force_on_fractional_lps() {
    let mut rng = Lcg(77);
    let (mut fractional, mut cut_integral, mut cut_then_mip) = (0, 0, 0);
    let (mut odd_integral, mut odd_then_mip) = (0, 0);
    for case in 0..150 {
        let p = odd_cycle_problem(&mut rng);
        let opt = valid_selections(&p)
            .into_iter()
            .map(|(_, o)| o)
            .fold(f64::INFINITY, f64::min);
        let warm = greedy::solve(&p, &vec![false; p.columns.len()]);
        for time_limit_s in [0.0, 5.0] {
            let cfg = SolverConfig {
                time_limit_s,
                ..SolverConfig::default()
            };
            let before = HighsWith(Steps::BEFORE_CUTS)
                .solve(&p, &warm, &cfg)
                .expect("highs");
            let with_cuts = HighsWith(Steps::TRIANGLES_ONLY)
                .solve(&p, &warm, &cfg)
                .expect("highs");
            let with_odd = HighsSolver.solve(&p, &warm, &cfg).expect("highs");
            if !before.status.contains("integral LP") {
                fractional += 1;
                if with_cuts.status.contains("integral LP with") {
                    cut_integral += 1;
                } else if !with_cuts.status.contains("integral LP") {
                    cut_then_mip += 1;
                    if with_odd.status.contains("integral LP with") {
                        odd_integral += 1;
                    } else {
                        odd_then_mip += 1;
                    }
                }
            }
            for out in [&before, &with_cuts, &with_odd] {
                let got = p
                    .evaluate(&ridepool_dispatch::assign::Selection {
                        columns: out.columns.clone(),
                    })
                    .expect("valid selection");
                assert!(
                    (got - opt).abs() < 1e-6,
                    "case {case} ({}): highs {got} vs brute force {opt}",
                    out.status
                );
                assert!(out.gap.abs() < 1e-6, "case {case}: gap {}", out.gap);
            }
        }
    }
    assert!(
        fractional >= 100,
        "only {fractional} of 300 solves had a fractional LP"
    );
    assert!(
        cut_integral >= 50,
        "cuts made only {cut_integral} LPs integral"
    );
    assert!(
        cut_then_mip >= 20,
        "only {cut_then_mip} solves went on from the cuts to the MIP stages"
    );
    assert!(
        odd_integral >= 10,
        "odd sets made only {odd_integral} of the {cut_then_mip} LPs integral"
    );
    eprintln!(
        "fractional {fractional}, integral after triangle cuts {cut_integral}, \
         triangle cuts then MIP {cut_then_mip}: integral after odd sets {odd_integral}, \
         odd sets then MIP {odd_then_mip}"
    );
}

/// Every cut separated from a fractional point (triangles and longer odd sets, on random
/// problems and odd cycles, at random points of halves, thirds and noise) holds for every
/// valid selection (enumerated), and is violated by the point it was found from.
#[test]
fn separated_cuts_are_valid_and_violated() {
    use ridepool_dispatch::assign::cuts::{separate, separate_odd_sets};
    use std::collections::HashSet;
    let mut rng = Lcg(2024);
    let (mut triangles, mut odd_sets) = (0, 0);
    for case in 0..300 {
        let p = if case % 2 == 0 {
            random_problem(&mut rng)
        } else {
            odd_cycle_problem(&mut rng)
        };
        let index = RowIndex::new(&p);
        let x: Vec<f64> = (0..p.columns.len())
            .map(|_| match rng.below(6) {
                0 | 1 => 0.0,
                2 | 3 => 0.5,
                4 => 1.0 / 3.0,
                _ => rng.below(100) as f64 / 100.0,
            })
            .collect();
        let mut cuts = separate(&p, &index, &x, &HashSet::new(), 50);
        triangles += cuts.len();
        let odd = separate_odd_sets(&p, &index, &x, &HashSet::new(), 50);
        odd_sets += odd.len();
        cuts.extend(odd);
        let all = valid_selections(&p);
        for cut in &cuts {
            assert!(cut.violation(&x) > 0.0, "case {case}: {cut:?} not violated");
            for (sel, _) in &all {
                let mut y = vec![0.0; p.columns.len()];
                for &c in &sel.columns {
                    y[c] = 1.0;
                }
                assert!(
                    cut.violation(&y) <= 1e-12,
                    "case {case}: {sel:?} violates {cut:?}"
                );
            }
        }
    }
    assert!(
        triangles >= 50 && odd_sets >= 20,
        "{triangles} triangles, {odd_sets} odd sets"
    );
    eprintln!("{triangles} triangles, {odd_sets} odd sets checked");
}

#[test]
fn node_limit_is_a_deterministic_valid_budget() {
    let mut rng = Lcg(5);
    for _ in 0..30 {
        // Several odd-cycle blocks in one problem.
        let mut p = odd_cycle_problem(&mut rng);
        for _ in 0..4 {
            let q = odd_cycle_problem(&mut rng);
            let (nv, nr) = (p.n_vehicles as u32, p.n_requests as u32);
            p.columns.extend(q.columns.into_iter().map(|mut c| {
                c.vehicle += nv;
                c.requests.iter_mut().for_each(|r| *r += nr);
                c
            }));
            p.n_vehicles += q.n_vehicles;
            p.n_requests += q.n_requests;
            p.slack.extend(q.slack);
        }
        let warm = greedy::solve(&p, &vec![false; p.columns.len()]);
        let greedy_obj = p.evaluate(&warm).expect("greedy valid");
        let cfg = SolverConfig {
            node_limit: 1,
            ..SolverConfig::default()
        };
        let a = HighsSolver.solve(&p, &warm, &cfg).expect("highs");
        let b = HighsSolver.solve(&p, &warm, &cfg).expect("highs");
        assert_eq!(a, b, "same input, same node budget, same answer");
        let obj = p
            .evaluate(&ridepool_dispatch::assign::Selection {
                columns: a.columns.clone(),
            })
            .expect("valid selection");
        assert!(
            obj <= greedy_obj + 1e-9,
            "{obj} worse than greedy {greedy_obj}"
        );
    }
}

/// A problem with many columns per row (so that a pricing start leaves most out), some
/// requests that must be covered, and odd cycles of pair trips in a third of the cases (so
/// that cuts are added and columns are priced in after them).
fn dense_problem(rng: &mut Lcg) -> AssignmentProblem {
    if rng.below(3) == 0 {
        let mut p = odd_cycle_problem(rng);
        // More columns per row: extra singles and pairs over the cycle's requests.
        for _ in 0..4 + rng.below(6) {
            let v = rng.below(p.n_vehicles as u64) as usize;
            let reqs = random_requests(rng, p.n_requests, 2);
            p.columns.push(col(v, &reqs, 20.0 + rng.below(150) as f64));
        }
        return p;
    }
    let (nv, nr) = (3 + rng.below(2) as usize, 4 + rng.below(4) as usize);
    let mut columns = Vec::new();
    for v in 0..nv {
        for _ in 0..3 + rng.below(5) {
            let reqs = random_requests(rng, nr, 3);
            let cost = (reqs.len() as u64 * 40 + rng.below(200)) as f64;
            columns.push(col(v, &reqs, cost));
        }
    }
    let slack = (0..nr)
        .map(|_| (rng.below(4) != 0).then(|| 60.0 + rng.below(200) as f64))
        .collect();
    problem(nv, nr, columns, slack)
}

/// A hint for `p`: each row's price unknown with probability 1/3, else a random price
/// (vehicles at most 0, requests either sign), far from any dual.
fn random_hint(rng: &mut Lcg, p: &AssignmentProblem) -> RowPrices {
    let mut price = |lo: i64, hi: i64| {
        (rng.below(3) != 0).then(|| (lo + rng.below((hi - lo) as u64) as i64) as f64)
    };
    RowPrices {
        vehicle: (0..p.n_vehicles).map(|_| price(-300, 0)).collect(),
        request: (0..p.n_requests).map(|_| price(-200, 400)).collect(),
    }
}

/// Pricing from 0, 1 and 3 columns per row, re-solved in each way of `Resolve`, chosen with
/// no hint, a random one and the problem's own LP duals (and from no warm start, so that a
/// must-cover request can make the first restricted LP infeasible)
/// gives the objective of the LP over all columns, with and without cuts, and the whole
/// solver with it the brute-force optimum.
/// Not vacuous: most cases leave columns out of the last LP, and most price columns in.
#[test]
fn pricing_reaches_the_full_lp_and_the_brute_force_optimum() {
    let mut rng = Lcg(4242);
    let cfg = SolverConfig::default();
    let (mut solved, mut left_out, mut with_cuts) = (0, 0, 0);
    let (mut empty_starts, mut priced_in, mut full_solves, mut runs) = (0, 0, 0, 0);
    for case in 0..300 {
        let p = dense_problem(&mut rng);
        let opt = valid_selections(&p)
            .into_iter()
            .map(|(_, o)| o)
            .fold(f64::INFINITY, f64::min);
        if !opt.is_finite() {
            continue; // a must-cover request no selection can serve
        }
        solved += 1;
        let greedy_warm = greedy::solve(&p, &vec![false; p.columns.len()]);
        let no_warm = Selection {
            columns: Vec::new(),
        };
        // The LP over all columns, without and with cuts; the first is the plain LP.
        let steps_tried = [Steps::BEFORE_CUTS, Steps::CURRENT];
        let fulls = steps_tried.map(|steps| {
            let unpriced = Steps {
                pricing: None,
                ..steps
            };
            lp_relaxation(&p, &no_warm, &cfg, unpriced).expect("full LP")
        });
        let plain = fulls[0].objective;
        // The start chosen without a hint, by a random one (some rows unpriced, as rows new
        // since the last epoch are), and by the problem's own LP duals (what the next epoch
        // gets).
        let own = HighsWith(Steps::CURRENT)
            .solve(&p, &greedy_warm, &cfg)
            .ok()
            .and_then(|out| out.prices);
        if let Some(y) = &own {
            assert_eq!(
                (y.vehicle.len(), y.request.len()),
                (p.n_vehicles, p.n_requests)
            );
            assert!(y.request.iter().all(|y| y.is_some_and(f64::is_finite)));
        }
        let hints = [None, Some(random_hint(&mut rng, &p)), own];
        for (steps, full) in steps_tried.into_iter().zip(&fulls) {
            for hint in &hints {
                let p = AssignmentProblem {
                    hint: hint.clone(),
                    ..p.clone()
                };
                assert_eq!(full.model_columns, p.columns.len());
                let starts = [Dual, DualBounded, DualAtUpper]
                    .into_iter()
                    .flat_map(|resolve| [0, 1, 3].map(|start_per_row| (start_per_row, resolve)));
                for (start_per_row, resolve) in starts {
                    for warm in [&greedy_warm, &no_warm] {
                        let priced = Steps {
                            pricing: Some(Pricing {
                                start_per_row,
                                hint: true,
                                resolve,
                            }),
                            ..steps
                        };
                        runs += 1;
                        let lp = lp_relaxation(&p, warm, &cfg, priced).expect("priced LP");
                        if steps.cut_rounds == 0 {
                            // Without cuts both solve the same LP.
                            assert!(
                                (lp.objective - full.objective).abs() < 1e-6,
                                "case {case}, start {start_per_row}: priced LP {} vs full {}",
                                lp.objective,
                                full.objective
                            );
                        } else {
                            // With cuts, each may stop at another round (other fractional
                            // points give other cuts); both lie between the LP and the optimum.
                            assert!(lp.objective <= opt + 1e-6, "case {case}: LP above optimum");
                            assert!(
                                lp.objective >= plain - 1e-6,
                                "case {case}: LP with cuts {} below the LP {plain}",
                                lp.objective
                            );
                            with_cuts += usize::from(lp.cuts > 0);
                        }
                        left_out += usize::from(lp.model_columns < p.columns.len());
                        if start_per_row == 0 {
                            // The start held the warm start's columns alone.
                            empty_starts += 1;
                            priced_in += usize::from(lp.model_columns > warm.columns.len());
                        }
                        if p.evaluate(warm).is_none() {
                            // The solver needs a valid warm start (the dispatcher always has
                            // one); without it, only its LP is checked.
                            continue;
                        }
                        full_solves += 1;
                        let out = HighsWith(priced).solve(&p, warm, &cfg).expect("highs");
                        let got = p
                            .evaluate(&Selection {
                                columns: out.columns.clone(),
                            })
                            .expect("valid selection");
                        assert!(
                        (got - opt).abs() < 1e-6,
                        "case {case}, start {start_per_row} ({}): highs {got} vs brute force {opt}",
                        out.status
                    );
                    }
                }
            }
        }
    }
    assert!(solved >= 200, "only {solved} of 300 cases were feasible");
    assert!(
        left_out * 2 >= runs,
        "only {left_out} of {runs} LPs left columns out"
    );
    assert!(
        priced_in * 2 >= empty_starts,
        "only {priced_in} of {empty_starts} LPs from a warm start alone priced columns in"
    );
    assert!(
        full_solves * 2 >= runs,
        "only {full_solves} of {runs} full solves"
    );
    assert!(with_cuts >= 30, "only {with_cuts} priced LPs added cuts");
    eprintln!("{solved} cases, {runs} priced runs: {left_out} left columns out, {priced_in} of {empty_starts} from a warm start alone priced columns in, {with_cuts} added cuts, {full_solves} full solves");
}
