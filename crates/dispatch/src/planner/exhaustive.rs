//! Exhaustive depth-first search over stop orders with a cost bound.
//!
//! Stops are tried in index order and a new best must be strictly cheaper, so the route found
//! is the first cheapest order in that enumeration. The look-ahead removes only
//! subtrees that contain no feasible complete order (its tests are lower bounds by the
//! triangle inequality of shortest paths), so both strategies return the same order.
//!
//! A search asks the same few legs (between the vehicle and the stops, `(n + 1) · n` of them)
//! many times over; each is asked of the oracle once and kept in a small table, which changes
//! no answer and turns most queries into a lookup in a few hundred bytes (a large saving where
//! a query is not itself a lookup, e.g. the CCH's labels). With hourly times a leg's time
//! depends on the hour it departs in, so each entry remembers the metric it was asked for.
//!
//! With hourly times the look-ahead's bounds come from the lower metric (no hour is faster
//! on any edge), which obeys the triangle inequality whatever hours the legs of a completion
//! start in; with fixed times they are the legs themselves, as before.
//!
//! **Dominance.** With fixed times, two partial orders that visited the same stops and stand
//! at the same one have the same completions, and each completion's legs take the same times
//! from either: the one that got there no later and no dearer makes every completion at least
//! as early (so feasible whenever the other's is) and at least as cheap (a delay only grows
//! with time). The search remembers, per (visited set, last stop), the label (time, cost) of
//! an order that reached it, in a small lossy table ([`Memo`]), and a later order whose label
//! is dominated by it is cut. The earlier order's subtree was searched to the end before
//! (depth-first: the later order is not inside it), so the best cost then is already at most
//! any of its completions, and a completion of the later order, at least as dear, could not be
//! strictly cheaper than the best: no cut changes the sequence of bests, and the search
//! returns the same order, with fewer search nodes. With hourly times a later departure may
//! meet a faster hour, so the rule does not hold and is not used.
//!
//! What it saves (a later session): on the paper grid's `original` 3,000 vehicles × 10 seats
//! at Ω 300 over 06:00–07:30, 7.1 M search nodes per epoch instead of 11.9 M and the same
//! `requests.csv`; paired as whole runs over 06:00–07:00 (five pairs), 0.880 of the wall time.
//! Below [`MEMO_MIN_STOPS`] stops it is not used: on the full day's 17:00–17:30 (4 seats,
//! `speedup`) keeping labels for every search cost what it saved (1.028 of the wall time,
//! paired), and from 8 stops on it is even (0.992), with the same `requests.csv`.
//!
//! **Cost bound.** With fixed times and [`COST_MIN_STOPS`] stops or more, a node is cut when
//! its cost so far plus a lower bound of the delay still to come reaches the best cost found:
//! every unvisited drop-off is reached no earlier than by its direct leg from the node's stop
//! or, while its pickup is unvisited, by that pickup's leg and then the ride's shortest time
//! `t*_r` (the triangle inequality of shortest times; the second is at least the first), so
//! its delay is at least that arrival's. Every completion then costs at least the best, is
//! not strictly cheaper, and the search returns the same order. It is not one of the paper's
//! techniques (those are about deadlines), and like the dominance table it serves every
//! method. Measured with the direct leg alone (its first version): 20,000 random instances
//! of up to 13 stops (the test `the_cost_bound_changes_no_order`) take 79.9 M search nodes
//! instead of 234.4 M at arrival and 2.1 M instead of 15.2 M with the look-ahead; the paper
//! grid's `original` 1,000 × 10 Ω 300 over 06:00–08:00, 4.98 M search nodes per epoch instead
//! of 6.80 M, RTV 10.9 s instead of 13.0 s, the same `requests.csv`; paired whole runs (four
//! pairs, medians) 0.942 of the wall time there and 0.983 on the full day's 17:30–18:00
//! (five pairs, the same `requests.csv`). Counting through the pickup (a later session): the
//! test takes 77.4 M and 1.89 M nodes instead of 79.9 M and 2.1 M; the three `original`
//! 10-seat Ω 300 cells of the paper grid over 06:00–12:00, 5.40 / 9.66 / 11.83 M search nodes
//! per epoch instead of 5.49 / 10.00 / 12.23 M, with the same `requests.csv`; paired whole
//! runs of 08:00–08:30 of the 3,000-vehicle cell (six pairs) 0.977 of the wall time.
//!
//! A node tries only the stops that are ready (unvisited, and a drop-off only once its
//! pickup is visited), kept as a bit mask and walked lowest bit first, the same order as a
//! scan of every stop: 0.948 of the wall time of the same `original` hour (paired, five
//! pairs), the same `requests.csv`. Tried and dropped: seeding the cost bound of searches of
//! 9 or more stops with the cost of a cheapest-insertion order (exact with the bound one
//! millisecond above it): 1.057 of the wall time, 1.051 from 11 stops; the dominance table
//! from 6 stops for searches without the look-ahead (1.008, within the noise).
//!
//! **One search per vehicle in the RV step** ([`search_each`], a later session). The RV step
//! plans each vehicle with each of its candidate requests alone: stop lists that share the
//! vehicle's passengers' drop-offs (indices `0..m`) and end in one request's pickup `m` and
//! drop-off `m + 1`. Each of those searches tries, at every node before its pickup, the
//! drop-offs first and its pickup last, so its nodes over the drop-offs alone form the same
//! tree in every one of them (same stops, times, costs). The shared search walks that tree
//! once; at each of its nodes each request still alive tries its pickup and searches on
//! alone. A request is left out below a node only by its own deadline checks, best cost and
//! cost bound, and a dominance label over the drop-offs alone holds for every request (the
//! earlier node's completions were searched for each request, or that request was already
//! out there for one of those reasons), so each request gets the order its own search
//! returns. Each request's search numbers its labels apart, files them with a salt of its
//! own (its place in the walk: the requests number their stops alike, and without it their
//! labels took each other's slots one for one), and starts from the legs the shared walk has
//! asked. The shared stops may include requests' pickups and drop-offs too (trips that
//! extend one trip by one request each); the RTV step does not use that, since wired in
//! twice it took more of RTV's time than it saved (docs/results.md). Measured: 3,000
//! random vehicles of 0–9 passengers with 1–12 requests, the lists sharing 0–2 of them (the
//! test `the_shared_search_returns_each_requests_order`), take 25.17 M search nodes instead
//! of 26.88 M at arrival and 0.324 M instead of 0.447 M with the look-ahead (34.7 M at
//! arrival before the salt); on the real state of `crates/sim/tests/rv_shared.rs` (the
//! `original` 1,000 × 10 Ω 300 cell at 08:06, 22,559 checks) 0.669 M instead of 0.949 M
//! at arrival and 0.138 M instead of 0.179 M with the look-ahead, every edge the same.
//! Starting each request's legs from the walk's: 8.38 M legs asked instead of 12.46 M over
//! 08:00–08:15 of that cell (one thread). In the paper grid's three `original` 10-seat Ω 300
//! rows, with the same `requests.csv`, the RV step took 0.70–0.78 of its time with 1,000
//! vehicles and 0.81–0.92 with 2,000 and 3,000 (runs before and after on a drifting host).
//! The full day's `speedup` runs its RV step partitioned into work packages, which plan each
//! pair alone, so the shared search does not run there (`partition.rs`).
//!
//! Tried and dropped for searches of 8 stops or more (08:00–08:20 of the `original`
//! 3,000-vehicle cell, the same `requests.csv`): a feasibility pass first (depth-first to the
//! first feasible order with time-only dominance labels, then the cheapest search seeded
//! with its cost), 6.06 M search nodes per epoch against 5.85 M, since time-only labels cut
//! the infeasible searches barely (116.7 M against 118.0 M nodes); and trying ready stops by
//! deadline instead of index, 194 M and 127 M nodes in feasible and infeasible searches
//! against 178 M and 118 M.

