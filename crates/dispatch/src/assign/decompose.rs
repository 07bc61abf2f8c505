//! Exact decomposition of the assignment ILP into independent parts.
//!
//! Vehicles and requests linked by columns form connected components; the ILP separates over
//! them: a selection is optimal exactly when its restriction to every component is optimal
//! there. A component with a single vehicle is solved exactly by enumeration (its best column,
//! or none, given the slack penalties). Every other component is its own, smaller problem for
//! the inner solver, and the components are solved in parallel. Each solve depends only on
//! its component (the inner solver runs single-threaded), and the answers are merged in
//! component order, so the result does not depend on the number of threads.
//!
//! Why per component and not the multi-vehicle components as one problem (as before, kept as
//! [`Decomposing::merged`] for the exactness test): a fractional LP in one component used to send every
//! component through the fixing and MIP stages, and the components can use both cores. How
//! much it helps depends on the epoch: on the full-day run's 18:00 snapshot nearly everything
//! is one component (47,683 of 47,915 columns; `solve_snapshot`, 0.50-0.53 s either way with
//! the stock HiGHS settings), while off-peak epochs split into tens of components
//! (`docs/results.md`, "A full NYC day").

use super::{
    AssignmentProblem, AssignmentSolver, Column, RowPrices, Selection, SolverError, SolverOutput,
};
use crate::config::SolverConfig;
use rayon::prelude::*;

/// Wraps a solver with the decomposition.
pub struct Decomposing<S> {
    inner: S,
    /// Whether the multi-vehicle components go to `inner` as one problem (the way before).
    merged: bool,
}

impl<S: AssignmentSolver> Decomposing<S> {
    /// Decomposes before calling `inner`, once per multi-vehicle component.
    pub fn new(inner: S) -> Self {
        Decomposing {
            inner,
            merged: false,
        }
    }

    /// The decomposition as it was: single-vehicle components enumerated, the multi-vehicle
    /// components given to `inner` as one problem. The reference of the exactness test.
    pub fn merged(inner: S) -> Self {
        Decomposing {
            inner,
            merged: true,
        }
    }
}

/// The root of `x` in the union-find forest `p` (halving the path on the way).
pub(super) fn find(p: &mut [usize], mut x: usize) -> usize {
    while p[x] != x {
        p[x] = p[p[x]];
        x = p[x];
    }
    x
}

/// One multi-vehicle component as a problem of its own, with local indices.
struct Part {
    /// The component's problem (vehicles, requests and columns renumbered from 0).
    problem: AssignmentProblem,
    /// The warm start restricted to the component, in local column indices.
    warm: Selection,
    /// Local column index → column index in the whole problem.
    columns: Vec<usize>,
    /// Local vehicle index → vehicle in the whole problem.
    vehicles: Vec<u32>,
    /// Local request index → request in the whole problem.
    requests: Vec<u32>,
}

/// The connected components of `p`'s vehicles and requests: per vehicle and request (requests
/// numbered after the vehicles), the representative of its component.
fn component_roots(p: &AssignmentProblem) -> Vec<usize> {
    let nv = p.n_vehicles;
    let mut parent: Vec<usize> = (0..nv + p.n_requests).collect();
    for c in &p.columns {
        let a = find(&mut parent, c.vehicle as usize);
        for &r in &c.requests {
            let b = find(&mut parent, nv + r as usize);
            if a != b {
                parent[b] = a;
            }
        }
    }
    (0..parent.len()).map(|x| find(&mut parent, x)).collect()
}

