//! Odd-set cuts for the assignment LP: triangles, and any odd set of rows.
//!
//! Number the rows of the ILP globally: vehicle `v` is row `v`, request `r` is row
//! `n_vehicles + r`; a column covers its vehicle's row and its requests' rows, a slack column
//! only its request's row. Take any odd set `S` of `2k + 1` rows. A valid selection uses each
//! row at most once, so its columns cover at most `2k + 1` rows of `S` between them; a column
//! covering `a_j = |rows(j) ∩ S|` of them counts `⌊a_j / 2⌋` at most `a_j / 2` times, so
//!
//! ```text
//! Σ_j ⌊a_j / 2⌋ x_j ≤ k        for every valid selection x
//! ```
//!
//! (the rows of `S` summed, halved and rounded down: a {0, ½}-Chvátal–Gomory cut). With three
//! rows `T` this is the triangle clique cut `Σ_{j : |rows(j) ∩ T| ≥ 2} x_j ≤ 1`: two columns
//! that each cover two rows of `T` share one.
//!
//! The LP relaxation does not know this. Its typical fractional optimum at the peak is an odd
//! cycle: vehicle 1 takes `{a, b}` at ½, vehicle 2 `{b, c}` at ½, vehicle 3 `{a, c}` at ½, so
//! three requests are served by 1½ trips and the LP bound lies about half a penalty `c_ko`
//! below the integer optimum. That gap is what made the exact MIP slow: reduced-cost fixing
//! against a gap of ~4,000–10,000 s keeps nearly every column (40–80k), and HiGHS then spends
//! 0.5–1 s at the root of a model that size. The triangle cut over `{a, b, c}` cuts that
//! point off.
//!
//! [`separate`] finds triangles violated by an LP point: for two columns with positive value
//! that share a row `b`, a row `a` of the first only and a row `c` of the second only give
//! `T = {a, b, c}`; it is kept if the columns covering two of its rows sum to more than 1.
//! An [`OddSet`] holds every column of the problem that covers two of its rows (the cut
//! "lifted" to all columns), so it is valid by construction whatever point it was found from.
//! Measured on the full-day scenario's 17:30–17:50 (a prototype with the same separation,
//! re-solving from scratch; 34 fractional LPs): one to four rounds of 1–33 cuts made 13 of the
//! 34 LPs integral, among them one whose MIP had stopped at its 1 s limit with an incumbent
//! 9,273 s above the optimum; in the 12 others whose optimum the MIP found, the bound came
//! within 7–77 s of it (from 103–406 s without cuts).
//!
//! **Longer odd cycles.** Where no triangle is violated the LP can still sit at ½ on a longer
//! odd cycle (at the evening peak: vehicle 825 on `{270}` and `{281}`, vehicle 2121 on `{506}`
//! and `{158, 281}`, vehicle 765 on `{270, 506}`, all at ½, with 18 more columns at ½ around
//! them; the five rows of vehicles 825, 2121 and requests 270, 281, 506 carry 2½ columns
//! where at most 2 fit). [`separate_odd_sets`] finds such sets exactly for points like these.
//! At the point, with `σ_r = 1 − Σ_j a_rj x_j` the slack of row `r` (a request's slack
//! column, or an unused vehicle), the cut over `S` is violated by
//!
//! ```text
//! ½ (1 − Σ_{r ∈ S} σ_r − Σ_{j : a_j odd} x_j)
//! ```
//!
//! so an odd set of tight rows that every fractional column meets an even number of times is
//! violated by ½. Those sets are the solutions of a linear system over GF(2) (one equation per
//! fractional column, one for `|S|` odd), solved by elimination per connected component of
//! the fractional columns; where it has none, one column at a time may meet `S` oddly (then
//! the violation is `½ (1 − x_j)`).

use super::decompose::find;
use super::AssignmentProblem;
use std::collections::HashSet;

/// A violated point must exceed the cut's right-hand side 1 by this much.
const MIN_VIOLATION: f64 = 1e-6;

/// Per global row, the columns that cover it (columns are not slack columns).
pub struct RowIndex {
    columns_of_row: Vec<Vec<u32>>,
}

impl RowIndex {
    /// The index of `p`.
    pub fn new(p: &AssignmentProblem) -> Self {
        let mut columns_of_row = vec![Vec::new(); p.n_vehicles + p.n_requests];
        for (j, c) in p.columns.iter().enumerate() {
            columns_of_row[c.vehicle as usize].push(j as u32);
            for &r in &c.requests {
                columns_of_row[p.n_vehicles + r as usize].push(j as u32);
            }
        }
        RowIndex { columns_of_row }
    }
}