use super::{delay, first_leg, leg, Spec, MAX_STOPS};
use crate::config::Pruning;
use crate::snapshot::VehicleState;
use ridepool_network::{Seconds, Times};
use std::cell::RefCell;

thread_local! {
    /// Each thread's leg table, reused by its searches (one allocation per thread, not per
    /// search: the RTV step runs millions of searches an hour at the peak).
    static LEGS: RefCell<Vec<i64>> = const { RefCell::new(Vec::new()) };
    /// Each thread's dominance table, reused by its searches likewise.
    static MEMO: RefCell<Memo> = RefCell::new(Memo::new());
}

/// Searches of fewer stops run without the dominance table: their trees are small, and
/// keeping labels cost about what it saved (see the module docs).
const MEMO_MIN_STOPS: usize = 8;

/// Searches of fewer stops run without the cost bound ([`Dfs::delay_bound`]): on the full
/// day's 17:30–18:00 (4 seats) it from 6 stops was even with from 8 (1.007 of the wall
/// time, paired), and on the `original` 10-seat cell from 4, 6 or 10 stops no better.
const COST_MIN_STOPS: usize = 8;

/// Slots of the dominance table (a power of two).
const MEMO_SLOTS: usize = 1 << 12;

/// One remembered partial order: its visited set and last stop (the key), its arrival time
/// at that stop and its cost so far, in ms, and the search it belongs to.
#[derive(Clone, Copy, Default)]
struct Label {
    search: u32,
    visited: u32,
    last: u8,
    time: i64,
    cost: i64,
}

/// The dominance table: direct-mapped by (visited set, last stop), a newer label replacing an
/// older one in its slot. Losing a label loses only a cut, never an answer. Labels of earlier
/// searches are told apart by the search number, so the table is never cleared.
pub(crate) struct Memo {
    slots: Vec<Label>,
    /// The search whose labels match.
    search: u32,
    /// The last number given to a search (never given again before the table is cleared).
    issued: u32,
    /// The current search's salt (see [`Memo::slot`]).
    salt: u32,
}

impl Memo {
    fn new() -> Self {
        Memo {
            slots: vec![Label::default(); MEMO_SLOTS],
            search: 0,
            issued: 0,
            salt: 0,
        }
    }

    /// Starts a new search: every label in the table becomes stale. Returns the search's
    /// number (for [`Memo::resume`]).
    fn begin(&mut self) -> u32 {
        self.issued = self.issued.wrapping_add(1);
        if self.issued == 0 {
            // After 2^32 searches a stale label could match again: clear them once.
            self.slots.fill(Label::default());
            self.issued = 1;
        }
        self.search = self.issued;
        self.salt = 0;
        self.search
    }

    /// Goes on with search `search` (a number [`Memo::begin`] gave), whose labels go with
    /// salt `salt` (see [`Memo::slot`]): its labels match again, the others' do not.
    fn resume(&mut self, search: u32, salt: u32) {
        self.search = search;
        self.salt = salt;
    }

    #[inline(always)]
    fn slot(salt: u32, visited: u32, last: usize) -> usize {
        // The salt is part of the key: the searches of one shared walk ([`search_each`])
        // run side by side with the same stop numbering, and would otherwise take each
        // other's slots label for label. It is their place in the walk (0 for every other
        // search), not their number, so that where a label goes, and so which labels a
        // search keeps, does not depend on the searches its thread ran before.
        let key = (u64::from(salt) << 37) ^ ((u64::from(visited) << 5) | last as u64);
        (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - MEMO_SLOTS.trailing_zeros())) as usize
    }

    /// Whether an order of this search that reached `last` having visited `visited` got
    /// there no later and no dearer; if not, this label is remembered in its place.
    #[inline(always)]
    fn dominated(&mut self, visited: u32, last: usize, time: i64, cost: i64) -> bool {
        let l = &mut self.slots[Self::slot(self.salt, visited, last)];
        if l.search == self.search
            && l.visited == visited
            && usize::from(l.last) == last
            && l.time <= time
            && l.cost <= cost
        {
            return true;
        }
        *l = Label {
            search: self.search,
            visited,
            last: last as u8,
            time,
            cost,
        };
        false
    }
}

/// What a search writes into: its leg table and, with fixed times, the dominance table.
struct Tables<'t> {
    legs: &'t mut [i64],
    memo: Option<&'t mut Memo>,
}

/// Which of its exact shortcuts a search takes (all of them, [`Variant::FULL`], except in
/// the tests that show each changes no order).
#[derive(Clone, Copy, Debug)]
struct Variant {
    /// The look-ahead first checks a drop-off through its unvisited pickup.
    through_pickups: bool,
    /// The cost bound ([`Dfs::delay_bound`]), with fixed times and
    /// [`COST_MIN_STOPS`] stops or more.
    cost_bound: bool,
}

