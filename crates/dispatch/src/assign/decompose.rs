//! Exact decomposition of the assignment ILP into independent parts.
//!
//! Vehicles and requests linked by columns form connected components; the ILP separates over
//! them. A component with a single vehicle is solved exactly by enumeration (its best column,
//! or none, given the slack penalties); the remaining components go to the inner solver as one
//! smaller problem. Same optimum as solving the whole problem; much less solver overhead, since
//! most components of a city-scale epoch hold one vehicle.

use super::{AssignmentProblem, AssignmentSolver, Column, Selection, SolverError, SolverOutput};
use crate::config::SolverConfig;

/// Wraps a solver with the decomposition.
pub struct Decomposing<S> {
    inner: S,
}

impl<S: AssignmentSolver> Decomposing<S> {
    /// Decomposes before calling `inner`.
    pub fn new(inner: S) -> Self {
        Decomposing { inner }
    }
}

fn find(p: &mut [usize], mut x: usize) -> usize {
    while p[x] != x {
        p[x] = p[p[x]];
        x = p[x];
    }
    x
}

impl<S: AssignmentSolver> AssignmentSolver for Decomposing<S> {
    fn name(&self) -> &'static str {
        "decomposed"
    }

    fn solve(
        &self,
        p: &AssignmentProblem,
        warm: &Selection,
        cfg: &SolverConfig,
    ) -> Result<SolverOutput, SolverError> {
        let (nv, nr) = (p.n_vehicles, p.n_requests);
        // Union-find over vehicles (0..nv) and requests (nv..nv+nr).
        let mut parent: Vec<usize> = (0..nv + nr).collect();
        for c in &p.columns {
            let a = find(&mut parent, c.vehicle as usize);
            for &r in &c.requests {
                let b = find(&mut parent, nv + r as usize);
                if a != b {
                    parent[b] = a;
                }
            }
        }
        let root: Vec<usize> = (0..nv + nr).map(|x| find(&mut parent, x)).collect();
        let mut vehicles_in = vec![0usize; nv + nr];
        for v in 0..nv {
            vehicles_in[root[v]] += 1;
        }
        let mut chosen = Vec::new();
        let mut rest_cols: Vec<usize> = Vec::new();
        // Columns grouped by vehicle (columns are generated vehicle by vehicle).
        let mut by_vehicle: Vec<Vec<usize>> = vec![Vec::new(); nv];
        for (i, c) in p.columns.iter().enumerate() {
            by_vehicle[c.vehicle as usize].push(i);
        }
        let mut reqs_of: Vec<Vec<u32>> = vec![Vec::new(); nv + nr];
        for r in 0..nr {
            reqs_of[root[nv + r]].push(r as u32);
        }
        for v in 0..nv {
            let cols = &by_vehicle[v];
            if cols.is_empty() {
                continue;
            }
            if vehicles_in[root[v]] != 1 {
                rest_cols.extend_from_slice(cols);
                continue;
            }
            // One vehicle: pick the best option exactly.
            let comp = &reqs_of[root[v]];
            let slack_all: Option<f64> = comp.iter().map(|&r| p.slack[r as usize]).sum();
            let mut best: Option<(f64, Option<usize>)> = slack_all.map(|s| (s, None));
            for &ci in cols {
                let c: &Column = &p.columns[ci];
                let uncovered: Option<f64> = comp
                    .iter()
                    .filter(|r| !c.requests.contains(r))
                    .map(|&r| p.slack[r as usize])
                    .sum();
                if let Some(u) = uncovered {
                    let obj = c.cost + u;
                    if best.is_none_or(|(b, _)| obj < b - 1e-9) {
                        best = Some((obj, Some(ci)));
                    }
                }
            }
            match best {
                Some((_, Some(ci))) => chosen.push(ci),
                Some((_, None)) => {}
                None => {
                    return Err(SolverError(
                        "a must-cover request has no covering trip".into(),
                    ))
                }
            }
        }
        let mut status = "Optimal".to_string();
        let mut gap = 0.0;
        if !rest_cols.is_empty() {
            // The multi-vehicle components as one problem, columns renumbered.
            let mut in_rest = vec![false; nr];
            for &ci in &rest_cols {
                for &r in &p.columns[ci].requests {
                    in_rest[r as usize] = true;
                }
            }
            let sub = AssignmentProblem {
                n_vehicles: nv,
                n_requests: nr,
                columns: rest_cols.iter().map(|&ci| p.columns[ci].clone()).collect(),
                slack: p
                    .slack
                    .iter()
                    .zip(&in_rest)
                    .map(|(s, &k)| if k { *s } else { Some(0.0) })
                    .collect(),
            };
            let mut pos = vec![usize::MAX; p.columns.len()];
            for (k, &ci) in rest_cols.iter().enumerate() {
                pos[ci] = k;
            }
            let sub_warm = Selection {
                columns: warm
                    .columns
                    .iter()
                    .filter(|&&c| pos[c] != usize::MAX)
                    .map(|&c| pos[c])
                    .collect(),
            };
            let out = self.inner.solve(&sub, &sub_warm, cfg)?;
            chosen.extend(out.columns.iter().map(|&k| rest_cols[k]));
            status = out.status;
            gap = out.gap;
        }
        chosen.sort_unstable();
        Ok(SolverOutput {
            columns: chosen,
            status,
            gap,
        })
    }
}
