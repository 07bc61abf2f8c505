//! The assignment ILP in HiGHS (the only module that links the solver).
//!
//! Four steps:
//! 1. The LP relaxation over every column (dual simplex, no presolve). Set-partitioning LPs of
//!    this kind are often integral, and an integral LP optimum is an ILP optimum. If it is
//!    fractional, rounds of triangle cuts ([`super::cuts`]: valid inequalities every selection
//!    satisfies) or, in a round where no triangle is violated, longer odd-set cuts, each
//!    re-solved from the previous basis, until it is integral (then it is an ILP optimum too)
//!    or no cut is violated ([`Steps::cut_rounds`]). The cuts' prices then take part in the
//!    fixing of step 3, whose bound they strengthen.
//!    Every one of these LPs is solved by pricing ([`Steps::pricing`]): over a few columns
//!    first (the warm start's and the cheapest few per row), then adding every column whose
//!    reduced cost under the LP's duals is negative, until none is: the duals are then
//!    feasible for the LP over every column, so its optimum is that LP's optimum, and fixing
//!    with them stays exact.
//! 2. If it is fractional, an incumbent: the best of the caller's warm start, a greedy guided
//!    by the LP values, and a small MIP over the LP's support plus the columns of least
//!    reduced cost (as many as there are rows). The LP is nearly integral, so this MIP is
//!    quick and usually finds the optimum.
//! 3. Reduced-cost fixing against that incumbent with the LP's duals ([`super::fixing`]):
//!    exact, every optimal selection survives. If all survivors were in the small MIP and it
//!    was solved to optimality, its answer is optimal and we stop.
//! 4. Otherwise the MIP over the survivors; HiGHS's answer is used only if it is valid and no
//!    worse than the incumbent.
//!
//! Both MIPs hold the LP's cuts as rows ([`Steps::mip_cuts`]): they are valid for every
//! selection, so no optimum moves, and HiGHS's root starts from the bound they raised.
//!
//! Both MIPs start from an incumbent we hold, so they run without HiGHS's presolve and primal
//! heuristics and with the incumbent's objective as a cutoff ([`MipStages::LEAN`]): HiGHS
//! then only has to beat or refute it. [`HighsStockSolver`] runs the same steps with HiGHS's
//! defaults, as the reference.
//!
//! Each MIP runs under `solver.time_limit_s` and `solver.node_limit` if set (the LP never
//! does); when one stops it, the incumbent is kept if HiGHS has nothing better. On a
//! paper-scale epoch (64k columns) the full-model MIP took 4.8 s and this path 0.3 s, with the
//! same optimum.
//!
//! Why the cuts: at the full day's evening peak most of the ILP's time went to the MIP over
//! the survivors of fixing, and in most of those problems the LP bound lay 4,000–23,000 s
//! below the optimum (half a penalty `c_ko` or more: odd cycles of pair trips at ½), so
//! fixing kept 40–80k columns and HiGHS spent 0.5–1 s at their root, or hit its 1 s limit.
//! Paired in one process over 17:30–18:30 of the full-day scenario (`compare_solvers` with
//! `COMPARE_CUT_ROUNDS=0,8`, 129 problems): 82.12 s without the cuts, 37.18 s with them
//! (0.45). The 1 s limit stopped the solver without cuts in 12 problems and the one with
//! them in 1; the objectives were equal wherever no limit bound, and in the 11 problems where
//! they differed the solver with cuts had the lower one.
//!
//! The odd sets (a later session), paired the same way (`COMPARE_ODD_SETS=1`, triangle cuts
//! only against triangles and odd sets, same window, 129 problems): 34.48 s against 27.23 s
//! (0.79). With odd sets, 116 of the 129 problems ended with every component's LP integral
//! (67 with triangles alone) and 8 needed a MIP (54); in the one problem the 1 s limit
//! stopped with triangles alone, the odd sets made the LP integral, 7,092 s better.
//!
//! Pricing (a later session): an LP over every column costs HiGHS about one dual simplex
//! iteration per row over all of them, and most columns never enter the basis. Paired the
//! same way (`COMPARE_PRICING=3`, the solver without pricing against it, 17:30-18:30, 129
//! problems): 24.45 s against 18.26 s (0.75); starting from 1 or 8 columns per row instead
//! of 3 gave 0.75 and 0.74. On the 121 problems whose components' LPs all ended integral
//! 19.29 s against 13.26 s (0.69); the MIP stages, which pricing does not touch, are the
//! rest. Objectives equal in all 128 problems where no limit bound. The priced columns of a
//! round go to HiGHS in one call (`highs_batch.rs`); one call per column had cost 1.14 G
//! of the 37.91 G instructions of 17:00–17:10 of the full day (callgrind), and the ILP's
//! instructions fell 12.02 → 10.96 G with the batch, `requests.csv` byte-identical. The
//! priced columns enter with the bound `x ≤ 1`, which the rows imply, so that the dual simplex
//! can flip them instead of a long phase 1 ([`Resolve`]): 0.91 of the ILP's time paired as
//! above; they start at that bound, so that it starts in phase 2: 0.96–0.97 of that again.
//!
//! The start is chosen by the previous epoch's duals where the problem has them
//! ([`AssignmentProblem::hint`], [`guessed_prices`]): most vehicles and requests are the
//! same from one epoch to the next, and their duals move little. With every request guessed
//! at its penalty, the first LP's duals priced in about as many columns again as the start
//! held (8k more in the 18:00 component), each round a HiGHS run of 5–25 ms. Paired
//! (`COMPARE_HINT=1`, 17:30–18:30, 129 problems, four runs): 0.700–0.722 of the ILP's time,
//! and with the two in the other order (`on,off`) 1/1.404; objectives equal in all 129.
//!
//! Up to 32 rounds of cuts (8 before, a later session). In the paper grid's worst epoch
//! (proactive, 2,000 vehicles of 10 seats, Ω 300, 09:17:30: 491,863 columns) the LP after 8
//! rounds (44 cuts) was still 3,943 s below the optimum, fixing kept 490k columns and the MIP
//! over them took about a minute; the LP became integral after 13 rounds (63 cuts, 2.5 s of
//! LP), and the whole ILP took 6.7 s instead of 69 s (`solve_snapshot` on its dumped
//! snapshot). Paired (`COMPARE_CUT_ROUNDS=8,32`): that cell over 06:00–09:30, 429 problems,
//! 86.53 s against 18.20 s, and 0.993 without that epoch; the full day's 17:30–18:30, 129
//! problems, 9.12 s against 9.11 s (no epoch there needs more than 8). Objectives equal in
//! every problem of both.