impl Variant {
    const FULL: Variant = Variant {
        through_pickups: true,
        cost_bound: true,
    };
}

/// The seats taken after stop `s` with `load` taken before.
#[inline(always)]
fn load_after(s: &Spec, load: u32) -> u32 {
    if s.pickup {
        load + u32::from(s.seats)
    } else {
        load - u32::from(s.seats)
    }
}

/// The stops of `specs` that `keep` keeps, as a bit mask.
fn mask(specs: &[Spec], keep: impl Fn(&Spec) -> bool) -> u32 {
    specs
        .iter()
        .enumerate()
        .filter(|(_, s)| keep(s))
        .fold(0, |m, (j, _)| m | 1 << j)
}

/// `Dfs::legs` entry of a leg not yet asked (also the insertion heuristic's).
pub(super) const UNKNOWN: i64 = -1;

struct Dfs<'a> {
    times: &'a Times<'a>,
    specs: &'a [Spec],
    /// The vehicle: leg origin index `specs.len()`.
    v: &'a VehicleState,
    /// Travel time in ms from origin `i` (a stop, or the start) to stop `j` at `i * n + j`.
    legs: &'a mut [i64],
    /// Fixed times: a leg's time does not depend on when it departs.
    fixed: bool,
    /// The metric key each `legs` entry was asked for (hourly times only).
    keys: Vec<u8>,
    /// Lower bounds (lower metric) in ms, same layout; used with hourly times only.
    bounds: Vec<i64>,
    cap: u32,
    look_ahead: bool,
    /// Whether the look-ahead first checks a drop-off through its unvisited pickup (always,
    /// except in the test that shows it changes nothing).
    through_pickups: bool,
    /// The dominance table, with fixed times (see the module docs).
    memo: Option<&'a mut Memo>,
    /// Per stop, the stops it makes ready (a pickup: its drop-off).
    unlocks: [u32; MAX_STOPS],
    /// The drop-offs, as a bit mask (with the cost bound only).
    dropoffs: u32,
    /// Whether a node whose cost plus [`Dfs::delay_bound`] reaches the best is cut.
    cost_bound: bool,
    best: i64,
    best_order: [u8; MAX_STOPS],
    cur: [u8; MAX_STOPS],
    found: bool,
    nodes: u64,
    /// Legs asked of the travel times so far (with fixed times).
    asked: u32,
}

