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

/// `x` as an integer in the order of `f64::total_cmp` (the same bit trick as the standard
/// library's), so that sorting by it sorts by `total_cmp`.
fn total_order_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    bits ^ (((bits >> 63) as u64) >> 1) as i64
}

/// Bits of a [`size_then_cost_key`] that hold the column.
const COLUMN_BITS: u32 = 56;

/// Greedy preference as a sort key: larger trips first, then cheaper, then column order, as
/// one integer (the trip size inverted in the top 8 bits, the cost's [`total_order_key`] made
/// unsigned in the next 64, the column in the low 56). Keys are distinct (the column breaks
/// ties), so an unstable sort by them is the stable order, and any sort gives the same one;
/// the key is computed once per column instead of twice per comparison, and the sort reads
/// no column while comparing (comparisons that read the columns were 2.3 % of the
/// instructions of 17:00–17:10 of the full day, callgrind, docs/results.md). One integer
/// instead of a tuple of three: sorting the tuples was 150 M of the assignment step's
/// 1,048 M instructions over 17:30–17:33 of the full day, the whole greedy 37 M after.
fn size_then_cost_key(p: &AssignmentProblem, c: usize) -> u128 {
    let col = &p.columns[c];
    let larger_first = u128::from(u8::MAX - col.requests.len().min(usize::from(u8::MAX)) as u8);
    let cheaper_first = u128::from(total_order_key(col.cost) as u64 ^ (1 << 63));
    debug_assert!((c as u128) < 1 << COLUMN_BITS);
    larger_first << (64 + COLUMN_BITS) | cheaper_first << COLUMN_BITS | c as u128
}

/// The column of a [`size_then_cost_key`].
fn key_column(key: u128) -> usize {
    (key & ((1 << COLUMN_BITS) - 1)) as usize
}

/// `columns` in greedy preference order ([`size_then_cost_key`]). On the calling thread:
/// builds that also sorted on the thread pool (and built the problem there) took more CPU
/// time over the whole day (docs/results.md, "The assignment step's own work").
fn by_size_then_cost(p: &AssignmentProblem, columns: impl Iterator<Item = usize>) -> Vec<usize> {
    let mut keyed: Vec<u128> = columns.map(|c| size_then_cost_key(p, c)).collect();
    keyed.sort_unstable();
    keyed.into_iter().map(key_column).collect()
}

/// The greedy selection; `keep[c]` marks columns that repeat a vehicle's earlier assignment.
pub fn solve(p: &AssignmentProblem, keep: &[bool]) -> Selection {
    let order = by_size_then_cost(p, 0..p.columns.len());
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
    let mut keyed: Vec<_> = (0..p.columns.len())
        .filter(|&c| values.get(c).is_some_and(|&x| x > 1e-9))
        .map(|c| {
            (
                std::cmp::Reverse(total_order_key(values[c])),
                size_then_cost_key(p, c),
            )
        })
        .collect();
    keyed.sort_unstable();
    let mut order: Vec<usize> = keyed.into_iter().map(|(_, key)| key_column(key)).collect();
    // Then every other column, as the plain greedy orders them, to fill what is left.
    order.extend(by_size_then_cost(
        p,
        (0..p.columns.len()).filter(|&c| values.get(c).is_none_or(|&x| x <= 1e-9)),
    ));
    // Requests that must stay covered go first: each gets its best compatible column in that
    // order, then everything else is filled in.
    let first = fill_where(p, &order, Vec::new(), |col, rused| {
        col.requests
            .iter()
            .any(|&r| p.slack[r as usize].is_none() && !rused[r as usize])
    });
    fill(p, &order, first.columns)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assign::Column;
    use proptest::prelude::*;

    /// The comparison the keys replace: larger trips first, then `f64::total_cmp` of the
    /// costs, then column order.
    fn by_comparison(p: &AssignmentProblem) -> Vec<usize> {
        let mut order: Vec<usize> = (0..p.columns.len()).collect();
        order.sort_by(|&a, &b| {
            let (x, y) = (&p.columns[a], &p.columns[b]);
            y.requests
                .len()
                .cmp(&x.requests.len())
                .then(x.cost.total_cmp(&y.cost))
                .then(a.cmp(&b))
        });
        order
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]
        /// Sorting by the keys gives the comparison's order, whatever the costs: ties,
        /// negative and signed zeros, infinities and NaNs included.
        #[test]
        fn keys_sort_as_the_comparison(cols in proptest::collection::vec((0usize..4, prop_oneof![
            (-3i32..3).prop_map(f64::from),
            Just(-0.0), Just(0.0), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(f64::NAN),
            Just(-f64::NAN), any::<f64>(),
        ]), 0..60)) {
            let p = AssignmentProblem {
                n_vehicles: 1,
                n_requests: 4,
                columns: cols
                    .iter()
                    .map(|&(k, cost)| Column { vehicle: 0, trip: 0, requests: (0..k as u32).collect(), cost })
                    .collect(),
                slack: vec![Some(1.0); 4],
                hint: None,
            };
            prop_assert_eq!(by_size_then_cost(&p, 0..p.columns.len()), by_comparison(&p));
        }
    }
}