use super::cuts;
use super::fixing::{self, Prices};
use super::highs_batch::{ColumnBatch, Start};
use super::{AssignmentProblem, AssignmentSolver, RowPrices, Selection, SolverError, SolverOutput};
use crate::config::SolverConfig;
use highs::{ColProblem, HighsModelStatus, Sense};
use std::collections::HashSet;

/// HiGHS MIP solver: the four steps above, its MIP stages without HiGHS's presolve and
/// primal heuristics (see [`MipStages`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct HighsSolver;

/// The four steps with any [`Steps`]: how the variants are compared with each other.
#[derive(Clone, Copy, Debug)]
pub struct HighsWith(pub Steps);

/// The same four steps with HiGHS's default MIP settings (presolve and primal heuristics on):
/// the solver before the full-day work, kept as the reference that exactness tests and
/// benchmarks compare [`HighsSolver`] with.
#[derive(Clone, Copy, Debug, Default)]
pub struct HighsStockSolver;

/// How the MIP stages run.
///
/// Both stages start from an incumbent we already hold (the best of the warm start and the
/// LP-guided greedy; for the second stage, the first stage's answer), and the LP is nearly
/// integral, so HiGHS's own search for solutions and its presolve mostly cost time. Measured
/// on the full-day run's 18:00 snapshot (pool 916, 47,915 columns, one component of 47,683;
/// `solve_snapshot`, two runs each): the whole ILP took 0.54-0.58 s with HiGHS's defaults,
/// 0.40-0.46 s with heuristics off, 0.79-0.81 s with presolve off alone, and 0.30-0.33 s with
/// both off (the root LP and its clique cuts close the gap; one node). That snapshot needs no
/// branching; where HiGHS must branch, the cutoff stands in for the incumbent its heuristics
/// no longer find: on the evening peak from a cold start (`compare_solvers`, 18:00-18:30, the
/// same 69 problems solved by both in one process) the stock solver took 59.4 s and these
/// settings with the cutoff 47.1 s (0.79), without it 0.91 (another session), with equal
/// objectives wherever no limit stopped either. The stock settings are [`HighsStockSolver`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MipStages {
    /// HiGHS's MIP presolve.
    pub presolve: bool,
    /// HiGHS's primal heuristics (feasibility jump, and the heuristic effort).
    pub heuristics: bool,
    /// Tell HiGHS our incumbent's objective (`objective_bound`, less half a millisecond), so
    /// that it prunes every branch that cannot beat it; "infeasible" then proves the
    /// incumbent optimal. Only when every cost is a whole number of milliseconds (as route
    /// costs are; a penalty `c_ko_s` with finer digits turns it off), so that any better
    /// selection is better by at least a millisecond and no tolerance can hide it.
    pub cutoff: bool,
}

/// The knobs of the four steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steps {
    /// How the MIP stages run.
    pub mip: MipStages,
    /// At most this many rounds of triangle cuts ([`super::cuts`]) on a fractional LP.
    pub cut_rounds: usize,
    /// Whether a round that finds no violated triangle looks for longer odd sets
    /// ([`super::cuts::separate_odd_sets`]).
    pub odd_sets: bool,
    /// Whether the LPs are solved by pricing: over a few columns first, adding those of
    /// negative reduced cost until there are none ([`LpModel::solve`]).
    pub pricing: Option<Pricing>,
    /// Whether a round of cuts goes into the same HiGHS run as the columns priced in at the
    /// LP point it is separated from ([`solve_lp`]), instead of waiting until that LP is
    /// priced out and then taking a run of its own.
    ///
    /// Why: each HiGHS run pays a fixed cost of its own besides the simplex iterations
    /// (assessing the model, random vectors, a fresh factorization, duals, the KKT check):
    /// about 5 ms at the evening peak's 3,400 rows and 9,000 columns. Over 17:30–18:30 of the
    /// full day (a temporary print of every run), 490 of the 787 runs of LPs over 2,500 rows
    /// took 30 iterations or fewer, 2.5 s of their 6.4 s, and the runs after a round of cuts
    /// and the pricing runs after those were 431 and 281 runs, 2.5 s and 1.7 s. Paired in one
    /// process (`COMPARE_SHARED_RUNS=1 compare_solvers`, 129 problems each, the same
    /// objective in all): 0.952 and 0.958 of the ILP's time over 17:30–18:30 (two runs) and
    /// 0.963 over 08:00–09:00.
    pub shared_runs: bool,
    /// Whether the cuts of the last LP ([`Steps::cut_rounds`]) are rows of both MIP stages.
    ///
    /// Why: they are valid for every selection, so they change no MIP's optimum, and a MIP
    /// built without them starts from the LP bound without cuts, the one they were added
    /// to raise. In the full day's slowest ILP (19:20, 57,922 columns, `solve_snapshot`
    /// on its dumped snapshot, three runs each) the LP with 53 cuts lay 2,223 s below the
    /// optimum, fixing kept 50,467 columns, and the MIP over them only had to prove the
    /// support MIP's answer: 1.00–1.29 s without the cut rows, 0.65–0.76 s with them (the
    /// support MIP 0.10–0.12 s against 0.05–0.06 s).
    pub mip_cuts: bool,
}

/// How the pricing LP starts: from the warm start's columns and, for every vehicle and every
/// request, the `start_per_row` columns of least reduced cost under guessed prices
/// ([`initial_columns`]). Any start gives the same LP optimum; a good one needs few columns
/// priced in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pricing {
    /// Columns per row in the start (0: the warm start's columns and the slacks alone).
    pub start_per_row: usize,
    /// Whether the start is chosen by the problem's [`AssignmentProblem::hint`] (the
    /// previous epoch's duals) where it has one ([`guessed_prices`]). Paired over
    /// 17:30–18:30 of the full day (`compare_solvers` with `COMPARE_HINT=1`, 129 problems):
    /// 0.700–0.722 of the ILP's time without it (four runs), the same objectives. With it,
    /// 1 column per row gave 0.874, 2 gave 0.690 and 5 gave 0.751 (one run each), and
    /// guessing the new requests at their penalty instead of by their columns 0.956.
    pub hint: bool,
    /// How an LP is solved again after columns were priced in.
    pub resolve: Resolve,
}