/// The values that occur at least twice in `sorted` (ascending), once each.
fn repeated<T: PartialEq + Copy>(sorted: &[T]) -> impl Iterator<Item = T> + '_ {
    sorted
        .chunk_by(|a, b| a == b)
        .filter(|run| run.len() >= 2)
        .map(|run| run[0])
}

/// The global rows of column `j`: its vehicle's, then its requests'.
fn rows_of(p: &AssignmentProblem, j: usize) -> impl Iterator<Item = u32> + '_ {
    let c = &p.columns[j];
    std::iter::once(c.vehicle).chain(c.requests.iter().map(|&r| p.n_vehicles as u32 + r))
}

/// One odd-set cut: its rows, ascending, and every column covering at least two of them with
/// its coefficient `⌊a_j / 2⌋`.
#[derive(Clone, Debug, PartialEq)]
pub struct OddSet {
    rows: Vec<u32>,
    columns: Vec<u32>,
    coefficients: Vec<u32>,
}

impl OddSet {
    /// The cut over rows `rows` (distinct, ascending, an odd number of at least three) of `p`.
    pub fn new(p: &AssignmentProblem, index: &RowIndex, rows: Vec<u32>) -> Self {
        debug_assert!(rows.len() >= 3 && rows.len() % 2 == 1);
        debug_assert!(rows.windows(2).all(|w| w[0] < w[1]));
        // A column appears in the lists of as many rows of the set as it covers.
        let mut all: Vec<u32> = rows
            .iter()
            .flat_map(|&r| index.columns_of_row[r as usize].iter().copied())
            .collect();
        all.sort_unstable();
        let (columns, coefficients): (Vec<u32>, Vec<u32>) = all
            .chunk_by(|a, b| a == b)
            .filter(|run| run.len() >= 2)
            .map(|run| (run[0], run.len() as u32 / 2))
            .unzip();
        debug_assert!(columns.iter().zip(&coefficients).all(|(&j, &a)| {
            rows_of(p, j as usize).filter(|r| rows.contains(r)).count() as u32 / 2 == a
        }));
        OddSet {
            rows,
            columns,
            coefficients,
        }
    }

    /// The triangle cut over three rows (distinct, ascending).
    pub fn triangle(p: &AssignmentProblem, index: &RowIndex, rows: [u32; 3]) -> Self {
        Self::new(p, index, rows.to_vec())
    }

    /// The rows, ascending.
    pub fn rows(&self) -> &[u32] {
        &self.rows
    }

    /// Columns with a positive coefficient (indices into the problem's columns), ascending.
    pub fn columns(&self) -> &[u32] {
        &self.columns
    }

    /// The coefficient of each of [`OddSet::columns`].
    pub fn coefficients(&self) -> &[u32] {
        &self.coefficients
    }

    /// The coefficient of column `j` (0 if it covers fewer than two of the rows).
    pub fn coefficient(&self, j: u32) -> u32 {
        self.columns
            .binary_search(&j)
            .map_or(0, |k| self.coefficients[k])
    }

    /// The right-hand side `k` (the set has `2k + 1` rows).
    pub fn rhs(&self) -> u32 {
        (self.rows.len() / 2) as u32
    }

    /// The left-hand side at `values`.
    pub fn activity(&self, values: &[f64]) -> f64 {
        self.columns
            .iter()
            .zip(&self.coefficients)
            .map(|(&j, &a)| f64::from(a) * values[j as usize])
            .sum()
    }

    /// By how much `values` exceeds the right-hand side.
    pub fn violation(&self, values: &[f64]) -> f64 {
        self.activity(values) - f64::from(self.rhs())
    }
}

/// Triangles violated by `values` (one per column of `p`), not among `known`, at most `max`
/// of them, most violated first (ties by rows), so the result depends only on the inputs.
pub fn separate(
    p: &AssignmentProblem,
    index: &RowIndex,
    values: &[f64],
    known: &HashSet<Vec<u32>>,
    max: usize,
) -> Vec<OddSet> {
    let positive: Vec<usize> = (0..p.columns.len())
        .filter(|&j| values[j] > MIN_VIOLATION)
        .collect();
    let mut positive_of_row: Vec<Vec<usize>> = vec![Vec::new(); p.n_vehicles + p.n_requests];
    for &j in &positive {
        for r in rows_of(p, j) {
            positive_of_row[r as usize].push(j);
        }
    }
    let mut tried: HashSet<[u32; 3]> = HashSet::new();
    let mut found: Vec<(f64, OddSet)> = Vec::new();
    for &a in positive.iter().filter(|&&a| fractional(values[a])) {
        let rows_a: Vec<u32> = rows_of(p, a).collect();
        for &shared in &rows_a {
            for &b in &positive_of_row[shared as usize] {
                if b <= a || !fractional(values[b]) {
                    continue;
                }
                let rows_b: Vec<u32> = rows_of(p, b).collect();
                for &x in rows_a.iter().filter(|r| !rows_b.contains(r)) {
                    for &z in rows_b.iter().filter(|r| !rows_a.contains(r)) {
                        let mut t = [x, shared, z];
                        t.sort_unstable();
                        if known.contains(t.as_slice()) || !tried.insert(t) {
                            continue;
                        }
                        // Activity over the positive columns (the others are 0).
                        let mut near: Vec<usize> = t
                            .iter()
                            .flat_map(|&r| positive_of_row[r as usize].iter().copied())
                            .collect();
                        near.sort_unstable();
                        let activity: f64 = repeated(&near).map(|j| values[j]).sum();
                        if activity > 1.0 + MIN_VIOLATION {
                            found.push((activity, OddSet::triangle(p, index, t)));
                        }
                    }
                }
            }
        }
    }
    most_violated(found, max)
}

