//! Runs a scenario with the solver as it was (stock HiGHS settings, multi-vehicle components
//! merged) as the reference and the current solver as
//! the candidate on every epoch's problem (`ridepool_dispatch::assign::compare`), then prints
//! both solvers' total time and every epoch whose objectives differ.
//! `cargo run --release -p ridepool-sim --example compare_solvers -- SCENARIO.toml [HH:MM-HH:MM]`
#![allow(missing_docs)]

use ridepool_dispatch::assign::compare::Compare;
use ridepool_dispatch::assign::decompose::Decomposing;
use ridepool_dispatch::assign::highs_solver::{
    HighsSolver, HighsStockSolver, HighsWith, Pricing, Resolve, Steps,
};
use ridepool_dispatch::assign::AssignmentSolver;
use ridepool_dispatch::Dispatcher;
use ridepool_sim::{load, Scenario};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let mut s =
        Scenario::from_file(args.get(1).map(std::path::Path::new).ok_or_else(|| {
            anyhow::anyhow!("usage: compare_solvers SCENARIO.toml [HH:MM-HH:MM]")
        })?)?;
    if let Some(w) = args.get(2) {
        s.window = w.clone();
    }
    let inputs = load::load(&s)?;
    let cfg = s.dispatch_config()?;
    // COMPARE_CUT_ROUNDS=a,b: the current solver with at most a rounds of cuts as the
    // reference and b as the candidate, instead of the stock reference. COMPARE_ODD_SETS=1:
    // the current solver with triangle cuts only as the reference, the current one as the
    // candidate.
    // COMPARE_PRICING=k: the current solver without pricing (every LP over all columns) as
    // the reference, the current one with pricing from k columns per row as the candidate.
    // COMPARE_RESOLVE=a,b (each of dual, bounded, upper: `Resolve::Dual`, `DualBounded`,
    // `DualAtUpper`): the current solver re-solving after pricing the way a as the reference
    // and b as the candidate; COMPARE_RESOLVE=1 is dual against the current solver.
    // COMPARE_HINT=a,b (each of on, off; 1 is off,on): the current solver with its pricing
    // start chosen with (on) or without (off) the previous epoch's duals, a as the reference
    // and b as the candidate. COMPARE_SHARED_RUNS=1: the current solver with every round of
    // cuts in a HiGHS run of its own (`Steps::SEPARATE_RUNS`) as the reference, the current
    // one as the candidate. COMPARE_MIP_CUTS=1: the current solver with its MIP stages built
    // without the LP's cuts (`Steps::MIP_WITHOUT_CUTS`) as the reference, the current one as
    // the candidate.
    let odd_sets = std::env::var("COMPARE_ODD_SETS").is_ok();
    let current = current_pricing();
    let pricing_pair = if let Ok(v) = std::env::var("COMPARE_HINT") {
        let (a, b) = pair("COMPARE_HINT", &v, (false, true), hint_named)?;
        Some((
            Pricing { hint: a, ..current },
            Pricing { hint: b, ..current },
        ))
    } else if let Ok(v) = std::env::var("COMPARE_RESOLVE") {
        let one = (Resolve::Dual, current.resolve);
        let (a, b) = pair("COMPARE_RESOLVE", &v, one, resolve_named)?;
        Some((
            Pricing {
                resolve: a,
                ..current
            },
            Pricing {
                resolve: b,
                ..current
            },
        ))
    } else {
        None
    };
    let pricing = match std::env::var("COMPARE_PRICING") {
        Ok(k) => Some(Pricing {
            start_per_row: k.parse()?,
            ..current
        }),
        Err(_) => None,
    };
    let shared_runs = std::env::var("COMPARE_SHARED_RUNS").is_ok();
    let mip_cuts = std::env::var("COMPARE_MIP_CUTS").is_ok();
    let (reference, candidate): (Arc<dyn AssignmentSolver>, Arc<dyn AssignmentSolver>) = match (
        pricing_pair,
        pricing,
        odd_sets,
        std::env::var("COMPARE_CUT_ROUNDS"),
    ) {
        _ if mip_cuts => (
            Arc::new(Decomposing::new(HighsWith(Steps::MIP_WITHOUT_CUTS))),
            Arc::new(Decomposing::new(HighsSolver)),
        ),
        _ if shared_runs => (
            Arc::new(Decomposing::new(HighsWith(Steps::SEPARATE_RUNS))),
            Arc::new(Decomposing::new(HighsSolver)),
        ),
        (Some((a, b)), ..) => (priced_with(a), priced_with(b)),
        (None, Some(pricing), _, _) => (
            Arc::new(Decomposing::new(HighsWith(Steps::UNPRICED))),
            priced_with(pricing),
        ),
        (None, None, true, _) => (
            Arc::new(Decomposing::new(HighsWith(Steps::TRIANGLES_ONLY))),
            Arc::new(Decomposing::new(HighsSolver)),
        ),
        (None, None, false, Ok(v)) => {
            let (a, b) = v
                .split_once(',')
                .ok_or_else(|| anyhow::anyhow!("COMPARE_CUT_ROUNDS=a,b"))?;
            let with = |x: &str| -> anyhow::Result<Arc<dyn AssignmentSolver>> {
                Ok(Arc::new(Decomposing::new(HighsWith(Steps {
                    cut_rounds: x.parse()?,
                    ..Steps::CURRENT
                }))))
            };
            (with(a)?, with(b)?)
        }
        (None, None, false, Err(_)) => (
            Arc::new(Decomposing::merged(HighsStockSolver)),
            Arc::new(Decomposing::new(HighsSolver)),
        ),
    };
    let compare = Arc::new(Compare::new(reference, candidate));
    let d = Dispatcher::with_solver(cfg, inputs.history.as_ref(), Box::new(compare.clone()))?;
    let res = ridepool_sim::simulate_with(&s, &inputs, &d, &AtomicBool::new(false), &mut |_| {})?;
    let recs = compare.records();
    if let Ok(path) = std::env::var("COMPARE_CSV") {
        let mut out = String::from("problem,columns,reference_s,candidate_s,reference_objective,candidate_objective,reference_status,candidate_status\n");
        for (i, r) in recs.iter().enumerate() {
            out.push_str(&format!(
                "{i},{},{},{},{},{},\"{}\",\"{}\"\n",
                r.columns,
                r.reference_s,
                r.candidate_s,
                r.reference_objective.unwrap_or(f64::NAN),
                r.candidate_objective.unwrap_or(f64::NAN),
                r.reference_status,
                r.candidate_status
            ));
        }
        std::fs::write(&path, out)?;
    }
    let (mut tr, mut tc, mut same, mut limited, mut differ) = (0.0, 0.0, 0, 0, 0);
    for (i, r) in recs.iter().enumerate() {
        tr += r.reference_s;
        tc += r.candidate_s;
        let equal = match (r.reference_objective, r.candidate_objective) {
            (Some(a), Some(b)) => (a - b).abs() <= 1e-6,
            _ => false,
        };
        if equal {
            same += 1;
        } else if r.limited() {
            limited += 1;
            println!(
                "problem {i} (limited): {:?} vs {:?} | {} | {}",
                r.reference_objective,
                r.candidate_objective,
                r.reference_status,
                r.candidate_status
            );
        } else {
            differ += 1;
            println!(
                "problem {i} DIFFERS: {:?} vs {:?} | {} | {}",
                r.reference_objective,
                r.candidate_objective,
                r.reference_status,
                r.candidate_status
            );
        }
    }
    println!(
        "{} problems ({} epochs, audit violations {}): reference {tr:.2} s, candidate {tc:.2} s \
         (ratio {:.3}); same objective {same}, differ under a limit {limited}, differ without \
         one {differ}",
        recs.len(),
        res.epochs.len(),
        res.summary.audit_violations,
        tc / tr.max(1e-12)
    );
    Ok(())
}