/// How an LP is solved again after columns were priced in. The basis it has stays primal
/// feasible but is dual infeasible in every new column (their reduced costs are negative),
/// and HiGHS's dual simplex cannot start from a dual infeasible basis without help.
///
/// Measured paired in one process over 17:30–18:30 of the full-day scenario
/// (`compare_solvers` with `COMPARE_RESOLVE=1`, 129 problems, three runs): [`Resolve::Dual`]
/// 26.12 / 27.03 / 24.83 s, [`Resolve::DualBounded`] 23.81 / 24.21 / 22.31 s (0.91 / 0.90 /
/// 0.90; median problem 0.91), objectives equal in every problem no limit stopped. Under
/// callgrind over 17:00–17:10 (the same 130 component problems for both): 11.14 G against
/// 10.67 G instructions (0.96). Letting HiGHS choose the primal simplex for these re-solves
/// (`simplex_strategy` 0) was slower, 1.09 in the same pairing. [`Resolve::DualAtUpper`]
/// goes further (below) and is what [`Steps::CURRENT`] uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resolve {
    /// Priced columns enter unbounded above; the dual simplex then runs its phase 1, which
    /// over 17:00–17:10 of the full day (callgrind) took 30 M instructions per re-solve
    /// against 13 M for a phase 2.
    Dual,
    /// Priced columns enter with the bound `x ≤ 1`, implied by the rows anyway (each column
    /// has a row with right-hand side 1), so the LP's optimum is the same, and the dual
    /// simplex can flip a column of negative reduced cost to that bound. A column may then
    /// end at its bound with a negative reduced cost; pricing never looks at columns in the
    /// model, and fixing's bound `L + N` counts such a cost once ([`super::fixing`]), which
    /// is what the bound `x ≤ 1` allows. HiGHS still starts such a re-solve in its phase 1
    /// (a column at 0 with a negative reduced cost counts as dual infeasible there), a
    /// short one: over 17:00–17:10 (callgrind) phase 1 ran in 79 of 225 HiGHS runs, 815 M
    /// of the ILP's 12.18 G instructions.
    DualBounded,
    /// As [`Resolve::DualBounded`], and each priced column starts nonbasic at that bound
    /// ([`Start::Upper`]) rather than at 0, where its negative reduced cost
    /// is dual feasible, so the re-solve starts in the dual simplex's phase 2. Paired
    /// against [`Resolve::DualBounded`] (`COMPARE_RESOLVE=bounded,upper`, 17:30–18:30, 129
    /// problems, three runs): 0.972 / 0.961 / 0.974 of its time, and 0.95 with the two in
    /// the other order (`upper,bounded`: 1.052); the same objective in every problem but one
    /// a time limit stopped. Under callgrind over 17:00–17:10 no phase 1 is left (none in
    /// 220 HiGHS runs).
    DualAtUpper,
}

impl Resolve {
    /// The upper bound a priced column enters with.
    fn upper_bound(self) -> f64 {
        match self {
            Resolve::Dual => f64::INFINITY,
            Resolve::DualBounded | Resolve::DualAtUpper => 1.0,
        }
    }

    /// Where a priced column starts, nonbasic.
    fn start(self) -> Start {
        match self {
            Resolve::Dual | Resolve::DualBounded => Start::Lower,
            Resolve::DualAtUpper => Start::Upper,
        }
    }
}

impl Steps {
    /// What [`HighsSolver`] uses.
    pub const CURRENT: Steps = Steps {
        mip: MipStages::LEAN,
        cut_rounds: 32,
        odd_sets: true,
        pricing: Some(Pricing {
            start_per_row: 3,
            hint: true,
            resolve: Resolve::DualAtUpper,
        }),
        shared_runs: true,
        mip_cuts: true,
    };
    /// [`Steps::CURRENT`] with the MIP stages built without the LP's cuts: the solver
    /// before [`Steps::mip_cuts`].
    pub const MIP_WITHOUT_CUTS: Steps = Steps {
        mip_cuts: false,
        ..Steps::CURRENT
    };
    /// [`Steps::CURRENT`] with every round of cuts in a run of its own, after the LP is
    /// priced out: the solver before [`Steps::shared_runs`].
    pub const SEPARATE_RUNS: Steps = Steps {
        shared_runs: false,
        ..Steps::CURRENT
    };
    /// [`Steps::CURRENT`] without pricing: the solver before it (every LP over all columns).
    pub const UNPRICED: Steps = Steps {
        pricing: None,
        ..Steps::CURRENT
    };
    /// [`Steps::CURRENT`] with triangle cuts only: the solver before the longer odd sets.
    pub const TRIANGLES_ONLY: Steps = Steps {
        odd_sets: false,
        ..Steps::CURRENT
    };
    /// [`Steps::CURRENT`] without the cuts: the solver before them.
    pub const BEFORE_CUTS: Steps = Steps {
        cut_rounds: 0,
        ..Steps::CURRENT
    };
    /// What [`HighsStockSolver`] uses.
    pub const STOCK: Steps = Steps {
        mip: MipStages::STOCK,
        cut_rounds: 0,
        odd_sets: false,
        pricing: None,
        shared_runs: false,
        mip_cuts: false,
    };
}

impl MipStages {
    /// What [`HighsSolver`] uses.
    pub const LEAN: MipStages = MipStages {
        presolve: false,
        heuristics: false,
        cutoff: true,
    };
    /// HiGHS's defaults ([`HighsStockSolver`]).
    pub const STOCK: MipStages = MipStages {
        presolve: true,
        heuristics: true,
        cutoff: false,
    };
}

/// Objectives within this many seconds are equal: costs are whole milliseconds, summed in
/// floating point in different orders by HiGHS and by [`AssignmentProblem::evaluate`].
const SAME_OBJECTIVE_S: f64 = 1e-6;

/// What a MIP stage returned.
enum MipAnswer {
    /// A solution (better than the cutoff, when one was set).
    Found(SolverOutput),
    /// HiGHS proved that nothing beats the cutoff: the incumbent is optimal on this subset.
    NoneBetter,
    /// HiGHS stopped (at a limit) without a solution.
    Stopped,
}

/// Whether every cost of `p` is a whole number of milliseconds.
fn whole_milliseconds(p: &AssignmentProblem) -> bool {
    let whole = |x: f64| (x * 1000.0 - (x * 1000.0).round()).abs() < 1e-6;
    p.columns.iter().all(|c| whole(c.cost)) && p.slack.iter().flatten().all(|&s| whole(s))
}

/// The columns one HiGHS model holds: indices into `p.columns`, and the requests whose slack
/// column is present.
struct Subset {
    columns: Vec<usize>,
    slacks: Vec<usize>,
}

impl Subset {
    /// Every column of `p`, and every slack it has.
    fn all(p: &AssignmentProblem) -> Self {
        Subset {
            columns: (0..p.columns.len()).collect(),
            slacks: (0..p.n_requests)
                .filter(|&r| p.slack[r].is_some())
                .collect(),
        }
    }
}