/// The `max` cuts of `found` (each with its violation, or activity) violated most, ties by
/// rows, so the result depends only on the inputs.
fn most_violated(mut found: Vec<(f64, OddSet)>, max: usize) -> Vec<OddSet> {
    found.sort_by(|(va, ta), (vb, tb)| vb.total_cmp(va).then(ta.rows.cmp(&tb.rows)));
    found.truncate(max);
    found.into_iter().map(|(_, t)| t).collect()
}

/// A value strictly between 0 and 1 (beyond the tolerance) is fractional.
fn fractional(x: f64) -> bool {
    x > MIN_VIOLATION && x < 1.0 - MIN_VIOLATION
}

/// Components with more rows than this are left alone: elimination costs rows × columns ×
/// rows / 64 word operations (the fractional components at the full day's peak have tens of
/// rows).
const MAX_SET_ROWS: usize = 512;

/// Components with more rows than this get no second try with one column let odd (each try
/// is an elimination of its own).
const MAX_RELAX_ROWS: usize = 128;

/// A solution of the GF(2) system `equations` (each a bit set over `n` unknowns and its
/// right-hand side), free unknowns 0; `None` if it has none. Deterministic.
fn solve_gf2(mut equations: Vec<(Vec<u64>, bool)>, n: usize) -> Option<Vec<bool>> {
    let bit = |w: &[u64], c: usize| w[c / 64] >> (c % 64) & 1 == 1;
    let mut pivots: Vec<usize> = Vec::new();
    let mut top = 0;
    for c in 0..n {
        let Some(p) = (top..equations.len()).find(|&i| bit(&equations[i].0, c)) else {
            continue;
        };
        equations.swap(top, p);
        let (head, tail) = equations.split_at_mut(top);
        let (pivot, tail) = tail.split_first_mut().expect("row `top` exists");
        for e in head.iter_mut().chain(tail.iter_mut()) {
            if bit(&e.0, c) {
                for (a, b) in e.0.iter_mut().zip(&pivot.0) {
                    *a ^= b;
                }
                e.1 ^= pivot.1;
            }
        }
        pivots.push(c);
        top += 1;
    }
    if equations[top..].iter().any(|e| e.1) {
        return None;
    }
    let mut u = vec![false; n];
    for (i, &c) in pivots.iter().enumerate() {
        u[c] = equations[i].1;
    }
    Some(u)
}