impl Dfs<'_> {
    /// Travel time from origin `from` (stop index, or `specs.len()` for the start) to stop
    /// `to`, departing at `depart`.
    #[inline(always)]
    fn leg(&mut self, from: usize, to: usize, depart: Seconds) -> Seconds {
        let k = from * self.specs.len() + to;
        if self.fixed {
            if self.legs[k] == UNKNOWN {
                self.legs[k] = self.ask(from, to, depart).millis();
                self.asked += 1;
            }
            return Seconds::from_millis(self.legs[k]);
        }
        let key = if from == self.specs.len() {
            0
        } else {
            self.times.metric_key(depart)
        };
        if self.legs[k] == UNKNOWN || self.keys[k] != key {
            self.legs[k] = self.ask(from, to, depart).millis();
            self.keys[k] = key;
        }
        Seconds::from_millis(self.legs[k])
    }

    /// The leg rule's time, asked of the travel times.
    #[cold]
    fn ask(&self, from: usize, to: usize, depart: Seconds) -> Seconds {
        let b = self.specs[to].node;
        if from == self.specs.len() {
            first_leg(self.times, self.v, b)
        } else {
            leg(self.times, self.specs[from].node, b, depart)
        }
    }

    /// A lower bound of the time from origin `from`, at `depart`, to stop `to` by any
    /// completion.
    #[inline(always)]
    fn bound(&mut self, from: usize, to: usize, depart: Seconds) -> Seconds {
        if self.fixed {
            return self.leg(from, to, depart);
        }
        let k = from * self.specs.len() + to;
        if self.bounds[k] == UNKNOWN {
            let a = self.specs.get(from).map_or(self.v.node, |s| s.node);
            self.bounds[k] = self.times.lower().tt(a, self.specs[to].node).millis();
        }
        Seconds::from_millis(self.bounds[k])
    }

    /// Searches on from stop `at` (or the start), reached at `time` with `load` seats taken,
    /// having visited `visited` at `cost`; `ready` holds the unvisited stops whose pickup, if
    /// any, is visited (the only ones that may come next).
    fn go(
        &mut self,
        depth: usize,
        at: usize,
        time: Seconds,
        load: u32,
        (visited, ready): (u32, u32),
        cost: i64,
    ) {
        let n = self.specs.len();
        if depth == n {
            if cost < self.best {
                self.best = cost;
                self.best_order = self.cur;
                self.found = true;
            }
            return;
        }
        // The stops through their own reference (not `self`'s), so that a stop is read in
        // place while `self` is borrowed mutably, instead of copied whole.
        let specs = self.specs;
        // The ready stops in index order (lowest bit first), as the enumeration goes.
        let mut rest = ready;
        while rest != 0 {
            let i = rest.trailing_zeros() as usize;
            let bit = 1u32 << i;
            rest &= !bit;
            let Some((t, c)) = self.arrive(at, i, time, load, cost) else {
                continue;
            };
            if c >= self.best {
                continue;
            }
            let next = visited | bit;
            if self.dominated(depth, next, i, (t, c)) {
                continue;
            }
            if self.look_ahead && !self.lookahead(i, t, next) {
                continue;
            }
            if self.bound_reaches_best(i, t, next, c) {
                continue;
            }
            self.cur[depth] = i as u8;
            let l = load_after(&specs[i], load);
            let ready = (ready & !bit) | self.unlocks[i];
            self.go(depth + 1, i, t, l, (next, ready), c);
        }
    }

    /// Stop `i` tried next from origin `at`, left at `time` with `load` seats taken and
    /// `cost` so far (a search node): its arrival time and the cost there, or `None` where
    /// the seats or its deadline rule it out.
    #[inline(always)]
    fn arrive(
        &mut self,
        at: usize,
        i: usize,
        time: Seconds,
        load: u32,
        cost: i64,
    ) -> Option<(Seconds, i64)> {
        let specs = self.specs;
        let s = &specs[i];
        if s.pickup && load + u32::from(s.seats) > self.cap {
            return None;
        }
        self.nodes += 1;
        let t = time + self.leg(at, i, time);
        if t > s.deadline {
            return None;
        }
        let c = if s.pickup {
            cost
        } else {
            cost + delay(t, s.ideal).millis()
        };
        Some((t, c))
    }

    /// Whether the dominance table cuts an order that reached stop `last` at `t` and cost
    /// `c` having visited `visited` (never at the first stop), remembering it if not.
    #[inline(always)]
    fn dominated(
        &mut self,
        depth: usize,
        visited: u32,
        last: usize,
        (t, c): (Seconds, i64),
    ) -> bool {
        depth > 0
            && self
                .memo
                .as_deref_mut()
                .is_some_and(|memo| memo.dominated(visited, last, t.millis(), c))
    }

    /// Whether the cost bound cuts a node at stop `at`, reached at `t` and cost `c` having
    /// visited `visited`: with the bound on and a best found, `c` plus the delay still to
    /// come reaches it.
    #[inline(always)]
    fn bound_reaches_best(&mut self, at: usize, t: Seconds, visited: u32, c: i64) -> bool {
        self.cost_bound && self.best < i64::MAX && c + self.delay_bound(at, t, visited) >= self.best
    }

    /// A lower bound of the delay still to come after reaching stop `at` at `t` having
    /// visited `visited`: every unvisited drop-off is reached no earlier than by its direct
    /// leg from here, or, while its pickup is unvisited, by the pickup's leg and the ride's
    /// shortest time after it (the triangle inequality of shortest times).
    #[inline(always)]
    fn delay_bound(&mut self, at: usize, t: Seconds, visited: u32) -> i64 {
        self.delay_bound_over(at, t, visited, self.dropoffs)
    }

    /// [`Dfs::delay_bound`]'s sum over the drop-offs of `mask` only.
    #[inline(always)]
    fn delay_bound_over(&mut self, at: usize, t: Seconds, visited: u32, mask: u32) -> i64 {
        let specs = self.specs;
        let mut rest = mask & !visited;
        let mut sum = 0;
        while rest != 0 {
            let j = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            let s = &specs[j];
            let arrive = if visited & s.requires != s.requires {
                // Its pickup is still to come: no earlier than by that pickup's leg and the
                // ride from there.
                let p = s.requires.trailing_zeros() as usize;
                t + self.bound(at, p, t) + specs[p].direct
            } else {
                t + self.bound(at, j, t)
            };
            sum += delay(arrive, s.ideal).millis();
        }
        sum
    }

    /// Whether the bound from origin `from` to stop `to` has been asked in this search.
    #[inline(always)]
    fn knows_bound(&self, from: usize, to: usize) -> bool {
        let k = from * self.specs.len() + to;
        if self.fixed {
            self.legs[k] != UNKNOWN
        } else {
            self.bounds[k] != UNKNOWN
        }
    }

    /// Every unvisited stop checked against a lower bound of its arrival time.
    ///
    /// A drop-off whose pickup is unvisited is first checked through that pickup: the bounds
    /// are shortest times of one metric, so `bound(at, j) ≤ bound(at, p) + bound(p, j)`, and
    /// when that sum already makes the deadline the drop-off passes without its own bound
    /// being asked. The answer is the same; what it saves is asking the vehicle's far legs
    /// (from the vehicle to a new request's destination), which for a backend of costly
    /// queries means a full label where the pickup's leg needs only a pruned one.
    #[inline(always)]
    fn lookahead(&mut self, at: usize, t: Seconds, visited: u32) -> bool {
        self.lookahead_from(at, t, visited, 0)
    }

    /// [`Dfs::lookahead`] over the stops from `first` on only.
    #[inline(always)]
    fn lookahead_from(&mut self, at: usize, t: Seconds, visited: u32, first: usize) -> bool {
        let specs = self.specs;
        for (j, s) in specs.iter().enumerate().skip(first) {
            if visited & (1 << j) != 0 {
                continue;
            }
            if self.through_pickups
                && visited & s.requires != s.requires
                && !self.knows_bound(at, j)
            {
                // The pickup comes before its drop-off in `specs`, so it was checked above.
                let p = s.requires.trailing_zeros() as usize;
                let through = t + self.bound(at, p, t) + self.bound(p, j, t);
                if through <= s.deadline {
                    continue;
                }
            }
            let arrive = t + self.bound(at, j, t);
            if arrive > s.deadline {
                return false;
            }
            if s.pickup && arrive + s.direct > s.dropoff_deadline {
                return false;
            }
        }
        true
    }
}

/// The cheapest feasible order of `specs` for `v`, as indices into `specs` (the first
/// `specs.len()` entries).
pub(crate) fn search(
    times: &Times<'_>,
    v: &VehicleState,
    specs: &[Spec],
    pruning: Pruning,
    nodes: &mut u64,
) -> Option<[u8; MAX_STOPS]> {
    let size = (specs.len() + 1) * specs.len();
    // The dominance cut needs fixed times (see the module docs) and pays only on searches
    // of `MEMO_MIN_STOPS` stops or more.
    let dominance = times.is_fixed() && specs.len() >= MEMO_MIN_STOPS;
    LEGS.with(|legs| {
        MEMO.with(
            |memo| match (legs.try_borrow_mut(), memo.try_borrow_mut()) {
                (Ok(mut legs), Ok(mut memo)) => {
                    legs.clear();
                    legs.resize(size, UNKNOWN);
                    let tables = Tables {
                        legs: &mut legs,
                        memo: dominance.then_some(&mut *memo),
                    };
                    search_with(times, v, specs, pruning, nodes, tables, Variant::FULL)
                }
                // A search inside a search on this thread (none today): tables of its own.
                _ => {
                    let mut own = Memo::new();
                    let tables = Tables {
                        legs: &mut vec![UNKNOWN; size],
                        memo: dominance.then_some(&mut own),
                    };
                    search_with(times, v, specs, pruning, nodes, tables, Variant::FULL)
                }
            },
        )
    })
}