/// The LP relaxation's answer.
struct Lp {
    /// Per column of the problem.
    values: Vec<f64>,
    prices: Prices,
    objective: f64,
    integral: bool,
    /// Number of vehicle rows.
    vehicle_rows: usize,
    /// How many of the problem's columns the model held (all of the subset's without
    /// pricing).
    model_columns: usize,
}

/// The LP relaxation (cuts included) as the four steps with some [`Steps`] solve it: what
/// the exactness tests compare across [`Steps`].
#[derive(Clone, Debug, PartialEq)]
pub struct LpRelaxation {
    /// Its optimum.
    pub objective: f64,
    /// Whether its optimum (the one HiGHS returned) is integral.
    pub integral: bool,
    /// The cuts added.
    pub cuts: usize,
    /// How many of the problem's columns the last LP held (fewer than all with pricing).
    pub model_columns: usize,
}

/// Step 1 alone: the LP relaxation of `p` over all its columns, with `steps`' cuts and
/// pricing.
pub fn lp_relaxation(
    p: &AssignmentProblem,
    warm: &Selection,
    cfg: &SolverConfig,
    steps: Steps,
) -> Result<LpRelaxation, SolverError> {
    let (lp, _) = solve_lp(p, &Subset::all(p), warm, cfg, steps)?;
    Ok(LpRelaxation {
        objective: lp.objective,
        integral: lp.integral,
        cuts: lp.prices.cuts.len(),
        model_columns: lp.model_columns,
    })
}

/// At most this many cuts are added in one round.
const MAX_CUTS_PER_ROUND: usize = 200;

impl AssignmentSolver for HighsSolver {
    fn name(&self) -> &'static str {
        "highs"
    }

    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        solve(p, warm, cfg, Steps::CURRENT)
    }
}

impl AssignmentSolver for HighsWith {
    fn name(&self) -> &'static str {
        "highs-with"
    }

    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        solve(p, warm, cfg, self.0)
    }
}

impl AssignmentSolver for HighsStockSolver {
    fn name(&self) -> &'static str {
        "highs-stock"
    }

    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        solve(p, warm, cfg, Steps::STOCK)
    }
}

/// The four steps.
fn solve(
    p: &AssignmentProblem,
    warm: &Selection,
    cfg: &SolverConfig,
    steps: Steps,
) -> Result<SolverOutput, SolverError> {
    let stages = steps.mip;
    let all = Subset::all(p);
    let (lp, first_duals) = solve_lp(p, &all, warm, cfg, steps)?;
    if lp.integral {
        let status = match lp.prices.cuts.len() {
            0 => "Optimal (integral LP)".to_string(),
            n => format!("Optimal (integral LP with {n} cuts)"),
        };
        return Ok(SolverOutput {
            columns: (0..p.columns.len())
                .filter(|&c| lp.values[c] > 0.5)
                .collect(),
            status,
            gap: 0.0,
            prices: Some(first_duals),
        });
    }
    // The LP's cuts, as rows of both MIPs ([`Steps::mip_cuts`]).
    let mip_cuts: Vec<&cuts::OddSet> = if steps.mip_cuts {
        lp.prices.cuts.iter().map(|(t, _)| t).collect()
    } else {
        Vec::new()
    };
    // Incumbent: the best of the warm start, the LP-guided greedy and the MIP restricted
    // to the LP's support (plus both greedy selections, so it is feasible). The LP is
    // usually nearly integral, so that small MIP is quick and close to the optimum, which
    // makes the reduced-cost fixing below strong.
    let guided = super::greedy::lp_guided(p, &lp.values);
    let mut best: Option<(Selection, f64)> = None;
    for sel in [guided, warm.clone()] {
        if let Some(o) = p.evaluate(&sel) {
            if best.as_ref().is_none_or(|(_, b)| o < *b) {
                best = Some((sel, o));
            }
        }
    }
    let Some((mut incumbent, mut upper)) = best else {
        return Err(SolverError("no valid incumbent".into()));
    };
    let mut in_support: Vec<bool> = lp.values.iter().map(|&x| x > 1e-9).collect();
    // Measured on a paper-scale epoch: the LP support alone (838 columns) gave an
    // incumbent 0.3 % above the optimum and left 28k columns after fixing (MIP 0.6 s);
    // adding as many cheapest-reduced-cost columns as there are rows found the optimum
    // and left 2.8k (whole ILP 0.3 s, against 4.8 s for HiGHS on the full model).
    let d = fixing::reduced_costs(p, &lp.prices);
    let mut order: Vec<usize> = (0..p.columns.len()).collect();
    let extra = (p.n_requests + lp.vehicle_rows).min(order.len());
    if extra > 0 && extra < order.len() {
        order.select_nth_unstable_by(extra, |&a, &b| d[a].total_cmp(&d[b]).then(a.cmp(&b)));
    }
    for &c in &order[..extra] {
        in_support[c] = true;
    }
    for &c in incumbent.columns.iter().chain(&warm.columns) {
        in_support[c] = true;
    }
    let support = Subset {
        columns: (0..p.columns.len()).filter(|&c| in_support[c]).collect(),
        slacks: all.slacks.clone(),
    };
    // A heuristic step: a failure here only means a weaker incumbent.
    let mut support_optimal = false;
    let cutoffs = stages.cutoff && whole_milliseconds(p);
    let cutoff = |upper: f64| cutoffs.then_some(upper - 0.0005);
    match solve_mip(p, &support, cfg, stages, cutoff(upper), &mip_cuts) {
        Ok(MipAnswer::Found(out)) => {
            let sel = Selection {
                columns: out.columns,
            };
            if let Some(o) = p.evaluate(&sel) {
                if o <= upper + SAME_OBJECTIVE_S {
                    support_optimal = out.status == "Optimal";
                    (incumbent, upper) = (sel, o);
                }
            }
        }
        // The incumbent's columns are in the support, so it is the support's optimum.
        Ok(MipAnswer::NoneBetter) => support_optimal = true,
        Ok(MipAnswer::Stopped) | Err(_) => {}
    }
    let kept = fixing::fix_with(p, &lp.prices, &d, upper);
    // Every selection at least as good as the incumbent uses kept columns only; if those
    // all were in the support MIP, its optimum is the optimum.
    if support_optimal && (0..p.columns.len()).all(|c| !kept.columns[c] || in_support[c]) {
        return Ok(SolverOutput {
            columns: incumbent.columns,
            status: format!(
                "Optimal (MIP on the LP support, {} of {} columns, proven by fixing)",
                support.columns.len() + support.slacks.len(),
                all.columns.len() + all.slacks.len()
            ),
            gap: 0.0,
            prices: Some(first_duals),
        });
    }
    let sub = Subset {
        columns: (0..p.columns.len()).filter(|&c| kept.columns[c]).collect(),
        slacks: (0..p.n_requests).filter(|&r| kept.slacks[r]).collect(),
    };
    let note = format!(
        "MIP on {} of {} columns",
        sub.columns.len() + sub.slacks.len(),
        all.columns.len() + all.slacks.len()
    );
    // HiGHS's answer if it is valid and no worse than the incumbent, else the incumbent.
    // The incumbent's columns survive the fixing, so "none better" on `sub` proves it.
    let answer = solve_mip(p, &sub, cfg, stages, cutoff(upper), &mip_cuts)?;
    let (columns, status, obj, gap) = match answer {
        MipAnswer::NoneBetter => (
            incumbent.columns,
            format!("Optimal ({note}; none better than the incumbent)"),
            upper,
            0.0,
        ),
        MipAnswer::Found(out) => match p.evaluate(&Selection {
            columns: out.columns.clone(),
        }) {
            Some(o) if o <= upper + SAME_OBJECTIVE_S => {
                (out.columns, format!("{} ({note})", out.status), o, out.gap)
            }
            Some(_) => (
                incumbent.columns,
                format!("{} ({note}; incumbent kept)", out.status),
                upper,
                f64::INFINITY,
            ),
            None => (
                incumbent.columns,
                format!(
                    "{} ({note}; no valid solution from HiGHS; incumbent kept)",
                    out.status
                ),
                upper,
                f64::INFINITY,
            ),
        },
        // No solution from HiGHS (e.g. a time limit hit first): keep ours.
        MipAnswer::Stopped => (
            incumbent.columns,
            format!("MIP stopped without a solution ({note}; incumbent kept)"),
            upper,
            f64::INFINITY,
        ),
    };
    // A limit may stop HiGHS before it has a bound: report the gap to the LP bound.
    let gap = if gap.is_finite() {
        gap
    } else if obj.abs() > 1e-9 {
        ((obj - lp.objective.max(kept.bound)) / obj.abs()).max(0.0)
    } else {
        0.0
    };
    Ok(SolverOutput {
        columns,
        status,
        gap,
        prices: Some(first_duals),
    })
}