/// Odd sets of rows violated by `values` that no triangle need cover (see the module docs),
/// not among `known`, at most `max`, most violated first (ties by rows): one per connected
/// component of the fractional columns at most, found by [`solve_gf2`].
pub fn separate_odd_sets(
    p: &AssignmentProblem,
    index: &RowIndex,
    values: &[f64],
    known: &HashSet<Vec<u32>>,
    max: usize,
) -> Vec<OddSet> {
    let n_rows = p.n_vehicles + p.n_requests;
    let mut activity = vec![0.0; n_rows];
    for (j, &x) in values.iter().enumerate() {
        if x > MIN_VIOLATION {
            for r in rows_of(p, j) {
                activity[r as usize] += x;
            }
        }
    }
    let tight = |r: u32| activity[r as usize] >= 1.0 - MIN_VIOLATION;
    let frac: Vec<usize> = (0..p.columns.len())
        .filter(|&j| fractional(values[j]))
        .collect();
    // Components: fractional columns joined by the tight rows they share.
    let mut parent: Vec<usize> = (0..frac.len()).collect();
    let mut first_of_row: Vec<Option<usize>> = vec![None; n_rows];
    for (k, &j) in frac.iter().enumerate() {
        for r in rows_of(p, j).filter(|&r| tight(r)) {
            match first_of_row[r as usize] {
                None => first_of_row[r as usize] = Some(k),
                Some(o) => {
                    let (a, b) = (find(&mut parent, o), find(&mut parent, k));
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
    }
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); frac.len()];
    for (k, &j) in frac.iter().enumerate() {
        let c = find(&mut parent, k);
        members[c].push(j);
    }
    let mut found: Vec<(f64, OddSet)> = Vec::new();
    for cols in members.iter().filter(|m| !m.is_empty()) {
        let mut rows: Vec<u32> = cols
            .iter()
            .flat_map(|&j| rows_of(p, j))
            .filter(|&r| tight(r))
            .collect();
        rows.sort_unstable();
        rows.dedup();
        if rows.len() < 3 || rows.len() > MAX_SET_ROWS {
            continue;
        }
        let n = rows.len();
        let words = n.div_ceil(64);
        let equation = |j: usize| {
            let mut w = vec![0u64; words];
            for r in rows_of(p, j) {
                if let Ok(i) = rows.binary_search(&r) {
                    w[i / 64] |= 1 << (i % 64);
                }
            }
            (w, false)
        };
        let odd = {
            let mut w = vec![u64::MAX; words];
            if n % 64 != 0 {
                w[words - 1] = (1u64 << (n % 64)) - 1;
            }
            (w, true)
        };
        let all: Vec<(Vec<u64>, bool)> = cols.iter().map(|&j| equation(j)).collect();
        let with = |skip: Option<usize>| {
            let mut eqs: Vec<(Vec<u64>, bool)> = all
                .iter()
                .enumerate()
                .filter(|(k, _)| Some(*k) != skip)
                .map(|(_, e)| e.clone())
                .collect();
            eqs.push(odd.clone());
            solve_gf2(eqs, n)
        };
        // Every column even first; else let one column (the least valued first) be odd.
        let mut relax: Vec<usize> = (0..cols.len()).collect();
        relax.sort_by(|&a, &b| values[cols[a]].total_cmp(&values[cols[b]]).then(a.cmp(&b)));
        let tries = if n <= MAX_RELAX_ROWS { 16 } else { 0 };
        let solution = with(None).or_else(|| relax.iter().take(tries).find_map(|&k| with(Some(k))));
        let Some(u) = solution else {
            continue;
        };
        let set: Vec<u32> = rows
            .iter()
            .zip(&u)
            .filter(|(_, &b)| b)
            .map(|(&r, _)| r)
            .collect();
        if set.len() < 3 || known.contains(&set) {
            continue;
        }
        let cut = OddSet::new(p, index, set);
        let v = cut.violation(values);
        if v > MIN_VIOLATION {
            found.push((v, cut));
        }
    }
    most_violated(found, max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assign::{Column, Selection};

    fn col(vehicle: u32, requests: &[u32], cost: f64) -> Column {
        Column {
            vehicle,
            trip: 0,
            requests: requests.to_vec(),
            cost,
        }
    }

    /// Three vehicles, three requests, one pair trip each: the LP's ½-cycle.
    fn cycle() -> AssignmentProblem {
        AssignmentProblem {
            n_vehicles: 3,
            n_requests: 3,
            columns: vec![
                col(0, &[0, 1], 10.0),
                col(1, &[1, 2], 10.0),
                col(2, &[0, 2], 10.0),
                col(0, &[0], 50.0),
            ],
            slack: vec![Some(100.0); 3],
            hint: None,
        }
    }

    #[test]
    fn the_half_cycle_is_cut_off_and_the_cut_is_valid() {
        let p = cycle();
        let index = RowIndex::new(&p);
        let half = [0.5, 0.5, 0.5, 0.0];
        let cuts = separate(&p, &index, &half, &HashSet::new(), 10);
        // Requests 0, 1, 2 are rows 3, 4, 5.
        let t = cuts
            .iter()
            .find(|t| t.rows() == [3, 4, 5])
            .expect("the request triangle");
        assert_eq!(t.columns(), &[0, 1, 2]);
        assert!(t.activity(&half) > 1.0);
        // Every valid selection satisfies every cut found.
        for mask in 0u32..16 {
            let sel = Selection {
                columns: (0..4).filter(|&c| mask & (1 << c) != 0).collect(),
            };
            if p.evaluate(&sel).is_some() {
                let mut x = [0.0; 4];
                for &c in &sel.columns {
                    x[c] = 1.0;
                }
                for t in &cuts {
                    assert!(t.violation(&x) <= 0.0, "{sel:?} violates {t:?}");
                }
            }
        }
        // An integral point violates nothing.
        assert!(separate(&p, &index, &[1.0, 0.0, 0.0, 0.0], &HashSet::new(), 10).is_empty());
    }
}
