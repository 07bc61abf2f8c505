//! Greedy assignment: larger trips first, then cheaper; a vehicle or request once used is
//! skipped. If that leaves a must-cover request uncovered, a second pass first gives every
//! vehicle the trip equal to its earlier assignment (always feasible with consistent travel
//! times) and then fills in greedily. The better valid selection is returned.

use super::{AssignmentProblem, Selection};

fn fill(p: &AssignmentProblem, order: &[usize], sel: Vec<usize>) -> Selection {
    fill_where(p, order, sel, |_, _| true)
}

/// Adds to `sel`, in `order`, every column whose vehicle and requests are still free and that
/// `wanted` accepts (given the requests covered so far).
fn fill_where(
    p: &AssignmentProblem,
    order: &[usize],
    mut sel: Vec<usize>,
    wanted: impl Fn(&super::Column, &[bool]) -> bool,
) -> Selection {
    let mut vused = vec![false; p.n_vehicles];
    let mut rused = vec![false; p.n_requests];
    for &c in &sel {
        vused[p.columns[c].vehicle as usize] = true;
        for &r in &p.columns[c].requests {
            rused[r as usize] = true;
        }
    }
    for &c in order {
        let col = &p.columns[c];
        if vused[col.vehicle as usize]
            || col.requests.iter().any(|&r| rused[r as usize])
            || !wanted(col, &rused)
        {
            continue;
        }
        vused[col.vehicle as usize] = true;
        for &r in &col.requests {
            rused[r as usize] = true;
        }
        sel.push(c);
    }
    sel.sort_unstable();
    Selection { columns: sel }
}

/// Greedy preference: larger trips first, then cheaper, then column order.
fn by_size_then_cost(p: &AssignmentProblem, a: usize, b: usize) -> std::cmp::Ordering {
    let (x, y) = (&p.columns[a], &p.columns[b]);
    y.requests
        .len()
        .cmp(&x.requests.len())
        .then(x.cost.total_cmp(&y.cost))
        .then(a.cmp(&b))
}

/// The greedy selection; `keep[c]` marks columns that repeat a vehicle's earlier assignment.
pub fn solve(p: &AssignmentProblem, keep: &[bool]) -> Selection {
    let mut order: Vec<usize> = (0..p.columns.len()).collect();
    order.sort_by(|&a, &b| by_size_then_cost(p, a, b));
    let plain = fill(p, &order, Vec::new());
    let plain_obj = p.evaluate(&plain);
    let kept: Vec<usize> = (0..p.columns.len())
        .filter(|&c| keep.get(c).copied().unwrap_or(false))
        .collect();
    if kept.is_empty() && plain_obj.is_some() {
        return plain;
    }
    let sq = fill(p, &order, kept);
    match (plain_obj, p.evaluate(&sq)) {
        (Some(a), Some(b)) if b < a => sq,
        (Some(_), _) => plain,
        (None, _) => sq,
    }
}

/// Greedy guided by LP values: columns by LP value (highest first), then larger trips, then
/// cheaper. A good incumbent when the LP relaxation is fractional.
pub fn lp_guided(p: &AssignmentProblem, values: &[f64]) -> Selection {
    let mut order: Vec<usize> = (0..p.columns.len())
        .filter(|&c| values.get(c).is_some_and(|&x| x > 1e-9))
        .collect();
    order.sort_by(|&a, &b| {
        values[b]
            .total_cmp(&values[a])
            .then(by_size_then_cost(p, a, b))
    });
    // Then every other column, as the plain greedy orders them, to fill what is left.
    let mut rest: Vec<usize> = (0..p.columns.len())
        .filter(|&c| values.get(c).is_none_or(|&x| x <= 1e-9))
        .collect();
    rest.sort_by(|&a, &b| by_size_then_cost(p, a, b));
    order.extend(rest);
    // Requests that must stay covered go first: each gets its best compatible column in that
    // order, then everything else is filled in.
    let first = fill_where(p, &order, Vec::new(), |col, rused| {
        col.requests
            .iter()
            .any(|&r| p.slack[r as usize].is_none() && !rused[r as usize])
    });
    fill(p, &order, first.columns)
}