/// The rows of a HiGHS model: one per vehicle with columns in the subset (these come first),
/// then one per request.
struct Rows {
    /// Per vehicle: the index of its row among the vehicle rows, if it has one.
    vehicle: Vec<Option<usize>>,
    /// The vehicle rows.
    vehicle_rows: Vec<highs::Row>,
    /// Per request: its row.
    request: Vec<highs::Row>,
}

impl Rows {
    /// The rows column `c` of `p` has a 1 in.
    fn of<'a>(
        &'a self,
        p: &'a AssignmentProblem,
        c: usize,
    ) -> impl Iterator<Item = (highs::Row, f64)> + 'a {
        let col = &p.columns[c];
        let vehicle = self.vehicle[col.vehicle as usize].map(|i| (self.vehicle_rows[i], 1.0));
        vehicle.into_iter().chain(
            col.requests
                .iter()
                .map(|&r| (self.request[r as usize], 1.0)),
        )
    }

    /// [`Rows::of`] as HiGHS row indices: the vehicle rows come first, in order, then the
    /// request rows ([`highs_model`] adds them so).
    fn indices_of<'a>(
        &'a self,
        p: &'a AssignmentProblem,
        c: usize,
    ) -> impl Iterator<Item = (usize, f64)> + 'a {
        let col = &p.columns[c];
        let n_vrows = self.vehicle_rows.len();
        let vehicle = self.vehicle[col.vehicle as usize].map(|i| (i, 1.0));
        vehicle.into_iter().chain(
            col.requests
                .iter()
                .map(move |&r| (n_vrows + r as usize, 1.0)),
        )
    }
}

/// The HiGHS model with the rows of `sub` (see [`Rows`]), the columns `columns` (a part of
/// `sub.columns`) and then the slacks of `sub`, with its options set.
fn highs_model(
    p: &AssignmentProblem,
    sub: &Subset,
    columns: &[usize],
    cfg: &SolverConfig,
    integer: Option<MipStages>,
    cut_rows: &[&cuts::OddSet],
) -> Result<(highs::Model, Rows), SolverError> {
    let mut pb = ColProblem::default();
    let mut vehicle = vec![None; p.n_vehicles];
    let mut vehicle_rows = Vec::new();
    for &c in &sub.columns {
        let v = p.columns[c].vehicle as usize;
        if vehicle[v].is_none() {
            vehicle[v] = Some(vehicle_rows.len());
            vehicle_rows.push(pb.add_row(..=1.0));
        }
    }
    let request: Vec<_> = (0..p.n_requests).map(|_| pb.add_row(1.0..=1.0)).collect();
    let rows = Rows {
        vehicle,
        vehicle_rows,
        request,
    };
    // Each cut's row, and per column its coefficients in them.
    let mut in_cuts: Vec<Vec<(highs::Row, f64)>> = Vec::new();
    if !cut_rows.is_empty() {
        in_cuts.resize(p.columns.len(), Vec::new());
        for t in cut_rows {
            let row = pb.add_row(..=f64::from(t.rhs()));
            for (&j, &a) in t.columns().iter().zip(t.coefficients()) {
                in_cuts[j as usize].push((row, f64::from(a)));
            }
        }
    }
    // Upper bounds x ≤ 1 are implied by the rows (every column has a row with right-hand side
    // 1), so the LP leaves them out of its first columns: every reduced cost is ≥ 0 at the
    // first LP's optimum. Priced columns may get them ([`Resolve`]).
    let upper = if integer.is_some() {
        1.0
    } else {
        f64::INFINITY
    };
    for &c in columns {
        pb.add_column_with_integrality(
            p.columns[c].cost,
            0.0..=upper,
            rows.of(p, c)
                .chain(in_cuts.get(c).into_iter().flatten().copied()),
            integer.is_some(),
        );
    }
    for &r in &sub.slacks {
        let cost = p.slack[r].unwrap_or(0.0);
        pb.add_column_with_integrality(
            cost,
            0.0..=upper,
            [(rows.request[r], 1.0)],
            integer.is_some(),
        );
    }
    let mut m = pb
        .try_optimise(Sense::Minimise)
        .map_err(|e| SolverError(format!("{e:?}")))?;
    options(&mut m, cfg, integer)?;
    Ok((m, rows))
}