fn search_with(
    times: &Times<'_>,
    v: &VehicleState,
    specs: &[Spec],
    pruning: Pruning,
    nodes: &mut u64,
    tables: Tables<'_>,
    variant: Variant,
) -> Option<[u8; MAX_STOPS]> {
    let Tables { legs, mut memo } = tables;
    if let Some(m) = memo.as_deref_mut() {
        m.begin();
    }
    let mut d = Dfs::new(times, v, specs, pruning, (legs, memo), variant);
    let n = specs.len();
    // The look-ahead also applies to the start state.
    let start_ok = !d.look_ahead || d.lookahead(n, v.time, 0);
    if start_ok {
        let ready = d.ready_at_start();
        d.go(0, n, v.time, v.load(), (0, ready), 0);
    }
    *nodes += d.nodes;
    d.found.then_some(d.best_order)
}

impl<'a> Dfs<'a> {
    /// A search of `specs` for `v` writing into `legs` (and `memo`), not yet started. Inlined
    /// and built as one expression, so that the search is built in its caller's frame
    /// rather than copied there (the copy was 1.6 % of RTV's instructions over 17:30–17:33
    /// of the full day, callgrind).
    #[inline(always)]
    fn new(
        times: &'a Times<'a>,
        v: &'a VehicleState,
        specs: &'a [Spec],
        pruning: Pruning,
        (legs, memo): (&'a mut [i64], Option<&'a mut Memo>),
        variant: Variant,
    ) -> Self {
        let n = specs.len();
        let cost_bound = variant.cost_bound && times.is_fixed() && n >= COST_MIN_STOPS;
        let mut unlocks = [0; MAX_STOPS];
        for (j, s) in specs.iter().enumerate() {
            if s.requires != 0 {
                // A drop-off waits for one stop, its pickup.
                debug_assert_eq!(s.requires.count_ones(), 1);
                unlocks[s.requires.trailing_zeros() as usize] |= 1 << j;
            }
        }
        Dfs {
            times,
            specs,
            v,
            legs,
            fixed: times.is_fixed(),
            keys: if times.is_fixed() {
                Vec::new()
            } else {
                vec![0; (n + 1) * n]
            },
            bounds: if times.is_fixed() {
                Vec::new()
            } else {
                vec![UNKNOWN; (n + 1) * n]
            },
            cap: u32::from(v.capacity),
            look_ahead: pruning == Pruning::LookAhead,
            through_pickups: variant.through_pickups,
            memo,
            unlocks,
            dropoffs: if cost_bound {
                mask(specs, |s| !s.pickup)
            } else {
                0
            },
            cost_bound,
            best: i64::MAX,
            best_order: [0; MAX_STOPS],
            cur: [0; MAX_STOPS],
            found: false,
            nodes: 0,
            asked: 0,
        }
    }

    /// The stops that may come first: those that wait for no other.
    fn ready_at_start(&self) -> u32 {
        mask(self.specs, |s| s.requires == 0)
    }
}

/// The orders [`search`] returns for each stop list of `each`, in one search.
///
/// Every list has the same first `m` stops (the shared stops: one vehicle's passengers'
/// drop-offs, and possibly the pickups and drop-offs of requests the lists share) and then
/// one request's pickup and drop-off: the RV step's checks of a vehicle with each candidate
/// request alone (trips that extend one trip by one request each have this form too; the RTV
/// step does not use it: it did not pay there). Each of those searches, at every node before
/// its last request's pickup, tries the shared stops first (their indices are lower) and
/// that pickup last, so its nodes over the shared stops form the same tree in every one (the
/// same stops, times and costs). Here that tree is walked once ([`Each::go`]), and at every
/// node of it each request still alive there tries its pickup next, as its own search would
/// after the shared stops, and searches on alone ([`Dfs::go`]). For each request the orders come in
/// the order of its own search; every cut is one that search makes or one valid for it (a
/// request is left out below a node by its own deadlines, best cost and cost bound; a
/// dominance label over the shared stops holds for every request), so each returns the order
/// its own search returns. Fixed times only.
pub(crate) fn search_each(
    times: &Times<'_>,
    v: &VehicleState,
    each: &[Vec<Spec>],
    pruning: Pruning,
    nodes: &mut u64,
) -> Vec<Option<[u8; MAX_STOPS]>> {
    let Some(first) = each.first() else {
        return Vec::new();
    };
    let n = first.len();
    debug_assert!(times.is_fixed() && n >= 2);
    debug_assert!(each.iter().all(|e| e.len() == n && e[n - 2].pickup));
    let m = n - 2;
    let dominance = n >= MEMO_MIN_STOPS;
    let mut own = None;
    MEMO.with(|cell| {
        let mut borrowed = cell.try_borrow_mut();
        let mut memo: Option<&mut Memo> = match (&mut borrowed, dominance) {
            (_, false) => None,
            (Ok(memo), true) => Some(&mut **memo),
            (Err(_), true) => Some(own.insert(Memo::new())),
        };
        let mut legs: Vec<Vec<i64>> = each.iter().map(|_| vec![UNKNOWN; (n + 1) * n]).collect();
        let mut base_legs = vec![UNKNOWN; (m + 1) * m];
        let variant = Variant::FULL;
        let prefix = memo.as_deref_mut().map_or(0, Memo::begin);
        let mut requests: Vec<Dfs<'_>> = Vec::with_capacity(each.len());
        let mut searches = Vec::with_capacity(each.len());
        for (specs, legs) in each.iter().zip(legs.iter_mut()) {
            searches.push(memo.as_deref_mut().map_or(0, Memo::begin));
            requests.push(Dfs::new(times, v, specs, pruning, (legs, None), variant));
        }
        if let Some(m) = memo.as_deref_mut() {
            m.resume(prefix, 0);
        }
        let base = Dfs::new(
            times,
            v,
            &first[..m],
            pruning,
            (&mut base_legs, memo),
            variant,
        );
        let mut e = Each {
            base_dropoffs: mask(&first[..m], |s| !s.pickup),
            base,
            requests,
            seeded: vec![0; searches.len()],
            searches,
            prefix,
            alive: Vec::new(),
        };
        // The look-ahead also applies to the start state, each request's as its own.
        for (k, r) in e.requests.iter_mut().enumerate() {
            if !r.look_ahead || r.lookahead(n, v.time, 0) {
                e.alive.push(k as u32);
            }
        }
        let ready = e.base.ready_at_start();
        let hi = e.alive.len();
        if hi > 0 {
            e.go(0, m, v.time, v.load(), (0, ready), 0, (0, hi));
        }
        *nodes += e.base.nodes + e.requests.iter().map(|r| r.nodes).sum::<u64>();
        e.requests
            .iter()
            .map(|r| r.found.then_some(r.best_order))
            .collect()
    })
}

