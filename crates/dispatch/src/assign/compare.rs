//! Two solvers on every problem, side by side: a reference and a candidate. The reference's
//! answer is returned, so a run follows the reference's trajectory while every epoch's
//! problem is also solved by the candidate; each pair of answers is recorded (time,
//! objective, status). This is how a change to the solver is shown to change no epoch's
//! objective on a real run (`sim/tests/solver_exactness.rs`), and how its speed is measured
//! on identical problems (`sim/examples/compare_solvers.rs`).

use super::{AssignmentProblem, AssignmentSolver, Selection, SolverError, SolverOutput};
use crate::config::SolverConfig;
use std::sync::Mutex;
use std::time::Instant;

/// One problem, both answers.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Columns of the problem.
    pub columns: usize,
    /// Wall time of the reference, seconds.
    pub reference_s: f64,
    /// Wall time of the candidate, seconds.
    pub candidate_s: f64,
    /// Objective of the reference's answer (`None`: it failed or was invalid).
    pub reference_objective: Option<f64>,
    /// Objective of the candidate's answer.
    pub candidate_objective: Option<f64>,
    /// Status (or error) of the reference.
    pub reference_status: String,
    /// Status (or error) of the candidate.
    pub candidate_status: String,
}

impl Comparison {
    /// Whether a limit (time, nodes) stopped either solver: then their answers may differ.
    pub fn limited(&self) -> bool {
        [&self.reference_status, &self.candidate_status]
            .iter()
            .any(|s| s.contains("Reached") || s.contains("stopped"))
    }
}

/// Solves with both, returns the reference's answer.
pub struct Compare<A, B> {
    reference: A,
    candidate: B,
    records: Mutex<Vec<Comparison>>,
}

impl<A: AssignmentSolver, B: AssignmentSolver> Compare<A, B> {
    /// The pair.
    pub fn new(reference: A, candidate: B) -> Self {
        Compare {
            reference,
            candidate,
            records: Mutex::new(Vec::new()),
        }
    }

    /// Every comparison so far, in the order the problems came.
    pub fn records(&self) -> Vec<Comparison> {
        self.records
            .lock()
            .map(|r| r.clone())
            .unwrap_or_else(|p| p.into_inner().clone())
    }
}

fn timed<S: AssignmentSolver>(
    s: &S,
    p: &AssignmentProblem,
    warm: &Selection,
    cfg: &SolverConfig,
) -> (Result<SolverOutput, SolverError>, f64, Option<f64>, String) {
    let t = Instant::now();
    let out = s.solve(p, warm, cfg);
    let secs = t.elapsed().as_secs_f64();
    let (objective, status) = match &out {
        Ok(o) => (
            p.evaluate(&Selection {
                columns: o.columns.clone(),
            }),
            o.status.clone(),
        ),
        Err(e) => (None, e.to_string()),
    };
    (out, secs, objective, status)
}

impl<A: AssignmentSolver, B: AssignmentSolver> AssignmentSolver for Compare<A, B> {
    fn name(&self) -> &'static str {
        "compare"
    }

    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        let (out, reference_s, reference_objective, reference_status) =
            timed(&self.reference, p, warm, cfg);
        let (_, candidate_s, candidate_objective, candidate_status) =
            timed(&self.candidate, p, warm, cfg);
        let record = Comparison {
            columns: p.columns.len(),
            reference_s,
            candidate_s,
            reference_objective,
            candidate_objective,
            reference_status,
            candidate_status,
        };
        match self.records.lock() {
            Ok(mut r) => r.push(record),
            Err(p) => p.into_inner().push(record),
        }
        out
    }
}