/// Sets one HiGHS option; an error names it.
fn set_option<V: highs::HighsOptionValue>(
    model: &mut highs::Model,
    key: &str,
    value: V,
) -> Result<(), SolverError> {
    model
        .try_set_option(key, value)
        .map_err(|e| SolverError(format!("option {key}: {e:?}")))
}

/// The options of the LP (`integer` = `None`) or of a MIP stage.
fn options(
    model: &mut highs::Model,
    cfg: &SolverConfig,
    integer: Option<MipStages>,
) -> Result<(), SolverError> {
    model.make_quiet();
    if let Some(stages) = integer {
        if cfg.time_limit_s > 0.0 {
            set_option(model, "time_limit", cfg.time_limit_s)?;
        }
        if cfg.node_limit > 0 {
            let nodes = i32::try_from(cfg.node_limit).unwrap_or(i32::MAX);
            set_option(model, "mip_max_nodes", nodes)?;
        }
        if !stages.heuristics {
            set_option(model, "mip_heuristic_effort", 0.0)?;
            set_option(model, "mip_heuristic_run_feasibility_jump", false)?;
        }
    }
    set_option(model, "mip_rel_gap", cfg.mip_gap)?;
    // Measured on a paper-scale epoch (64k columns): the dual simplex without presolve
    // solves the LP 3× faster than with it (0.10 s vs 0.29 s).
    if integer.is_none_or(|stages| !stages.presolve) {
        set_option(model, "presolve", "off")?;
    }
    set_option(model, "threads", cfg.threads as i32)
}

/// The LP relaxation of `sub` (no time limit), with its duals as row prices; if it is
/// fractional, up to `cut_rounds` rounds of triangle cuts ([`super::cuts`]), each re-solved by
/// HiGHS from the previous basis, until the LP is integral or no cut is violated (with
/// [`Steps::shared_runs`], a round in the same re-solve as the columns priced in). With
/// [`Steps::pricing`], every one of these LPs is solved by pricing ([`LpModel::solve`]),
/// starting from the columns [`initial_columns`] picks with the help of `warm`. Also the
/// duals of the first LP, before any cut (what [`SolverOutput::prices`] returns).
fn solve_lp(
    p: &AssignmentProblem,
    sub: &Subset,
    warm: &Selection,
    cfg: &SolverConfig,
    steps: Steps,
) -> Result<(Lp, RowPrices), SolverError> {
    let start = if let Some(pricing) = steps.pricing {
        let hint = p.hint.as_ref().filter(|_| pricing.hint);
        initial_columns(p, sub, warm, pricing.start_per_row, hint)
    } else {
        sub.columns.clone()
    };
    let (model, rows) = highs_model(p, sub, &start, cfg, None, &[])?;
    let mut lp_model = LpModel::new(p, sub, &start, rows, steps);
    let (solved, lp) = lp_model.solve(p, sub, model, &mut |_| Vec::new())?;
    let first_duals = lp_model.row_prices(&lp.prices);
    if lp.integral || steps.cut_rounds == 0 {
        return Ok((lp, first_duals));
    }
    let index = cuts::RowIndex::new(p);
    let mut known = HashSet::new();
    let mut rounds_left = steps.cut_rounds;
    // A round's cuts are separated from each fractional LP point, priced out over all of
    // `sub` or not: a cut is valid for every integer point, so where it comes from changes
    // nothing but how useful it is, and the columns priced in and the cuts of the next round
    // go into one re-solve instead of two.
    let mut cutter = |lp: &Lp| {
        if lp.integral || rounds_left == 0 {
            return Vec::new();
        }
        let mut new = cuts::separate(p, &index, &lp.values, &known, MAX_CUTS_PER_ROUND);
        if new.is_empty() && steps.odd_sets {
            new = cuts::separate_odd_sets(p, &index, &lp.values, &known, MAX_CUTS_PER_ROUND);
        }
        // No violated cut at this point: the rounds end here, as before.
        rounds_left = if new.is_empty() { 0 } else { rounds_left - 1 };
        known.extend(new.iter().map(|t| t.rows().to_vec()));
        new
    };
    let new = cutter(&lp);
    if new.is_empty() {
        return Ok((lp, first_duals));
    }
    let mut model = highs::Model::from(solved);
    for t in new {
        lp_model.add_cut(&mut model, t)?;
    }
    let (_, lp) = lp_model.solve(p, sub, model, &mut cutter)?;
    Ok((lp, first_duals))
}

/// Pricing adds the columns whose reduced cost is below minus this (seconds). HiGHS's own
/// dual feasibility tolerance is 1e-7; a column it then leaves at 0 is harmless (it is in the
/// model, so it is not priced again, and fixing absorbs any negative reduced cost).
const PRICING_TOLERANCE: f64 = 1e-7;

/// What a column of the LP model is.
#[derive(Clone, Copy, Debug)]
enum ModelColumn {
    /// A column of the problem.
    Trip(usize),
    /// The slack column of a request.
    Slack,
}

/// The LP model's layout, kept while columns and cut rows are added to it.
struct LpModel {
    rows: Rows,
    /// What each model column is, in model order.
    columns: Vec<ModelColumn>,
    /// A handle per model column (the highs crate numbers handles in the order columns are
    /// added).
    handles: Vec<highs::Col>,
    /// Mints the handles of columns added in batches: its own columns mirror the model's, so
    /// its next handle is the next model column's.
    numbering: highs::RowProblem,
    /// Per problem column: its model column, if it is in the model.
    position: Vec<Option<usize>>,
    /// The cuts and their rows, in the order added.
    cuts: Vec<(cuts::OddSet, highs::Row)>,
    /// How columns of `sub` outside the model are priced in ([`LpModel::solve`]), if they are.
    pricing: Option<Pricing>,
    /// [`Steps::shared_runs`].
    shared_runs: bool,
}

impl LpModel {
    /// The layout of [`highs_model`]'s model with columns `start` and the slacks of `sub`.
    fn new(p: &AssignmentProblem, sub: &Subset, start: &[usize], rows: Rows, steps: Steps) -> Self {
        let columns: Vec<ModelColumn> = start
            .iter()
            .map(|&c| ModelColumn::Trip(c))
            .chain(sub.slacks.iter().map(|_| ModelColumn::Slack))
            .collect();
        let mut numbering = highs::RowProblem::default();
        let handles = columns
            .iter()
            .map(|_| numbering.add_column(0.0, 0.0..=1.0))
            .collect();
        let mut position = vec![None; p.columns.len()];
        for (k, &c) in start.iter().enumerate() {
            position[c] = Some(k);
        }
        LpModel {
            rows,
            columns,
            handles,
            numbering,
            position,
            cuts: Vec::new(),
            pricing: steps.pricing,
            shared_runs: steps.shared_runs,
        }
    }