/// The shared walk of [`search_each`]: a search over the shared stops alone, and each
/// request's own search.
struct Each<'a> {
    /// The search over the shared stops (each list's first `m`; its start is origin `m`);
    /// it holds the dominance table while no request's search does.
    base: Dfs<'a>,
    /// Per request, its own search (stops: the shared ones, then its pickup `m` and drop-off
    /// `m + 1`; start origin `m + 2`).
    requests: Vec<Dfs<'a>>,
    /// Per request, its search's number in the dominance table.
    searches: Vec<u32>,
    /// Per request, how many legs the shared stops' search had asked when they were last
    /// copied into the request's leg table.
    seeded: Vec<u32>,
    /// The number in the dominance table of the labels over the shared stops alone.
    prefix: u32,
    /// The requests alive at each node on the current path, one range each (see [`Each::go`]).
    alive: Vec<u32>,
    /// The drop-offs among the shared stops, as a bit mask.
    base_dropoffs: u32,
}

impl Each<'_> {
    /// Copies the legs the shared stops' search knows into request `r`'s leg table (its
    /// start row is origin `m + 2` there, `m` in the shared search's own), so that its search
    /// does not ask them of the travel times again.
    fn seed(&mut self, r: usize) {
        let m = self.base.specs.len();
        let d = &mut self.requests[r];
        for from in 0..=m {
            let row = if from == m { m + 2 } else { from };
            let known = &self.base.legs[from * m..from * m + m];
            let own = &mut d.legs[row * (m + 2)..row * (m + 2) + m];
            for (o, &k) in own.iter_mut().zip(known) {
                if *o == UNKNOWN {
                    *o = k;
                }
            }
        }
        self.seeded[r] = self.base.asked;
    }
}