/// The pricing [`Steps::CURRENT`] uses.
fn current_pricing() -> Pricing {
    Steps::CURRENT
        .pricing
        .expect("the current solver prices its columns")
}

/// The current solver with `pricing`.
fn priced_with(pricing: Pricing) -> Arc<dyn AssignmentSolver> {
    Arc::new(Decomposing::new(HighsWith(Steps {
        pricing: Some(pricing),
        ..Steps::CURRENT
    })))
}

/// The value `value` of the variable `var` as the reference's and the candidate's setting:
/// `a,b` (each read by `named`), or `1` for `one`.
fn pair<T>(
    var: &str,
    value: &str,
    one: (T, T),
    named: fn(&str) -> anyhow::Result<T>,
) -> anyhow::Result<(T, T)> {
    if value == "1" {
        return Ok(one);
    }
    let (a, b) = value
        .split_once(',')
        .ok_or_else(|| anyhow::anyhow!("{var}=a,b or 1"))?;
    Ok((named(a)?, named(b)?))
}

/// `dual`, `bounded` or `upper` as a [`Resolve`].
fn resolve_named(name: &str) -> anyhow::Result<Resolve> {
    match name {
        "dual" => Ok(Resolve::Dual),
        "bounded" => Ok(Resolve::DualBounded),
        "upper" => Ok(Resolve::DualAtUpper),
        other => {
            anyhow::bail!("COMPARE_RESOLVE: unknown re-solve {other:?} (dual, bounded, upper)")
        }
    }
}

/// `on` or `off` as whether the pricing start uses the hint.
fn hint_named(name: &str) -> anyhow::Result<bool> {
    match name {
        "on" => Ok(true),
        "off" => Ok(false),
        other => anyhow::bail!("COMPARE_HINT: {other:?} is neither on nor off"),
    }
}