    /// Adds the row of cut `t` over the model's columns.
    fn add_cut(&mut self, model: &mut highs::Model, t: cuts::OddSet) -> Result<(), SolverError> {
        let row = t
            .columns()
            .iter()
            .zip(t.coefficients())
            .filter_map(|(&j, &a)| {
                self.position[j as usize].map(|k| (self.handles[k], f64::from(a)))
            });
        let handle = model
            .try_add_row(..=f64::from(t.rhs()), row)
            .map_err(|e| SolverError(format!("adding a cut: {e:?}")))?;
        self.cuts.push((t, handle));
        Ok(())
    }

    /// Adds problem columns `priced`, with their coefficients in the cut rows, in one batch
    /// (`highs_batch.rs`).
    fn add_columns(
        &mut self,
        model: &mut highs::Model,
        p: &AssignmentProblem,
        priced: &[usize],
    ) -> Result<(), SolverError> {
        let first_cut = self.rows.vehicle_rows.len() + p.n_requests;
        let mut batch = ColumnBatch::default();
        let resolve = self.pricing.map_or(Resolve::Dual, |k| k.resolve);
        let upper = resolve.upper_bound();
        for &c in priced {
            let in_cuts = self.cuts.iter().enumerate().filter_map(|(k, (t, _))| {
                let a = t.coefficient(c as u32);
                (a > 0).then_some((first_cut + k, f64::from(a)))
            });
            batch.push(
                p.columns[c].cost,
                0.0,
                upper,
                self.rows.indices_of(p, c).chain(in_cuts),
            )?;
            self.position[c] = Some(self.columns.len());
            self.columns.push(ModelColumn::Trip(c));
            self.handles.push(self.numbering.add_column(0.0, 0.0..=1.0));
        }
        batch.add_to(model, resolve.start())
    }

    /// Solves `model` (this layout, with its cut rows).
    ///
    /// With pricing: then prices every column of `sub` outside the model with the LP's duals
    /// (reduced cost [`fixing::reduced_costs`], cuts included), adds those below
    /// `-PRICING_TOLERANCE` and solves again from the basis it has, until none is left. The
    /// last duals then are feasible for the LP over all of `sub`, so its optimum is that LP's
    /// optimum (the objective is the same; where the optimum is not unique the point may be
    /// another one). A restricted LP that is infeasible (a must-cover request whose columns
    /// all wait outside) or has no column at all gets every remaining column at once.
    ///
    /// After an optimal run `cutter` may give cut rows to add: with [`Steps::shared_runs`]
    /// after every one (added after the priced columns, so that a cut's row covers them too,
    /// and solved in the same re-solve), else only after a run that priced nothing in. It
    /// ends when a run has neither a column priced in nor a cut, so the answer is priced
    /// out over `sub` whatever the cuts.
    fn solve(
        &mut self,
        p: &AssignmentProblem,
        sub: &Subset,
        mut model: highs::Model,
        cutter: &mut dyn FnMut(&Lp) -> Vec<cuts::OddSet>,
    ) -> Result<(highs::SolvedModel, Lp), SolverError> {
        loop {
            let solved = model
                .try_solve()
                .map_err(|e| SolverError(format!("LP run: {e:?}")))?;
            let status = solved.status();
            let (priced, new): (Vec<usize>, Vec<cuts::OddSet>) = match status {
                HighsModelStatus::Optimal => {
                    let lp = self.read(p, &solved)?;
                    let priced = self.priced_in(p, sub, &lp.prices);
                    let new = if priced.is_empty() || self.shared_runs {
                        cutter(&lp)
                    } else {
                        Vec::new()
                    };
                    if priced.is_empty() && new.is_empty() {
                        return Ok((solved, lp));
                    }
                    (priced, new)
                }
                HighsModelStatus::Infeasible | HighsModelStatus::ModelEmpty
                    if self.pricing.is_some() && self.outside(sub).next().is_some() =>
                {
                    (self.outside(sub).collect(), Vec::new())
                }
                s => return Err(SolverError(format!("LP status {s:?}"))),
            };
            model = highs::Model::from(solved);
            self.add_columns(&mut model, p, &priced)?;
            for t in new {
                self.add_cut(&mut model, t)?;
            }
        }
    }

    /// With pricing, the columns of `sub` outside the model whose reduced cost under
    /// `prices` is below `-PRICING_TOLERANCE`; none without.
    fn priced_in(&self, p: &AssignmentProblem, sub: &Subset, prices: &Prices) -> Vec<usize> {
        if self.pricing.is_none() {
            return Vec::new();
        }
        let d = fixing::reduced_costs(p, prices);
        self.outside(sub)
            .filter(|&c| d[c] < -PRICING_TOLERANCE)
            .collect()
    }

    /// The columns of `sub` not in the model.
    fn outside<'a>(&'a self, sub: &'a Subset) -> impl Iterator<Item = usize> + 'a {
        sub.columns
            .iter()
            .copied()
            .filter(|&c| self.position[c].is_none())
    }

    /// The answer of the solved model.
    fn read(&self, p: &AssignmentProblem, solved: &highs::SolvedModel) -> Result<Lp, SolverError> {
        let sol = solved.get_solution();
        let (vals, duals) = (sol.columns(), sol.dual_rows());
        let n_vrows = self.rows.vehicle_rows.len();
        if vals.len() != self.columns.len()
            || duals.len() != n_vrows + p.n_requests + self.cuts.len()
        {
            return Err(SolverError(
                "LP returned a solution of the wrong size".into(),
            ));
        }
        let mut values = vec![0.0; p.columns.len()];
        let mut model_columns = 0;
        for (k, column) in self.columns.iter().enumerate() {
            if let ModelColumn::Trip(c) = *column {
                values[c] = vals[k];
                model_columns += 1;
            }
        }
        let integral = vals.iter().all(|&x| x <= 1e-7 || (x - 1.0).abs() <= 1e-7);
        let cut_duals = &duals[n_vrows + p.n_requests..];
        Ok(Lp {
            values,
            prices: Prices {
                request: duals[n_vrows..n_vrows + p.n_requests].to_vec(),
                vehicle: self
                    .rows
                    .vehicle
                    .iter()
                    .map(|r| r.map_or(0.0, |i| duals[i]))
                    .collect(),
                cuts: self
                    .cuts
                    .iter()
                    .map(|(t, _)| t.clone())
                    .zip(cut_duals.iter().copied())
                    .collect(),
            },
            objective: solved.objective_value(),
            integral,
            vehicle_rows: n_vrows,
            model_columns,
        })
    }