impl Each<'_> {
    /// Searches on from shared stop `at` (or the start, `m`), reached at `time` with `load`
    /// seats taken, having visited the shared stops `visited` at `cost`, with `ready` the
    /// shared stops that may come next, for the requests `alive[lo..hi]`: first every ready
    /// shared stop next (in index order), then each request's pickup next, as each
    /// request's own search tries them.
    #[allow(clippy::too_many_arguments)]
    fn go(
        &mut self,
        depth: usize,
        at: usize,
        time: Seconds,
        load: u32,
        (visited, ready): (u32, u32),
        cost: i64,
        (lo, hi): (usize, usize),
    ) {
        let specs = self.base.specs;
        let m = specs.len();
        let mut rest = ready;
        while rest != 0 {
            let i = rest.trailing_zeros() as usize;
            let bit = 1u32 << i;
            rest &= !bit;
            let Some((t, c)) = self.base.arrive(at, i, time, load, cost) else {
                continue;
            };
            let next = visited | bit;
            if self.base.dominated(depth, next, i, (t, c)) {
                continue;
            }
            if self.base.look_ahead && !self.base.lookahead(i, t, next) {
                continue;
            }
            // The shared drop-offs' part of every request's cost bound, asked once the first
            // request that has a best needs it (as a plain search asks its bound only then).
            let mut shared = None;
            let from = self.alive.len();
            for k in lo..hi {
                let r = self.alive[k];
                let d = &mut self.requests[r as usize];
                if c >= d.best {
                    continue;
                }
                if d.look_ahead && !d.lookahead_from(i, t, next, m) {
                    continue;
                }
                if d.cost_bound && d.best < i64::MAX {
                    let shared = *shared.get_or_insert_with(|| {
                        self.base.delay_bound_over(i, t, next, self.base_dropoffs)
                    });
                    if c + shared + d.delay_bound_over(i, t, next, 1 << (m + 1)) >= d.best {
                        continue;
                    }
                }
                self.alive.push(r);
            }
            let to = self.alive.len();
            if to > from {
                self.base.cur[depth] = i as u8;
                let l = load_after(&specs[i], load);
                let ready = (ready & !bit) | self.base.unlocks[i];
                self.go(depth + 1, i, t, l, (next, ready), c, (from, to));
            }
            self.alive.truncate(from);
        }
        // Then each request's pickup, and its own search from there.
        let start = if at == m { m + 2 } else { at };
        for k in lo..hi {
            let r = self.alive[k] as usize;
            self.pickup_next(r, depth, (start, time, load), (visited, ready), cost);
        }
    }

    /// Request `r`'s own search at this node tries its pickup (stop `m`) next and, if it
    /// passes, searches on.
    fn pickup_next(
        &mut self,
        r: usize,
        depth: usize,
        (at, time, load): (usize, Seconds, u32),
        (visited, ready): (u32, u32),
        cost: i64,
    ) {
        let m = self.base.specs.len();
        if self.seeded[r] != self.base.asked {
            self.seed(r);
        }
        let d = &mut self.requests[r];
        let Some((t, c)) = d.arrive(at, m, time, load, cost) else {
            return;
        };
        if c >= d.best {
            return;
        }
        let next = visited | 1 << m;
        d.memo = self.base.memo.take();
        if let Some(memo) = d.memo.as_deref_mut() {
            memo.resume(self.searches[r], r as u32 + 1);
        }
        let cut = d.dominated(depth, next, m, (t, c))
            || (d.look_ahead && !d.lookahead(m, t, next))
            || d.bound_reaches_best(m, t, next, c);
        if !cut {
            d.cur[..depth].copy_from_slice(&self.base.cur[..depth]);
            d.cur[depth] = m as u8;
            let l = load_after(&d.specs[m], load);
            let ready = (ready & !(1 << m)) | d.unlocks[m];
            d.go(depth + 1, m, t, l, (next, ready), c);
        }
        let mut memo = d.memo.take();
        if let Some(memo) = memo.as_deref_mut() {
            memo.resume(self.prefix, 0);
        }
        self.base.memo = memo;
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::snapshot::{Passenger, PoolRequest, VehicleId};
    use ridepool_demand::RequestId;
    use ridepool_network::oracle::{self, Backend};
    use ridepool_network::{import, NodeId};
    use std::sync::Arc;

    pub(crate) struct Lcg(pub(crate) u64);
    impl Lcg {
        pub(crate) fn below(&mut self, n: u64) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 33) % n.max(1)
        }
    }

    /// The grid every test searches on.
    pub(crate) fn grid() -> Arc<dyn ridepool_network::TravelTimeOracle> {
        let (net, _) = import::load(
            "grid:7x7,block=120,speed=6,oneway=alternating,seed=4",
            &Default::default(),
        )
        .expect("grid");
        oracle::build(Arc::new(net), Backend::Matrix)
    }

    /// Instance `i`: a vehicle of 1..=`max_cap` seats with fewer than `max_onboard`
    /// passengers and 1..=`max_reqs` requests, under tight to loose limits (by `i`), with
    /// `direct` exact for even `i` and below the shortest time for odd `i` (still a lower
    /// bound of the ride, as the look-ahead needs, so that the check through the pickup
    /// sometimes fails and the drop-off's own bound decides).
    pub(crate) fn instance(
        o: &dyn ridepool_network::TravelTimeOracle,
        rng: &mut Lcg,
        i: usize,
        (max_onboard, max_reqs, max_cap): (u64, u64, u64),
    ) -> (VehicleState, Vec<PoolRequest>) {
        let n = o.network().num_nodes() as u64;
        let now = Seconds::new(10_000);
        let (omega, delta) = [(120, 240), (300, 600), (600, 1200)][i % 3];
        let node = NodeId(rng.below(n) as u32);
        let time = now + Seconds::new(rng.below(20) as i64);
        let onboard = (0..rng.below(max_onboard))
            .map(|j| {
                let d = NodeId(rng.below(n) as u32);
                let direct = o.tt(node, d);
                Passenger {
                    request: RequestId(100 + j as u32),
                    destination: d,
                    deadline: time + direct + Seconds::new(rng.below(400) as i64),
                    ideal_dropoff: time + direct - Seconds::new(rng.below(60) as i64),
                    seats: 1,
                }
            })
            .collect();
        let v = VehicleState {
            id: VehicleId(0),
            node,
            time,
            capacity: 1 + rng.below(max_cap) as u8,
            onboard,
            assigned: Vec::new(),
            rebalancing: false,
            rebalance_target: None,
            heading: None,
            planned: Vec::new(),
        };
        let reqs = (0..1 + rng.below(max_reqs))
            .map(|k| {
                let origin = NodeId(rng.below(n) as u32);
                let destination = NodeId(rng.below(n) as u32);
                let t = now - Seconds::new(rng.below(omega / 2) as i64);
                let tt = o.tt(origin, destination);
                let direct = if i % 2 == 0 {
                    tt
                } else {
                    tt - Seconds::new(rng.below(tt.millis() as u64 / 1000 + 1) as i64)
                };
                PoolRequest {
                    id: RequestId(k as u32),
                    origin,
                    destination,
                    time: t,
                    direct,
                    pickup_deadline: t + Seconds::new(omega as i64),
                    dropoff_deadline: t + direct + Seconds::new(delta as i64),
                    seats: 1,
                    assigned_to: None,
                }
            })
            .collect();
        (v, reqs)
    }

    /// The look-ahead's check of a drop-off through its unvisited pickup returns what the
    /// drop-off's own bound would: on 20,000 random instances (vehicles with 0–2 passengers,
    /// 1–3 requests, tight to loose limits, `direct` exact or below) the search finds the same order with the same
    /// number of search nodes with and without it, and without it asks more legs.
    #[test]
    fn checking_drop_offs_through_their_pickups_changes_nothing() {
        let o = grid();
        let times = Times::fixed(o.as_ref());
        let mut rng = Lcg(17);
        let (mut asked_with, mut asked_without, mut feasible) = (0usize, 0usize, 0usize);
        for i in 0..20_000 {
            let (v, reqs) = instance(o.as_ref(), &mut rng, i, (3, 3, 4));
            let refs: Vec<&PoolRequest> = reqs.iter().collect();
            let Some(specs) = super::super::specs(&times, &v, &refs) else {
                continue;
            };
            let size = (specs.len() + 1) * specs.len();
            let run = |through: bool| {
                let (mut legs, mut nodes) = (vec![UNKNOWN; size], 0);
                let tables = Tables {
                    legs: &mut legs,
                    memo: None,
                };
                let order = search_with(
                    &times,
                    &v,
                    &specs,
                    Pruning::LookAhead,
                    &mut nodes,
                    tables,
                    Variant {
                        through_pickups: through,
                        cost_bound: false,
                    },
                );
                let asked = legs.iter().filter(|&&l| l != UNKNOWN).count();
                (order.map(|o| o[..specs.len()].to_vec()), nodes, asked)
            };
            let (with, without) = (run(true), run(false));
            assert_eq!((&with.0, with.1), (&without.0, without.1), "instance {i}");
            asked_with += with.2;
            asked_without += without.2;
            feasible += usize::from(with.0.is_some());
        }
        assert!(feasible > 2_000 && feasible < 18_000, "{feasible} feasible");
        assert!(
            asked_with < asked_without,
            "legs asked: {asked_with} vs {asked_without}"
        );
    }

    /// One search of `specs` for `v` with fresh legs and the given dominance table and
    /// shortcuts: its order and its search nodes.
    fn search_once(
        times: &Times<'_>,
        (v, specs): (&VehicleState, &[Spec]),
        pruning: Pruning,
        memo: Option<&mut Memo>,
        variant: Variant,
    ) -> (Option<Vec<u8>>, u64) {
        let (mut legs, mut n) = (vec![UNKNOWN; (specs.len() + 1) * specs.len()], 0);
        let tables = Tables {
            legs: &mut legs,
            memo,
        };
        let order = search_with(times, v, specs, pruning, &mut n, tables, variant);
        (order.map(|o| o[..specs.len()].to_vec()), n)
    }

    /// 20,000 random instances of up to 13 stops (0–3 passengers, 1–5 requests, 1–10 seats)
    /// from `seed`, each searched with both deadline checks by `run(with, …)`, with a
    /// shortcut and without it. Asserts the same order and never more search nodes with it;
    /// returns per check (at arrival, look-ahead) the search nodes `[with, without]` and
    /// the feasible instances.
    fn with_and_without(
        seed: u64,
        mut run: impl FnMut(
            bool,
            &Times<'_>,
            (&VehicleState, &[Spec]),
            Pruning,
        ) -> (Option<Vec<u8>>, u64),
    ) -> ([[u64; 2]; 2], [usize; 2]) {
        let o = grid();
        let times = Times::fixed(o.as_ref());
        let mut rng = Lcg(seed);
        let mut feasible = [0usize; 2];
        let mut nodes = [[0u64; 2]; 2];
        for i in 0..20_000 {
            let (v, reqs) = instance(o.as_ref(), &mut rng, i, (4, 5, 10));
            let refs: Vec<&PoolRequest> = reqs.iter().collect();
            let Some(specs) = super::super::specs(&times, &v, &refs) else {
                continue;
            };
            for (p, pruning) in [Pruning::AtArrival, Pruning::LookAhead]
                .into_iter()
                .enumerate()
            {
                let with = run(true, &times, (&v, &specs), pruning);
                let without = run(false, &times, (&v, &specs), pruning);
                assert_eq!(with.0, without.0, "instance {i}, {pruning:?}");
                assert!(
                    with.1 <= without.1,
                    "instance {i}, {pruning:?}: {with:?} {without:?}"
                );
                nodes[p][0] += with.1;
                nodes[p][1] += without.1;
                feasible[p] += usize::from(with.0.is_some());
            }
        }
        (nodes, feasible)
    }

    /// The dominance cut returns the same order as the search without it, never with more
    /// search nodes: on 20,000 random instances of up to 13 stops (0–3 passengers, 1–5
    /// requests, 1–10 seats), with both deadline checks, one dominance table shared by every
    /// search (as a thread's is, so labels of earlier searches must not match). Overall it
    /// saves nodes with either check.
    #[test]
    fn the_dominance_cut_changes_no_order() {
        let mut memo = Memo::new();
        let variant = Variant {
            cost_bound: false,
            ..Variant::FULL
        };
        let (nodes, feasible) = with_and_without(29, |with, times, search, pruning| {
            let memo = if with { Some(&mut memo) } else { None };
            search_once(times, search, pruning, memo, variant)
        });
        assert_eq!(feasible[0], feasible[1]);
        assert!(
            feasible[0] > 2_000 && feasible[0] < 18_000,
            "{feasible:?} feasible"
        );
        for [with, without] in nodes {
            assert!(
                with < without,
                "search nodes: {with} with the cut, {without} without"
            );
        }
        eprintln!("search nodes (at arrival, look-ahead): {nodes:?}; feasible {feasible:?}");
    }

    /// The cost bound changes no order: 20,000 random instances of up to 13 stops, with both
    /// deadline checks, give the same order with and without it, never with more search
    /// nodes, and with fewer overall. Fails with the bound also counting the visited
    /// drop-offs, or with 60 s added to a drop-off counted through its pickup (temporary
    /// mutations). The node counts are printed with `--nocapture`.
    #[test]
    fn the_cost_bound_changes_no_order() {
        let (nodes, feasible) = with_and_without(31, |with, times, search, pruning| {
            let variant = Variant {
                cost_bound: with,
                ..Variant::FULL
            };
            search_once(times, search, pruning, None, variant)
        });
        let feasible = feasible[0];
        assert!(feasible > 2_000 && feasible < 18_000, "{feasible} feasible");
        for [with, without] in nodes {
            assert!(
                with < without,
                "search nodes: {with} with the bound, {without} without"
            );
        }
        eprintln!(
            "search nodes with and without the cost bound (at arrival, look-ahead): {nodes:?}"
        );
    }
}