/// The best option of a component with one vehicle: its columns `cols`, or none of them,
/// each plus the slack of the component's requests it leaves uncovered. `Ok(None)`: no column.
fn best_single(
    p: &AssignmentProblem,
    cols: &[usize],
    requests: &[u32],
) -> Result<Option<usize>, SolverError> {
    let slack_all: Option<f64> = requests.iter().map(|&r| p.slack[r as usize]).sum();
    let mut best: Option<(f64, Option<usize>)> = slack_all.map(|s| (s, None));
    for &ci in cols {
        let c: &Column = &p.columns[ci];
        let uncovered: Option<f64> = requests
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
        Some((_, choice)) => Ok(choice),
        None => Err(SolverError(
            "a must-cover request has no covering trip".into(),
        )),
    }
}

/// Local numbers of the whole problem's vehicles and requests, indexed by their global ones.
/// One table serves every part: a vehicle or request belongs to one component only, so each
/// part writes and reads its own entries, and renumbering a column is one load per index.
struct LocalNumbers {
    vehicle: Vec<u32>,
    request: Vec<u32>,
}

/// The component of `cols` (global column indices, ascending) with local indices: vehicles
/// numbered in the order they first appear in `cols`, requests in the order of `requests`
/// (every request of the component).
fn part(
    p: &AssignmentProblem,
    cols: Vec<usize>,
    requests: Vec<u32>,
    warm: &[bool],
    local: &mut LocalNumbers,
) -> Part {
    let mut vehicles = Vec::new();
    for &ci in &cols {
        let v = p.columns[ci].vehicle;
        if local.vehicle[v as usize] == u32::MAX {
            local.vehicle[v as usize] = vehicles.len() as u32;
            vehicles.push(v);
        }
    }
    for (i, &r) in requests.iter().enumerate() {
        local.request[r as usize] = i as u32;
    }
    let (vehicle_local, request_local) = (&local.vehicle, &local.request);
    let columns: Vec<Column> = cols
        .iter()
        .map(|&ci| {
            let c = &p.columns[ci];
            Column {
                vehicle: vehicle_local[c.vehicle as usize],
                trip: c.trip,
                requests: c
                    .requests
                    .iter()
                    .map(|&r| request_local[r as usize])
                    .collect(),
                cost: c.cost,
            }
        })
        .collect();
    let warm = Selection {
        columns: cols
            .iter()
            .enumerate()
            .filter(|&(_, &ci)| warm[ci])
            .map(|(k, _)| k)
            .collect(),
    };
    let hint = p.hint.as_ref().map(|h| RowPrices {
        vehicle: vehicles
            .iter()
            .map(|&v| h.vehicle.get(v as usize).copied().flatten())
            .collect(),
        request: requests
            .iter()
            .map(|&r| h.request.get(r as usize).copied().flatten())
            .collect(),
    });
    Part {
        problem: AssignmentProblem {
            n_vehicles: vehicles.len(),
            n_requests: requests.len(),
            columns,
            slack: requests.iter().map(|&r| p.slack[r as usize]).collect(),
            hint,
        },
        warm,
        columns: cols,
        vehicles,
        requests,
    }
}