    /// `prices` of the vehicle and request rows as [`RowPrices`] (vehicles without a row
    /// unknown).
    fn row_prices(&self, prices: &Prices) -> RowPrices {
        RowPrices {
            vehicle: self
                .rows
                .vehicle
                .iter()
                .zip(&prices.vehicle)
                .map(|(row, &y)| row.map(|_| y))
                .collect(),
            request: prices.request.iter().map(|&y| Some(y)).collect(),
        }
    }
}

/// The columns the pricing LP starts from: the warm start's, and for every vehicle and every
/// request the `per_row` columns of least reduced cost under guessed prices
/// ([`guessed_prices`]), ascending. Any start gives the same LP optimum; a good one needs
/// few columns priced in.
fn initial_columns(
    p: &AssignmentProblem,
    sub: &Subset,
    warm: &Selection,
    per_row: usize,
    hint: Option<&RowPrices>,
) -> Vec<usize> {
    let d = fixing::reduced_costs(p, &guessed_prices(p, hint));
    let mut of_row: Vec<Vec<(f64, usize)>> = vec![Vec::new(); p.n_vehicles + p.n_requests];
    for &c in &sub.columns {
        let (dc, col) = (d[c], &p.columns[c]);
        of_row[col.vehicle as usize].push((dc, c));
        for &r in &col.requests {
            of_row[p.n_vehicles + r as usize].push((dc, c));
        }
    }
    let mut chosen = vec![false; p.columns.len()];
    for &c in &warm.columns {
        if let Some(x) = chosen.get_mut(c) {
            *x = true;
        }
    }
    let by_cost = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
    for list in &mut of_row {
        if list.len() > per_row {
            list.select_nth_unstable_by(per_row, by_cost);
        }
        for &(_, c) in list.iter().take(per_row) {
            chosen[c] = true;
        }
    }
    sub.columns.iter().copied().filter(|&c| chosen[c]).collect()
}

/// The row prices the pricing LP's start is chosen by, per vehicle and per request.
///
/// Without a hint: every request at its penalty (a must-cover one at the largest penalty),
/// every vehicle at 0. With one (the previous epoch's duals), the rows it prices keep their
/// price, vehicles it does not price are at 0, and a request it does not price (one that
/// arrived since) gets the most its row can be worth with the others' prices: the least
/// `cost − price of the vehicle − prices of the column's other requests` over its columns
/// whose other requests are all priced, at most its penalty (that is its dual at an optimum
/// where one of those columns is basic and the others' prices are right).
fn guessed_prices(p: &AssignmentProblem, hint: Option<&RowPrices>) -> Prices {
    let largest = p.slack.iter().flatten().copied().fold(0.0, f64::max);
    let penalty: Vec<f64> = p.slack.iter().map(|s| s.unwrap_or(largest)).collect();
    let Some(hint) = hint else {
        return Prices {
            vehicle: vec![0.0; p.n_vehicles],
            request: penalty,
            cuts: Vec::new(),
        };
    };
    let vehicle: Vec<f64> = (0..p.n_vehicles)
        .map(|v| hint.vehicle.get(v).copied().flatten().unwrap_or(0.0))
        .collect();
    let known = |r: usize| hint.request.get(r).copied().flatten();
    let mut request: Vec<f64> = (0..p.n_requests)
        .map(|r| known(r).unwrap_or(penalty[r]))
        .collect();
    for col in &p.columns {
        let mut unknown = col
            .requests
            .iter()
            .filter(|&&r| known(r as usize).is_none());
        let (Some(&r), None) = (unknown.next(), unknown.next()) else {
            continue;
        };
        let others: f64 = col
            .requests
            .iter()
            .filter(|&&o| o != r)
            .map(|&o| request[o as usize])
            .sum();
        let worth = col.cost - vehicle[col.vehicle as usize] - others;
        let y = &mut request[r as usize];
        if worth < *y {
            *y = worth;
        }
    }
    Prices {
        vehicle,
        request,
        cuts: Vec::new(),
    }
}

/// The MIP over `sub`, pruned at `cutoff` if given.
fn solve_mip(
    p: &AssignmentProblem,
    sub: &Subset,
    cfg: &SolverConfig,
    stages: MipStages,
    cutoff: Option<f64>,
    cut_rows: &[&cuts::OddSet],
) -> Result<MipAnswer, SolverError> {
    let (mut model, _) = highs_model(p, sub, &sub.columns, cfg, Some(stages), cut_rows)?;
    if let Some(bound) = cutoff {
        set_option(&mut model, "objective_bound", bound)?;
    }
    let n_cols = sub.columns.len() + sub.slacks.len();
    // No MIP start is passed: with one, HiGHS 1.16 returned a worse solution as "Optimal" on
    // a 30-column instance (its presolve mapped the start wrongly; see tests/fixing.rs, which
    // caught it). The caller keeps its incumbent whenever HiGHS has nothing better.
    let solved = model
        .try_solve()
        .map_err(|e| SolverError(format!("MIP run: {e:?}")))?;
    let status = solved.status();
    if cutoff.is_some() && status == HighsModelStatus::Infeasible {
        // Every selection of `sub` (the incumbent's among them) is feasible for HiGHS, so
        // "infeasible" can only mean that none beats the cutoff.
        return Ok(MipAnswer::NoneBetter);
    }
    let usable = matches!(
        status,
        HighsModelStatus::Optimal
            | HighsModelStatus::ReachedTimeLimit
            | HighsModelStatus::ReachedIterationLimit
            | HighsModelStatus::ObjectiveBound
            | HighsModelStatus::ObjectiveTarget
            | HighsModelStatus::ReachedSolutionLimit
    );
    if !usable {
        return Err(SolverError(format!("MIP status {status:?}")));
    }
    let sol = solved.get_solution();
    let vals = sol.columns();
    if vals.len() != n_cols {
        return Ok(MipAnswer::Stopped);
    }
    let columns = sub
        .columns
        .iter()
        .enumerate()
        .filter(|&(k, _)| vals[k] > 0.5)
        .map(|(_, &c)| c)
        .collect();
    Ok(MipAnswer::Found(SolverOutput {
        columns,
        status: format!("{status:?}"),
        gap: solved.mip_gap(),
        prices: None,
    }))
}