#[cfg(test)]
mod each_tests {
    use super::tests::{grid, instance, Lcg};
    use super::*;
    use crate::snapshot::PoolRequest;

    /// One search per request of `reqs` for `v`, each as [`search`] runs it.
    fn one_by_one(
        times: &Times<'_>,
        v: &VehicleState,
        each: &[Vec<Spec>],
        pruning: Pruning,
    ) -> (Vec<Option<Vec<u8>>>, u64) {
        let mut nodes = 0;
        let orders = each
            .iter()
            .map(|specs| {
                search(times, v, specs, pruning, &mut nodes).map(|o| o[..specs.len()].to_vec())
            })
            .collect();
        (orders, nodes)
    }

    /// The shared search returns, for every request, the order its own search returns: on
    /// 3,000 random vehicles (0–9 passengers, 1–10 seats) with 1–12 requests each, the
    /// lists sharing 0–2 of them and at most 13 stops, with both deadline checks. Over all
    /// of them it spends fewer search nodes.
    #[test]
    fn the_shared_search_returns_each_requests_order() {
        let o = grid();
        let times = Times::fixed(o.as_ref());
        let mut rng = Lcg(41);
        let mut nodes = [[0u64; 2]; 2];
        let mut feasible = 0usize;
        let mut total = 0usize;
        for i in 0..3_000 {
            let (v, reqs) = instance(o.as_ref(), &mut rng, i, (10, 12, 10));
            // The lists share 0–2 requests (not all of them), as trips extending one trip do.
            let shared = (rng.below(3) as usize).min(reqs.len() - 1);
            let (common, extensions) = reqs.split_at(shared);
            let Some(each) = extensions
                .iter()
                .map(|r| {
                    let mut trip: Vec<&PoolRequest> = common.iter().collect();
                    trip.push(r);
                    super::super::specs(&times, &v, &trip).filter(|s| s.len() <= 13)
                })
                .collect::<Option<Vec<Vec<Spec>>>>()
            else {
                continue;
            };
            if v.load() > u32::from(v.capacity) {
                continue;
            }
            for (p, pruning) in [Pruning::AtArrival, Pruning::LookAhead]
                .into_iter()
                .enumerate()
            {
                let (alone, n_alone) = one_by_one(&times, &v, &each, pruning);
                let mut n_shared = 0;
                let shared: Vec<Option<Vec<u8>>> =
                    search_each(&times, &v, &each, pruning, &mut n_shared)
                        .into_iter()
                        .zip(&each)
                        .map(|(o, specs)| o.map(|o| o[..specs.len()].to_vec()))
                        .collect();
                assert_eq!(shared, alone, "instance {i}, {pruning:?}");
                nodes[p][0] += n_shared;
                nodes[p][1] += n_alone;
                feasible += alone.iter().filter(|o| o.is_some()).count();
                total += alone.len();
            }
        }
        assert!(
            feasible > total / 10 && feasible < total * 9 / 10,
            "{feasible} of {total}"
        );
        eprintln!("search nodes shared / one by one (at arrival, look-ahead): {nodes:?}");
        for [shared, alone] in nodes {
            assert!(
                shared < alone,
                "search nodes: {shared} shared, {alone} one by one"
            );
        }
    }
}