/// One status for the whole problem from its components' (in component order): the first
/// that is not optimal, else "Optimal" with the count.
fn merged_status(statuses: &[String], single: usize) -> String {
    let n = statuses.len();
    if n == 1 && single == 0 {
        return statuses[0].clone();
    }
    let bad: Vec<&String> = statuses
        .iter()
        .filter(|s| !s.starts_with("Optimal"))
        .collect();
    let integral = statuses
        .iter()
        .filter(|s| s.contains("integral LP"))
        .count();
    let after_cuts = statuses
        .iter()
        .filter(|s| s.contains("integral LP with"))
        .count();
    let cuts = match after_cuts {
        0 => String::new(),
        k => format!(", {k} of them after cuts"),
    };
    let summary = format!(
        "{n} components by the solver ({integral} with an integral LP{cuts}), {single} single-vehicle"
    );
    match bad.first() {
        None => format!("Optimal ({summary})"),
        Some(first) => format!("{first} [{} of {summary}]", bad.len()),
    }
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
        let nv = p.n_vehicles;
        let root = component_roots(p);
        let mut vehicles_in = vec![0usize; root.len()];
        for v in 0..nv {
            vehicles_in[root[v]] += 1;
        }
        // Columns grouped by vehicle (columns are generated vehicle by vehicle).
        let mut by_vehicle: Vec<Vec<usize>> = vec![Vec::new(); nv];
        for (i, c) in p.columns.iter().enumerate() {
            by_vehicle[c.vehicle as usize].push(i);
        }
        let mut reqs_of: Vec<Vec<u32>> = vec![Vec::new(); root.len()];
        for r in 0..p.n_requests {
            reqs_of[root[nv + r]].push(r as u32);
        }
        let mut chosen = Vec::new();
        let mut single = 0;
        // Multi-vehicle components in order of their first vehicle: their columns and
        // requests.
        let mut part_of = vec![usize::MAX; root.len()];
        let mut part_cols: Vec<(Vec<usize>, Vec<u32>)> = Vec::new();
        for v in 0..nv {
            let cols = &by_vehicle[v];
            if cols.is_empty() {
                continue;
            }
            let rt = root[v];
            if vehicles_in[rt] == 1 {
                single += 1;
                chosen.extend(best_single(p, cols, &reqs_of[rt])?);
                continue;
            }
            if part_of[rt] == usize::MAX {
                part_of[rt] = part_cols.len();
                part_cols.push((Vec::new(), std::mem::take(&mut reqs_of[rt])));
            }
            part_cols[part_of[rt]].0.extend_from_slice(cols);
        }
        let mut in_warm = vec![false; p.columns.len()];
        for &c in &warm.columns {
            if let Some(w) = in_warm.get_mut(c) {
                *w = true;
            }
        }
        if self.merged && part_cols.len() > 1 {
            let (cols, requests): (Vec<Vec<usize>>, Vec<Vec<u32>>) = part_cols.into_iter().unzip();
            let mut requests = requests.concat();
            requests.sort_unstable();
            part_cols = vec![(cols.concat(), requests)];
        }
        let mut local = LocalNumbers {
            vehicle: vec![u32::MAX; nv],
            request: vec![u32::MAX; p.n_requests],
        };
        let parts: Vec<Part> = part_cols
            .into_iter()
            .map(|(mut cols, requests)| {
                cols.sort_unstable();
                part(p, cols, requests, &in_warm, &mut local)
            })
            .collect();
        let answers: Vec<Result<SolverOutput, SolverError>> = parts
            .par_iter()
            .map(|part| self.inner.solve(&part.problem, &part.warm, cfg))
            .collect();
        let mut statuses = Vec::with_capacity(parts.len());
        let mut gap: f64 = 0.0;
        let mut prices = RowPrices::unknown(nv, p.n_requests);
        for (part, answer) in parts.iter().zip(answers) {
            let SolverOutput {
                columns,
                status,
                gap: part_gap,
                prices: part_prices,
            } = answer?;
            // Checked here, where the local indices are mapped back.
            let local = Selection { columns };
            if part.problem.evaluate(&local).is_none() {
                return Err(SolverError(format!(
                    "invalid solution for a component of {} columns ({status})",
                    part.columns.len()
                )));
            }
            gap = gap.max(part_gap);
            if let Some(y) = part_prices {
                for (&v, y) in part.vehicles.iter().zip(y.vehicle) {
                    prices.vehicle[v as usize] = y;
                }
                for (&r, y) in part.requests.iter().zip(y.request) {
                    prices.request[r as usize] = y;
                }
            }
            chosen.extend(local.columns.iter().map(|&k| part.columns[k]));
            statuses.push(status);
        }
        chosen.sort_unstable();
        let status = if statuses.is_empty() {
            "Optimal".to_string()
        } else {
            merged_status(&statuses, single)
        };
        Ok(SolverOutput {
            columns: chosen,
            status,
            gap,
            prices: Some(prices),
        })
    }
}
