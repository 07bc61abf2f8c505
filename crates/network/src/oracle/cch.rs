//! Customizable contraction hierarchy with elimination-tree labels: the backend for networks
//! too large for a table.
//!
//! **Structure** (the `cch` crate, a Rust port of RoutingKit validated bit-for-bit against
//! it): a nested-dissection order from the node coordinates (inertial flow), the chordal
//! supergraph it induces, and one customization of the millisecond edge times. Nested
//! dissection is what makes this work on grids, where greedy contraction (`fast_paths`) has
//! search spaces of thousands of nodes.
//!
//! **Queries.** In a CCH the upward search space of a node is exactly its chain of ancestors
//! in the elimination tree, and the chain of any two nodes agree from the root down to their
//! lowest common ancestor. So each node `v` gets a *label*: its ancestors indexed by depth
//! (root first), with the upward distance from `v` to each (`fwd`) and from each down to `v`
//! (`bwd`), found by one sweep up the chain relaxing upward arcs — no heap, no `n`-sized
//! scratch. Then
//!
//! ```text
//! tt(s, t) = min over depths k ≤ depth(lca(s, t)) of fwd_s[k] + bwd_t[k]
//! ```
//!
//! a branch-free scan over two aligned arrays (the LCA's depth is a binary search on the
//! ancestor arrays). This is exact: a shortest path has an up-down form in the hierarchy whose
//! top is a common ancestor of both ends. Labels depend only on their node, so they are
//! computed once and shared: a cache sharded by node behind read-write locks, consulted only
//! when a thread's own cache (no lock, no atomic on a hit) misses; both are bounded in bytes
//! and cleared when full. When every label fits half the budget (grids up to ~60,000 nodes
//! by default) the build computes them all, in parallel, and epochs only look them up:
//! before, label computation was 45 % of a 19,881-node grid run. Caching changes only
//! speed, never an answer. An epoch touches a few
//! thousand nodes — vehicles' positions and stops, the pool's origins and destinations — so
//! its cost follows its work, not `n²`.
//!
//! **Pruned labels for bounded queries.** Most of an epoch's labels are asked for by the
//! candidate scan: is vehicle `v` within its pickup limit (≤ Ω) of a new request's origin?
//! A label *pruned* at a bound `B` relaxes only from ancestors within `B` of its node and
//! still answers exactly every query whose time is at most `B` ([`Label`]), at a fraction of
//! the work: on the 250,000-node grid a full label relaxes 601,794 arcs, one pruned at
//! 300 s about 47× fewer (`cch_probe`). So `tt_within` and `tt_from_within` ask labels valid
//! only to their limit (rounded up to a minute, so a vehicle standing still keeps its label),
//! and `tt` and `path` use whatever labels are at hand when their sum is within the smaller
//! bound (exact), upgrading them to full ones otherwise. Together with the planner's
//! look-ahead, which no longer asks a vehicle's leg to a new request's destination when the
//! leg through its pickup already decides (the dispatch crate's exhaustive planner), a vehicle
//! that is idle or on its way to a pickup needs only a pruned label. Every answer is the
//! same; only which labels are computed changes.
//!
//! **Remembered times.** An epoch asks most pairs several times: the candidate scan asks a
//! vehicle's time to a new request's origin, its RV check asks it again, and each of its trip
//! searches asks its legs again. On the 250,000-node grid with arterials a temporary counter
//! found 220,000 of the RV checks' label queries of an epoch to be 70,000 distinct pairs, and
//! 147,000 of the trip searches' 30,000. So each thread remembers the exact times it has
//! found (a hash map by ordered rank pair, at most [`PAIR_MEMO_ENTRIES`], forgotten all at
//! once when full): a hit costs a hash lookup where a label sum scans a few hundred entries
//! (~360 ns for nearby pairs on that grid, `cch_probe`). Only exact times are remembered (a
//! pruned sum above its bound is not), so a hit is the answer the labels would give. Only
//! where chains are long (a mean of [`REMEMBER_MIN_MEAN_CHAIN`] entries or more): on
//! Manhattan's short chains a lookup cost more than the sum it saved.
//!
//! **Paths** come from the labels: the up-down chain of hierarchy arcs is recovered step by
//! step (the arc into each chain node from a lower chain node that explains its distance),
//! and each arc is unpacked into the original edge of equal weight or the lower triangle whose
//! two arcs sum to it — the crate's customization takes the minimum over exactly these. The
//! triangle of every arc and direction is found once at build time (one pass over all lower
//! triangles, in parallel), so unpacking is linear in the path; a path is a real edge
//! sequence whose time equals the query.

use super::bound::ChordBound;
use super::cells::Cells;
use super::landmarks::Landmarks;
use super::TravelTimeOracle;
use crate::graph::RoadNetwork;
use crate::types::{NodeId, Seconds};
use cch::{Cch, Metric, INF_WEIGHT};
use rayon::prelude::*;
use rustc_hash::FxHashMap;
use std::cell::RefCell;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, RwLock};
use thread_local::ThreadLocal;

thread_local! {
    /// Each thread's scratch for computing a pruned label before its kept depths are copied
    /// out (reused, so that computing one touches no fresh memory but its result).
    static SCRATCH: RefCell<Vec<u32>> = const { RefCell::new(Vec::new()) };
}

/// `elimination_tree_parent` of a root.
const NO_PARENT: u32 = u32::MAX;

/// Default bytes of cached labels (the shared cache; each thread's own cache holds at most as
/// many, mostly the same labels).
pub const DEFAULT_LABEL_CACHE_BYTES: usize = 1 << 30;

/// Number of shards of the shared label cache.
const SHARDS: usize = 64;

/// An unset or absent arc id.
const NO_ARC: u32 = u32::MAX;

/// `Middle` of an arc that is an original edge in that direction.
const ORIGINAL: [u32; 2] = [NO_ARC - 1; 2];

/// Most exact times one thread remembers ([`LabelCache::pairs`]) before it forgets them all:
/// about 34 MB of hash table per thread when full.
const PAIR_MEMO_ENTRIES: usize = 1 << 20;

/// Mean chain length (label entries) from which threads remember times: a label sum costs
/// about one nanosecond per shared entry, a memo lookup tens. Manhattan's chains (93 entries on
/// average) ran 1.15–1.38× slower with the memo, the 19,881-node grid's (391) 0.91×
/// (docs/results.md, "Remembered times").
const REMEMBER_MIN_MEAN_CHAIN: usize = 256;

/// `LabelCache::slot` of a rank without a cached label.
const NOT_CACHED: u32 = u32::MAX;

/// [`Label::valid`] of a full label: it answers every query.
const FULL: u32 = INF_WEIGHT;

/// Step a pruned label's bound is rounded up to (ms), so that a vehicle standing still for
/// a few epochs, whose bounded queries ask slightly different limits, keeps one label.
const BOUND_STEP_MS: u32 = 60_000;

/// One node's elimination-tree label: three arrays of its chain's length, indexed by depth
/// (root at 0, the node itself last), stored back to back in `data`:
/// * `anc`: the ancestor (CCH rank) at each depth;
/// * `fwd`: upward distance from the node to that ancestor, ms ([`INF_WEIGHT`] if none);
/// * `bwd`: upward distance in the reverse graph, i.e. from the ancestor down to the node.
///
/// A label may be *pruned* at a bound `valid` (ms): its sweep relaxes only from ancestors
/// within `valid` of the node (that way), so its finite entries are lengths of real paths
/// but not all shortest. It still answers exactly every query whose true time is at most
/// the smaller `valid` of the two labels: the up-down shortest path's upward half climbs
/// through ancestors no further than the whole path, all of which were relaxed. So a sum
/// `d` within that bound is exact, and one above it proves the true time above it too
/// ([`exact`]). A full label has `valid` = [`FULL`].
///
/// A pruned label keeps only its depths from `first` on, the first whose entry is within the
/// bound either way (every entry the exactness argument needs is such an entry; the ones
/// above are dropped): at 300 s on the 250,000-node grid about 370 of a chain's 1,460 depths.
/// A full label keeps them all (`first` = 0).
struct Label {
    data: Vec<u32>,
    first: u32,
    valid: u32,
}

/// Whether `d`, the least sum of two labels whose smaller bound is `valid`, is the exact
/// time (else the true time is known only to exceed `valid`).
#[inline]
fn exact(d: u32, valid: u32) -> bool {
    d <= valid || valid >= FULL
}

/// The bound a pruned label is computed at for queries of at most `need_ms`: rounded up to
/// [`BOUND_STEP_MS`]; a full label when that reaches [`FULL`].
fn bound_for(need_ms: u32) -> u32 {
    let rounded = u64::from(need_ms).div_ceil(u64::from(BOUND_STEP_MS)) * u64::from(BOUND_STEP_MS);
    if rounded >= u64::from(FULL) {
        FULL
    } else {
        rounded as u32
    }
}

impl Label {
    /// Depths stored.
    fn len(&self) -> usize {
        self.data.len() / 3
    }
    /// The first depth stored.
    fn first(&self) -> usize {
        self.first as usize
    }
    /// One past the last depth (the chain's length).
    fn end(&self) -> usize {
        self.first() + self.len()
    }
    fn anc(&self) -> &[u32] {
        &self.data[..self.len()]
    }
    fn fwd(&self) -> &[u32] {
        &self.data[self.len()..2 * self.len()]
    }
    fn bwd(&self) -> &[u32] {
        &self.data[2 * self.len()..]
    }
    fn bytes(&self) -> usize {
        4 * self.data.len()
    }

    /// The depths both labels store whose ancestor they share, as `(offset into self's
    /// arrays, offset into to's, count)`. Shared ancestors are a prefix of both chains, so
    /// within the depths both store they are a prefix too.
    fn shared(&self, to: &Label) -> (usize, usize, usize) {
        let lo = self.first().max(to.first());
        let hi = self.end().min(to.end());
        if lo >= hi {
            return (0, 0, 0);
        }
        let (i, j) = (lo - self.first(), lo - to.first());
        let m = CchOracle::common_depths(&self.anc()[i..], &to.anc()[j..hi - to.first()]);
        (i, j, m)
    }

    /// Shortest time from this label's node to `to`'s, ms ([`INF_WEIGHT`] or more if
    /// unreachable): the least `fwd + bwd` over the depths whose ancestor both chains share.
    fn distance_to(&self, to: &Label) -> u32 {
        let (i, j, m) = self.shared(to);
        // INF_WEIGHT = 2³¹ − 1, so two of them still fit in a u32.
        self.fwd()[i..i + m]
            .iter()
            .zip(&to.bwd()[j..j + m])
            .map(|(a, b)| a + b)
            .min()
            .unwrap_or(u32::MAX)
    }
}

/// What one label costs ([`CchOracle::label_work`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LabelWork {
    /// Upward arcs the sweep relaxes (each in both directions).
    pub arcs: usize,
    /// Ancestors in the label.
    pub entries: usize,
    /// Arcs relaxed by a sweep pruned at the bound.
    pub pruned_arcs: usize,
    /// Ancestors within the bound either way.
    pub pruned_entries: usize,
}

/// A bounded query's limit in ms when below [`FULL`] (and at least 0), which pruned labels
/// can answer; `None` for a limit so large that only full labels can.
fn bounded_need(limit: Seconds) -> Option<u32> {
    let ms = limit.millis().max(0);
    (ms < i64::from(FULL)).then_some(ms as u32)
}

/// A label distance as [`Seconds`].
fn seconds(ms: u32) -> Seconds {
    if ms >= INF_WEIGHT {
        Seconds::INFINITY
    } else {
        Seconds::from_millis(i64::from(ms))
    }
}

/// Each node's arcs (CSR `first_out`, with `head_depth` per arc, descending within a node) cut
/// into runs of consecutive depths: the offsets per node into the runs, and per run the depth
/// of its first head and its length.
fn depth_runs(first_out: &[u32], head_depth: &[u32]) -> (Vec<u32>, Vec<(u32, u32)>) {
    let mut run_first = Vec::with_capacity(first_out.len());
    let mut runs: Vec<(u32, u32)> = Vec::new();
    run_first.push(0);
    for w in first_out.windows(2) {
        let heads = &head_depth[w[0] as usize..w[1] as usize];
        debug_assert!(heads.windows(2).all(|p| p[0] > p[1]));
        let mut prev = None;
        for &d in heads {
            match (prev, runs.last_mut()) {
                (Some(p), Some(run)) if d + 1 == p => run.1 += 1,
                _ => runs.push((d, 1)),
            }
            prev = Some(d);
        }
        run_first.push(runs.len() as u32);
    }
    (run_first, runs)
}

/// Tail of every arc of a CSR graph given by its `first_out` offsets.
fn tails(first_out: &[u32]) -> Vec<u32> {
    first_out
        .windows(2)
        .enumerate()
        .flat_map(|(u, w)| std::iter::repeat_n(u as u32, (w[1] - w[0]) as usize))
        .collect()
}

/// One thread's labels: `slot[rank]` indexes `labels`. Aligned to two cache lines so that
/// two threads' caches, which `ThreadLocal` stores side by side, never share one (false
/// sharing of the borrow flags cost a quarter of all query time before).
#[derive(Default)]
#[repr(align(128))]
struct LabelCache {
    slot: Vec<u32>,
    labels: Vec<Arc<Label>>,
    ranks: Vec<u32>,
    bytes: usize,
    /// Exact times this thread has found, ms, by `(rank from, rank to)` ([`pair_key`]): an
    /// epoch asks most pairs several times (the candidate scan, each RV check and each trip
    /// search of a vehicle ask its first legs again), and a hit costs a hash lookup where a
    /// label sum costs a scan of a few hundred entries. At most [`PAIR_MEMO_ENTRIES`].
    pairs: FxHashMap<u64, u32>,
}

/// [`LabelCache::pairs`]' key of the ordered pair of ranks `(a, b)`.
#[inline]
fn pair_key(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
}

/// One thread's scratch for [`CchOracle::canonical_by_search`]: distances to the target
/// (dense, reset through `touched`) and the heap.
#[derive(Default)]
#[repr(align(128))]
struct Ball {
    dist: Vec<u32>,
    touched: Vec<u32>,
    heap: BinaryHeap<Reverse<(u32, u32)>>,
}

/// One shard of the shared label cache: labels by rank and the bytes they hold.
type SharedShard = (HashMap<u32, Arc<Label>>, usize);

/// The hierarchy, its customized metric and the label cache.
pub struct CchOracle {
    net: Arc<RoadNetwork>,
    bound: ChordBound,
    /// Landmark bounds, for the canonical paths' search and bounded queries.
    landmarks: Landmarks,
    cch: Cch,
    metric: Metric,
    /// Depth of each rank in the elimination tree (roots at 0).
    depth: Vec<u32>,
    /// Node of each rank (inverse of `cch.rank`).
    node_of: Vec<u32>,
    /// Tail (lower end) of each upward arc.
    arc_tail: Vec<u32>,
    /// Depth of the head of each upward arc.
    head_depth: Vec<u32>,
    /// Each rank's upward arcs as runs of consecutive head depths (`runs[run_first[x]..
    /// run_first[x + 1]]`), each `(depth of its first head, length)`. The arcs are stored with
    /// their heads' depths descending, and those of a separator's nodes mostly one after the
    /// other (on the 250,000-node grid a label's 601,794 arcs form 3,457 runs), so the sweep
    /// updates contiguous slices, which the compiler vectorizes, instead of scattering.
    run_first: Vec<u32>,
    runs: Vec<(u32, u32)>,
    /// Per arc, how it unpacks travelled up (`lo → hi`) and down (`hi → lo`): [`ORIGINAL`],
    /// or the lower triangle's arcs `[(m, lo), (m, hi)]`.
    up_mid: Vec<[u32; 2]>,
    down_mid: Vec<[u32; 2]>,
    local: ThreadLocal<RefCell<LabelCache>>,
    balls: ThreadLocal<RefCell<Ball>>,
    /// The shared cache's shards.
    shared: Vec<RwLock<SharedShard>>,
    cache_budget: usize,
    /// Bytes of labels in the shared cache.
    shared_bytes: AtomicUsize,
    /// Whether threads remember the exact times they find ([`LabelCache::pairs`]): when the
    /// mean chain is at least [`REMEMBER_MIN_MEAN_CHAIN`] long.
    remember: bool,
}

/// Which way an upward hierarchy arc `(lo, hi)` is travelled.
#[derive(Clone, Copy)]
enum Dir {
    /// `lo → hi`, weight `forward[arc]`.
    Up,
    /// `hi → lo`, weight `backward[arc]`.
    Down,
}

impl CchOracle {
    /// Orders, contracts and customizes (the order and contraction single-threaded, the
    /// customization on rayon's pool).
    pub fn build(net: Arc<RoadNetwork>) -> Self {
        Self::build_with_cache(net, DEFAULT_LABEL_CACHE_BYTES)
    }

    /// [`CchOracle::build`] with label caches of at most `cache_bytes` each (the shared one,
    /// and each thread's own).
    pub fn build_with_cache(net: Arc<RoadNetwork>, cache_bytes: usize) -> Self {
        let n = net.num_nodes();
        let (first_out, head, time_ms) = net.csr();
        let tail = tails(first_out);
        let lat: Vec<f32> = net.coords().iter().map(|c| c.lat as f32).collect();
        let lon: Vec<f32> = net.coords().iter().map(|c| c.lon as f32).collect();
        let order = cch::inertial_order(n as u32, &tail, head, &lat, &lon);
        let graph = cch::graph::Graph {
            first_out: first_out.to_vec(),
            head: head.to_vec(),
            weight: time_ms.to_vec(),
        };
        let cch = Cch::build(&graph, &order);
        let metric = cch.customize(&graph.weight);
        let view = cch.view();
        let mut depth = vec![0u32; n];
        for x in (0..n).rev() {
            let p = view.elimination_tree_parent[x];
            if p != NO_PARENT {
                depth[x] = depth[p as usize] + 1;
            }
        }
        let mut node_of = vec![0u32; n];
        for (v, &r) in view.rank.iter().enumerate() {
            node_of[r as usize] = v as u32;
        }
        let arc_tail = tails(view.up_first_out);
        let head_depth: Vec<u32> = view.up_head.iter().map(|&y| depth[y as usize]).collect();
        let (run_first, runs) = depth_runs(view.up_first_out, &head_depth);
        let (up_mid, down_mid) = middles(&net, &cch, &metric, &node_of);
        // A node's chain holds `depth + 1` label entries.
        let chain_entries: usize = depth.iter().map(|&d| d as usize + 1).sum();
        let remember = chain_entries >= REMEMBER_MIN_MEAN_CHAIN * n;
        let oracle = CchOracle {
            bound: ChordBound::new(&net),
            landmarks: Landmarks::new(&net),
            net,
            cch,
            metric,
            depth,
            node_of,
            arc_tail,
            head_depth,
            run_first,
            runs,
            up_mid,
            down_mid,
            local: ThreadLocal::new(),
            balls: ThreadLocal::new(),
            shared: (0..SHARDS)
                .map(|_| RwLock::new((HashMap::new(), 0)))
                .collect(),
            cache_budget: cache_bytes,
            shared_bytes: AtomicUsize::new(0),
            remember,
        };
        oracle.precompute_labels_if_they_fit();
        oracle
    }

    /// This oracle with threads remembering the exact times they find (`on`) or not,
    /// whatever its chains' length (for tests; the same answers either way).
    pub fn remembering_times(mut self, on: bool) -> Self {
        self.remember = on;
        self
    }

    /// The exact time from rank `a` to rank `b`, ms, if this thread remembers it.
    #[inline]
    fn recall(&self, cache: &LabelCache, a: u32, b: u32) -> Option<u32> {
        if !self.remember {
            return None;
        }
        cache.pairs.get(&pair_key(a, b)).copied()
    }

    /// Remembers `d`, the exact time from rank `a` to rank `b`, if this oracle remembers
    /// (forgetting every pair first when the memo is full).
    fn memorize(&self, cache: &mut LabelCache, a: u32, b: u32, d: u32) {
        if !self.remember {
            return;
        }
        if cache.pairs.len() >= PAIR_MEMO_ENTRIES {
            cache.pairs.clear();
        }
        cache.pairs.insert(pair_key(a, b), d);
    }

    /// What `tt_within(a, b, limit)` is when no label is needed, in the order of their cost:
    /// ruled out by the chord bound, zero for `a == b`, a remembered time, ruled out by the
    /// landmarks; `None` when labels must decide (`ra`, `rb`: the ranks of `a` and `b`).
    #[inline]
    fn settled(
        &self,
        cache: &LabelCache,
        (a, ra): (NodeId, u32),
        (b, rb): (NodeId, u32),
        limit: Seconds,
    ) -> Option<Option<Seconds>> {
        if self.bound.lower(a, b) > limit {
            return Some(None);
        }
        if a == b {
            return Some(Some(Seconds::ZERO));
        }
        if let Some(d) = self.recall(cache, ra, rb) {
            return Some((seconds(d) <= limit).then(|| seconds(d)));
        }
        (self.landmarks.lower_ms(a, b) > limit.millis()).then_some(None)
    }

    /// Bytes of every node's label together (`3 × 4 × (depth + 1)` each).
    pub fn all_labels_bytes(&self) -> usize {
        self.depth.iter().map(|&d| 12 * (d as usize + 1)).sum()
    }

    /// Computes every node's label into the shared cache, in parallel, when all of them take
    /// at most half the cache budget (so no shard overflows): 89 MB at 19,881 grid nodes,
    /// 510 MB at 62,500, about the limit of the default budget.
    /// Then no query ever computes a label: epochs pay lookups only, at the price of a longer
    /// build (docs/results.md, "The CCH backend").
    fn precompute_labels_if_they_fit(&self) {
        let n = self.depth.len();
        if n == 0 || self.all_labels_bytes() > self.cache_budget / 2 {
            return;
        }
        let labels: Vec<(u32, Arc<Label>)> = (0..n as u32)
            .into_par_iter()
            .map(|r| (r, Arc::new(self.label(r, FULL))))
            .collect();
        for (r, label) in labels {
            self.share(r, label);
        }
    }

    /// Whether a lower bound proves every path from `a` to `b` longer than `limit_ms`: the
    /// chord bound first (a few multiplications), the landmarks only when it does not.
    #[inline]
    fn exceeds(&self, a: NodeId, b: NodeId, limit_ms: i64) -> bool {
        self.bound.lower(a, b).millis() > limit_ms || self.landmarks.lower_ms(a, b) > limit_ms
    }

    /// Depth of the elimination tree (longest ancestor chain), for reports.
    pub fn tree_depth(&self) -> usize {
        self.depth.iter().max().map_or(0, |&d| d as usize + 1)
    }

    /// Arcs of the chordal supergraph, for reports.
    pub fn arc_count(&self) -> usize {
        self.cch.cch_arc_count()
    }

    /// The work of `v`'s label, for reports (`cch_probe`): the arcs its sweep relaxes and its
    /// chain's length, and the same for a label *pruned* at `bound_ms` — one that relaxes only
    /// from ancestors within `bound_ms` of `v` either way, which still answers every query
    /// whose time is within the bound exactly (the module docs, "Pruned labels").
    pub fn label_work(&self, v: NodeId, bound_ms: u32) -> LabelWork {
        let view = self.cch.view();
        let anc = self.chain(self.rank(v));
        let (fwd, bwd) = self.sweep(&anc, FULL);
        let degree =
            |x: u32| (view.up_first_out[x as usize + 1] - view.up_first_out[x as usize]) as usize;
        let mut work = LabelWork {
            entries: anc.len(),
            ..LabelWork::default()
        };
        for (k, &x) in anc.iter().enumerate() {
            work.arcs += degree(x);
            if fwd[k] <= bound_ms || bwd[k] <= bound_ms {
                work.pruned_arcs += degree(x);
                work.pruned_entries += 1;
            }
        }
        work
    }

    fn rank(&self, v: NodeId) -> u32 {
        self.cch.view().rank[v.idx()]
    }

    /// The ancestor chain of rank `r`, root first.
    fn chain(&self, r: u32) -> Vec<u32> {
        let mut anc = vec![0u32; self.depth[r as usize] as usize + 1];
        self.chain_into(r, &mut anc);
        anc
    }

    /// [`CchOracle::chain`] into `anc` (of the chain's length).
    fn chain_into(&self, r: u32, anc: &mut [u32]) {
        let view = self.cch.view();
        let mut x = r;
        for slot in anc.iter_mut().rev() {
            *slot = x;
            x = view.elimination_tree_parent[x as usize];
        }
    }

    /// Upward distances from the bottom of `anc` to every ancestor, along `forward` weights
    /// (the label's `fwd`) and `backward` ones (`bwd`), in one pass over the chain's arcs,
    /// bottom up. Each run of arcs whose heads are at consecutive depths updates a contiguous
    /// slice of the label (`runs`). Every entry is the least over the same sums as one arc at
    /// a time would take, so the label is the same. Only entries within `bound` ms are
    /// relaxed from ([`FULL`]: all finite ones), which prunes the label ([`Label`]).
    fn sweep(&self, anc: &[u32], bound: u32) -> (Vec<u32>, Vec<u32>) {
        let mut fwd = vec![INF_WEIGHT; anc.len()];
        let mut bwd = vec![INF_WEIGHT; anc.len()];
        self.sweep_into(anc, bound, &mut fwd, &mut bwd);
        (fwd, bwd)
    }

    /// [`CchOracle::sweep`] into `fwd` and `bwd` (of `anc`'s length, all [`INF_WEIGHT`]).
    fn sweep_into(&self, anc: &[u32], bound: u32, fwd: &mut [u32], bwd: &mut [u32]) {
        let view = self.cch.view();
        let (fw, bw) = (&self.metric.forward, &self.metric.backward);
        let Some(bottom) = anc.len().checked_sub(1) else {
            return;
        };
        (fwd[bottom], bwd[bottom]) = (0, 0);
        // A distance is relaxed from when below this (INF_WEIGHT itself never is).
        let open = bound.min(INF_WEIGHT - 1);
        for k in (0..anc.len()).rev() {
            let (df, db) = (fwd[k], bwd[k]);
            if df > open && db > open {
                continue;
            }
            let x = anc[k] as usize;
            let mut arc = view.up_first_out[x] as usize;
            let runs = &self.runs[self.run_first[x] as usize..self.run_first[x + 1] as usize];
            for &(top, len) in runs {
                let (top, len) = (top as usize, len as usize);
                let slots = top + 1 - len..=top;
                let arcs = arc..arc + len;
                arc += len;
                // Below INF_WEIGHT = 2³¹ − 1 plus a weight of at most INF_WEIGHT: no overflow,
                // and a sum of INF_WEIGHT or more never lowers an entry below INF_WEIGHT.
                if df <= open {
                    let label = fwd[slots.clone()].iter_mut().rev();
                    for (slot, &w) in label.zip(&fw[arcs.clone()]) {
                        *slot = (*slot).min(df + w);
                    }
                }
                if db <= open {
                    let label = bwd[slots].iter_mut().rev();
                    for (slot, &w) in label.zip(&bw[arcs]) {
                        *slot = (*slot).min(db + w);
                    }
                }
            }
        }
    }

    /// The step below depth `k` on a shortest upward chain of a label's `dist` (`fwd` with
    /// `forward`, `bwd` with `backward`): the depth of the lower chain node and the arc,
    /// found among the arcs into the chain node at `k` from lower chain nodes.
    ///
    /// `anc` and `dist` are a label's stored arrays, from depth `first` on (a pruned label's
    /// entries within its bound, the only ones a path it answers passes, were relaxed from
    /// stored entries, so a predecessor is always among them).
    fn pred(
        &self,
        (anc, dist, first): (&[u32], &[u32], usize),
        k: usize,
        weights: &[u32],
    ) -> (usize, usize) {
        let view = self.cch.view();
        let x = anc[k - first] as usize;
        (view.down_first_out[x] as usize..view.down_first_out[x + 1] as usize)
            .find_map(|d| {
                let m = view.down_head[d];
                let a = view.down_to_up[d] as usize;
                let j = self.depth[m as usize] as usize;
                let stored = j >= first && j - first < anc.len();
                let on_chain = stored && anc[j - first] == m && dist[j - first] < INF_WEIGHT;
                let explains =
                    on_chain && dist[j - first].saturating_add(weights[a]) == dist[k - first];
                explains.then_some((j, a))
            })
            .expect("every finite label entry above the bottom has a predecessor")
    }

    /// Rank `r`'s label pruned at `bound` ms ([`FULL`]: a full label). A full label is
    /// written in place in one allocation; a pruned one in this thread's scratch, then only
    /// its depths from the first within the bound are kept ([`Label`]).
    fn label(&self, r: u32, bound: u32) -> Label {
        let len = self.depth[r as usize] as usize + 1;
        let fill = |data: &mut [u32]| {
            data.fill(INF_WEIGHT);
            let (anc, dist) = data.split_at_mut(len);
            let (fwd, bwd) = dist.split_at_mut(len);
            self.chain_into(r, anc);
            self.sweep_into(anc, bound, fwd, bwd);
        };
        if bound >= FULL {
            let mut data = vec![INF_WEIGHT; 3 * len];
            fill(&mut data);
            return Label {
                data,
                first: 0,
                valid: FULL,
            };
        }
        SCRATCH.with(|cell| {
            let mut scratch = cell.borrow_mut();
            scratch.resize(3 * len, INF_WEIGHT);
            fill(&mut scratch[..3 * len]);
            let (anc, dist) = scratch[..3 * len].split_at(len);
            let (fwd, bwd) = dist.split_at(len);
            // The bottom entry is 0 both ways, so some depth is within the bound.
            let first = (0..len)
                .find(|&k| fwd[k] <= bound || bwd[k] <= bound)
                .unwrap_or(len - 1);
            let mut data = Vec::with_capacity(3 * (len - first));
            for part in [anc, fwd, bwd] {
                data.extend_from_slice(&part[first..]);
            }
            Label {
                data,
                first: first as u32,
                valid: bound,
            }
        })
    }

    /// Index in this thread's `cache` of a label of rank `r` valid for queries of at most
    /// `need` ms: the cached one if it is, else one from the shared cache if that is, else
    /// one computed at bound `make` (≥ `need`) and shared.
    fn ensure(&self, cache: &mut LabelCache, r: u32, need: u32, make: u32) -> usize {
        if cache.slot.is_empty() {
            cache.slot = vec![NOT_CACHED; self.depth.len()];
        }
        let i = cache.slot[r as usize];
        if i != NOT_CACHED && cache.labels[i as usize].valid >= need {
            return i as usize;
        }
        let label = self.shared_label(r, need, make);
        cache.bytes += label.bytes();
        if i != NOT_CACHED {
            let old = std::mem::replace(&mut cache.labels[i as usize], label);
            cache.bytes -= old.bytes();
            return i as usize;
        }
        cache.slot[r as usize] = cache.labels.len() as u32;
        cache.ranks.push(r);
        cache.labels.push(label);
        cache.labels.len() - 1
    }

    /// A label of rank `r` valid to `need` ms from the shared cache, or computed at bound
    /// `make` and put there (a full shard is emptied first). No lock is held while computing.
    fn shared_label(&self, r: u32, need: u32, make: u32) -> Arc<Label> {
        let shard = &self.shared[r as usize % SHARDS];
        let cached = shard.read().ok().and_then(|s| s.0.get(&r).cloned());
        if let Some(l) = cached.filter(|l| l.valid >= need) {
            return l;
        }
        let label = Arc::new(self.label(r, make.max(need)));
        self.share(r, label.clone());
        label
    }

    /// Puts rank `r`'s label in its shard of the shared cache, unless one there is valid at
    /// least as far; a shard that would overflow its part of the budget is emptied first.
    fn share(&self, r: u32, label: Arc<Label>) {
        if let Ok(mut guard) = self.shared[r as usize % SHARDS].write() {
            let (map, held) = &mut *guard;
            if map.get(&r).is_some_and(|l| l.valid >= label.valid) {
                return;
            }
            if *held + label.bytes() > self.cache_budget / SHARDS {
                map.clear();
                self.shared_bytes.fetch_sub(*held, Ordering::Relaxed);
                *held = 0;
            }
            let bytes = label.bytes();
            *held += bytes;
            self.shared_bytes.fetch_add(bytes, Ordering::Relaxed);
            if let Some(old) = map.insert(r, label) {
                *held -= old.bytes();
                self.shared_bytes.fetch_sub(old.bytes(), Ordering::Relaxed);
            }
        }
    }

    /// Empties this thread's `cache` when it holds more than the budget (before a query, so
    /// that the query's own labels stay put).
    fn trim(&self, cache: &mut LabelCache) {
        if cache.bytes <= self.cache_budget {
            return;
        }
        for r in cache.ranks.drain(..) {
            cache.slot[r as usize] = NOT_CACHED;
        }
        cache.labels.clear();
        cache.bytes = 0;
    }

    /// Number of depths shared by the chains `a` and `b` (both root first).
    fn common_depths(a: &[u32], b: &[u32]) -> usize {
        let (mut lo, mut hi) = (0, a.len().min(b.len()));
        // Invariant: a[..lo] == b[..lo]; a[hi] != b[hi] or hi is the shorter length.
        while lo < hi {
            let mid = (lo + hi) / 2;
            if a[mid] == b[mid] {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// The time from the node of the label at `cache.labels[i]` (valid to at least `need` ms)
    /// to rank `rb`, another node's, when it is at most `need`: `rb`'s label fetched valid to
    /// `need` (fetching it never moves the label at `i`, which is not `rb`'s), and the sum
    /// remembered when it is exact.
    fn within_from(&self, cache: &mut LabelCache, i: usize, rb: u32, need: u32) -> Option<Seconds> {
        let ra = cache.ranks[i];
        let j = self.ensure(cache, rb, need, bound_for(need));
        let d = cache.labels[i].distance_to(&cache.labels[j]);
        if exact(d, cache.labels[i].valid.min(cache.labels[j].valid)) {
            self.memorize(cache, ra, rb, d);
        }
        (d <= need).then(|| seconds(d))
    }

    /// Runs `f` on labels of ranks `rs` and `rt` that answer their query exactly, from this
    /// thread's `cache` (trimmed first, so that these two stay put) or fetched into it: the
    /// labels at hand (a missing one computed full) when their sum is exact ([`exact`]),
    /// else full ones.
    fn with_labels<R>(
        &self,
        cache: &mut LabelCache,
        rs: u32,
        rt: u32,
        f: impl FnOnce(&Label, &Label) -> R,
    ) -> R {
        self.trim(cache);
        let (mut i, mut j) = (
            self.ensure(cache, rs, 0, FULL),
            self.ensure(cache, rt, 0, FULL),
        );
        let (ls, lt) = (&cache.labels[i], &cache.labels[j]);
        let valid = ls.valid.min(lt.valid);
        if valid < FULL && !exact(ls.distance_to(lt), valid) {
            i = self.ensure(cache, rs, FULL, FULL);
            j = self.ensure(cache, rt, FULL, FULL);
        }
        f(&cache.labels[i], &cache.labels[j])
    }

    /// Appends the nodes after the start of hierarchy arc `arc` travelled `dir`, unpacked
    /// into original edges (an explicit stack: unpacking nests as deep as the hierarchy).
    fn unpack(&self, arc: usize, dir: Dir, out: &mut Vec<NodeId>) {
        let mut stack = vec![(arc, dir)];
        while let Some((a, d)) = stack.pop() {
            let mid = match d {
                Dir::Up => self.up_mid[a],
                Dir::Down => self.down_mid[a],
            };
            if mid == ORIGINAL {
                let end = match d {
                    Dir::Up => self.cch.view().up_head[a],
                    Dir::Down => self.arc_tail[a],
                };
                out.push(NodeId(self.node_of[end as usize]));
                continue;
            }
            assert!(mid[0] != NO_ARC, "a finite hierarchy arc has a triangle");
            let (to_lo, to_hi) = (mid[0] as usize, mid[1] as usize);
            // Pushed in reverse: lo → m → hi going up, hi → m → lo going down.
            match d {
                Dir::Up => stack.extend([(to_hi, Dir::Up), (to_lo, Dir::Down)]),
                Dir::Down => stack.extend([(to_lo, Dir::Up), (to_hi, Dir::Down)]),
            }
        }
    }

    /// A shortest path from the hierarchy alone (up-down chain, unpacked), with its time
    /// (empty and [`Seconds::INFINITY`] if unreachable).
    fn hierarchy_path(&self, a: NodeId, b: NodeId) -> (Vec<NodeId>, Seconds) {
        if a == b {
            return (vec![a], Seconds::ZERO);
        }
        let mut cache = self.local.get_or_default().borrow_mut();
        self.with_labels(&mut cache, self.rank(a), self.rank(b), |ls, lt| {
            let (i, j, m) = ls.shared(lt);
            // The top of the up-down path: the first depth of least total.
            let Some((top, best)) = (0..m)
                .map(|k| {
                    (
                        ls.first() + i + k,
                        ls.fwd()[i + k].saturating_add(lt.bwd()[j + k]),
                    )
                })
                .min_by_key(|&(_, d)| d)
                .filter(|&(_, d)| d < INF_WEIGHT)
            else {
                return (Vec::new(), Seconds::INFINITY);
            };
            let (f, bw) = (&self.metric.forward, &self.metric.backward);
            // Hierarchy arcs from the source up to the top (found top first), then from the
            // top down to the target.
            let mut up = Vec::new();
            let mut k = top;
            while k + 1 < ls.end() {
                let (j, arc) = self.pred((ls.anc(), ls.fwd(), ls.first()), k, f);
                up.push(arc);
                k = j;
            }
            let mut out = vec![a];
            for &arc in up.iter().rev() {
                self.unpack(arc, Dir::Up, &mut out);
            }
            let mut k = top;
            while k + 1 < lt.end() {
                let (j, arc) = self.pred((lt.anc(), lt.bwd(), lt.first()), k, bw);
                self.unpack(arc, Dir::Down, &mut out);
                k = j;
            }
            (out, seconds(best))
        })
    }

    /// The canonical shortest path, the one [`super::MatrixOracle`] returns: from each node,
    /// the first out-edge in CSR order that starts a shortest path to `b`, so that ties between
    /// equal-time paths break as with the table and a run gives the same bytes with either.
    ///
    /// The hierarchy's own path guides the walk: an out-edge ahead of the guide's next node in
    /// CSR order is tested (after the lower bounds) with labels this thread already holds and,
    /// if it also starts a shortest path, taken, with a new guide from there. When a test would
    /// need a label not at hand (computing one costs ~1 ms on a 250,000-node grid), the path
    /// comes from [`CchOracle::canonical_by_search`] instead; both give the same path.
    fn canonical_path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        let (mut guide, total) = self.hierarchy_path(a, b);
        if guide.len() <= 1 {
            return guide;
        }
        let mut left = total;
        let mut out = vec![a];
        let (mut u, mut gi) = (a, 0);
        while u != b {
            let planned = guide[gi + 1];
            let mut next = None;
            for e in self.net.out_edges(u) {
                if e.to == planned {
                    next = Some((e, false));
                    break;
                }
                let rest = left - e.time;
                if rest < Seconds::ZERO || self.exceeds(e.to, b, rest.millis()) {
                    continue;
                }
                match self.ties_if_cached(e.to, b, rest) {
                    Some(true) => {
                        next = Some((e, true));
                        break;
                    }
                    Some(false) => {}
                    None => return self.canonical_by_search(a, b, total),
                }
            }
            let Some((e, detour)) = next else {
                unreachable!("the guide's next node is an out-neighbour");
            };
            left -= e.time;
            u = e.to;
            out.push(u);
            if detour {
                guide = self.hierarchy_path(u, b).0;
                gi = 0;
            } else {
                gi += 1;
            }
        }
        out
    }

    /// Whether `tt(v, b) == rest`, if the labels this thread holds decide it: their sum when
    /// exact, else (the true time exceeding their bound) "no" when `rest` is within it.
    fn ties_if_cached(&self, v: NodeId, b: NodeId, rest: Seconds) -> Option<bool> {
        if v == b {
            return Some(rest == Seconds::ZERO);
        }
        let cache = self.local.get_or_default().borrow();
        let (rv, rb) = (self.rank(v), self.rank(b));
        if let Some(d) = self.recall(&cache, rv, rb) {
            return Some(seconds(d) == rest);
        }
        let slot = |r: u32| match cache.slot.get(r as usize) {
            Some(&i) if i != NOT_CACHED => Some(i as usize),
            _ => None,
        };
        let (lv, lb) = (&cache.labels[slot(rv)?], &cache.labels[slot(rb)?]);
        let (d, valid) = (lv.distance_to(lb), lv.valid.min(lb.valid));
        if exact(d, valid) {
            return Some(seconds(d) == rest);
        }
        (rest.millis() <= i64::from(valid)).then_some(false)
    }

    /// The canonical path from `a` to `b` (`total` = `tt(a, b)`) by a search backwards from
    /// `b` on the network itself, pruned with a lower bound towards `a` (the chord or the
    /// landmarks, [`CchOracle::exceeds`]): a node `x` is expanded only if
    /// `g(x) + lower(a, x) ≤ total + 3 ms`. Every node on a shortest `a → b` path passes (its
    /// distance from `a` plus its distance to `b` is `total`, and neither bound exceeds the
    /// true distance), so their distances to `b` are exact, and a node the search missed or
    /// overestimated cannot pass the walk's equality test. The walk then takes, from each
    /// node, the first out-edge `(u, v)` with `w + g(v) = g(u)`. Costs one goal-directed
    /// search, no labels. With the chord alone the path code and its heap were 44 % of a
    /// 250,000-node grid run's samples; the landmarks narrow the search
    /// ([`super::landmarks`]).
    fn canonical_by_search(&self, a: NodeId, b: NodeId, total: Seconds) -> Vec<NodeId> {
        let mut guard = self.balls.get_or_default().borrow_mut();
        let ball = &mut *guard;
        if ball.dist.is_empty() {
            ball.dist = vec![u32::MAX; self.net.num_nodes()];
        }
        let (first_in, tail, in_ms) = self.net.reverse_csr();
        let limit = total.millis() + 3;
        ball.dist[b.idx()] = 0;
        ball.touched.push(b.0);
        ball.heap.push(Reverse((0, b.0)));
        while let Some(Reverse((g, x))) = ball.heap.pop() {
            if g > ball.dist[x as usize] {
                continue;
            }
            if i64::from(g) > total.millis() {
                break;
            }
            for i in first_in[x as usize] as usize..first_in[x as usize + 1] as usize {
                let (y, gy) = (tail[i] as usize, g + in_ms[i]);
                if gy >= ball.dist[y] || self.exceeds(a, NodeId(y as u32), limit - i64::from(gy)) {
                    continue;
                }
                if ball.dist[y] == u32::MAX {
                    ball.touched.push(y as u32);
                }
                ball.dist[y] = gy;
                ball.heap.push(Reverse((gy, y as u32)));
            }
        }
        let mut out = vec![a];
        let mut u = a;
        while u != b {
            let gu = ball.dist[u.idx()];
            let next = self.net.out_edges(u).find(|e| {
                let gv = ball.dist[e.to.idx()];
                gv != u32::MAX && i64::from(gv) + e.time.millis() == i64::from(gu)
            });
            let Some(e) = next else {
                unreachable!("every node of a shortest path is within the search");
            };
            u = e.to;
            out.push(u);
        }
        for x in ball.touched.drain(..) {
            ball.dist[x as usize] = u32::MAX;
        }
        ball.heap.clear();
        out
    }
}

/// How each upward arc unpacks, travelled up and down (see [`CchOracle::up_mid`]): the
/// original edge when its time equals the arc's weight, else the first lower triangle (in the
/// structure's arc order) whose two arcs sum to it. One pass over all lower triangles
/// `(m, lo, y)`, parallel over `lo`, each `lo` writing only its own arcs.
fn middles(
    net: &RoadNetwork,
    cch: &Cch,
    metric: &Metric,
    node_of: &[u32],
) -> (Vec<[u32; 2]>, Vec<[u32; 2]>) {
    let view = cch.view();
    let (f, b) = (&metric.forward[..], &metric.backward[..]);
    let n = view.rank.len();
    let finite = |w: u32, x: u32| w < INF_WEIGHT && x < INF_WEIGHT;
    let per_lo: Vec<Vec<([u32; 2], [u32; 2])>> = (0..n)
        .into_par_iter()
        .map_init(
            || vec![NO_ARC; n],
            |pos, lo| {
                let (start, end) = (
                    view.up_first_out[lo] as usize,
                    view.up_first_out[lo + 1] as usize,
                );
                let nlo = NodeId(node_of[lo]);
                // An original edge of exactly the arc's weight, or not yet known.
                let edge_or_unset = |e: Option<Seconds>, w: u32| {
                    if e.map(|t| t.millis()) == Some(i64::from(w)) {
                        ORIGINAL
                    } else {
                        [NO_ARC; 2]
                    }
                };
                let mut mids: Vec<([u32; 2], [u32; 2])> = (start..end)
                    .map(|a| {
                        let nhi = NodeId(node_of[view.up_head[a] as usize]);
                        (
                            edge_or_unset(net.edge_time(nlo, nhi), f[a]),
                            edge_or_unset(net.edge_time(nhi, nlo), b[a]),
                        )
                    })
                    .collect();
                for a in start..end {
                    pos[view.up_head[a] as usize] = a as u32;
                }
                for d in view.down_first_out[lo] as usize..view.down_first_out[lo + 1] as usize {
                    let m = view.down_head[d] as usize;
                    let a_ml = view.down_to_up[d];
                    for a_my in view.up_first_out[m] as usize..view.up_first_out[m + 1] as usize {
                        let y = view.up_head[a_my] as usize;
                        if y <= lo || pos[y] == NO_ARC {
                            continue;
                        }
                        let a_ly = pos[y] as usize;
                        let (up, down) = &mut mids[a_ly - start];
                        let pair = [a_ml, a_my as u32];
                        // lo → m → y
                        let (w1, w2) = (b[a_ml as usize], f[a_my]);
                        if up[0] == NO_ARC && finite(w1, w2) && w1 + w2 == f[a_ly] {
                            *up = pair;
                        }
                        // y → m → lo
                        let (w1, w2) = (b[a_my], f[a_ml as usize]);
                        if down[0] == NO_ARC && finite(w1, w2) && w1 + w2 == b[a_ly] {
                            *down = pair;
                        }
                    }
                }
                for a in start..end {
                    pos[view.up_head[a] as usize] = NO_ARC;
                }
                mids
            },
        )
        .collect();
    per_lo.into_iter().flatten().unzip()
}

impl TravelTimeOracle for CchOracle {
    fn tt(&self, a: NodeId, b: NodeId) -> Seconds {
        if a == b {
            return Seconds::ZERO;
        }
        let (ra, rb) = (self.rank(a), self.rank(b));
        let mut cache = self.local.get_or_default().borrow_mut();
        if let Some(d) = self.recall(&cache, ra, rb) {
            return seconds(d);
        }
        let d = self.with_labels(&mut cache, ra, rb, Label::distance_to);
        self.memorize(&mut cache, ra, rb, d);
        seconds(d)
    }

    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        self.canonical_path(a, b)
    }

    fn network(&self) -> &RoadNetwork {
        &self.net
    }

    fn backend(&self) -> &'static str {
        "cch"
    }

    /// What the bounds and the memo settle ([`Self::settled`]: the chord bound, a remembered
    /// time, the landmarks), else labels valid to `limit`: pruned ones suffice (the module
    /// docs, "Pruned labels"), so a vehicle asked only about nearby origins costs a small
    /// fraction of a full label.
    fn tt_within(&self, a: NodeId, b: NodeId, limit: Seconds) -> Option<Seconds> {
        let Some(need) = bounded_need(limit) else {
            let t = self.tt(a, b);
            return (t <= limit).then_some(t);
        };
        let (ra, rb) = (self.rank(a), self.rank(b));
        let mut cache = self.local.get_or_default().borrow_mut();
        if let Some(answer) = self.settled(&cache, (a, ra), (b, rb), limit) {
            return answer;
        }
        self.trim(&mut cache);
        let i = self.ensure(&mut cache, ra, need, bound_for(need));
        self.within_from(&mut cache, i, rb, need)
    }

    /// [`Self::tt_within`] for every target, with `a`'s label fetched once (only if some
    /// target is left to labels), valid to the largest limit among those targets (each
    /// target's label valid to its own limit).
    fn tt_from_within(&self, a: NodeId, to: &[(NodeId, Seconds)], out: &mut Vec<Option<Seconds>>) {
        out.clear();
        if to.iter().any(|&(_, limit)| bounded_need(limit).is_none()) {
            // Only full labels answer such a limit: target by target.
            out.extend(to.iter().map(|&(b, limit)| self.tt_within(a, b, limit)));
            return;
        }
        // What bounds and memo settle; `PENDING` for the rest.
        const PENDING: Option<Seconds> = Some(Seconds::INFINITY);
        let ra = self.rank(a);
        let mut cache = self.local.get_or_default().borrow_mut();
        let mut need = None;
        for &(b, limit) in to {
            let answer = self
                .settled(&cache, (a, ra), (b, self.rank(b)), limit)
                .unwrap_or_else(|| {
                    need = need.max(bounded_need(limit));
                    PENDING
                });
            out.push(answer);
        }
        let Some(need) = need else {
            return;
        };
        self.trim(&mut cache);
        let i = self.ensure(&mut cache, ra, need, bound_for(need));
        for (slot, &(b, limit)) in out.iter_mut().zip(to) {
            if *slot == PENDING {
                // Every limit here is bounded (else the target-by-target answer above).
                let need = bounded_need(limit).unwrap_or(FULL);
                *slot = self.within_from(&mut cache, i, self.rank(b), need);
            }
        }
    }

    /// [`TravelTimeOracle::tt_many_within`] visiting, per origin, only the targets whose cell
    /// of the plane is within the chord radius of its largest limit ([`super::cells`]); the
    /// others are ones the chord bound would rule out pair by pair. Same answers.
    fn tt_many_within(
        &self,
        from: &[(NodeId, Seconds)],
        to: &[(NodeId, Seconds)],
    ) -> Vec<Vec<(u32, Seconds)>> {
        let (Some(latest), Some(earliest)) = (
            to.iter().map(|&(_, d)| d).max(),
            from.iter().map(|&(_, s)| s).min(),
        ) else {
            return vec![Vec::new(); from.len()];
        };
        // Cells as wide as the widest origin's radius: each origin visits at most 3 × 3.
        let targets: Vec<NodeId> = to.iter().map(|&(b, _)| b).collect();
        let side = self.bound.radius_m((latest - earliest).millis());
        let cells = Cells::new(&self.bound, &targets, side);
        from.par_iter()
            .map_init(
                || (Vec::new(), Vec::new(), Vec::new()),
                |(near, limits, out), &(a, start)| {
                    let radius = self.bound.radius_m((latest - start).millis());
                    cells.near(a, radius, near);
                    limits.clear();
                    limits.extend(near.iter().map(|&k| {
                        let (b, deadline) = to[k as usize];
                        (b, deadline - start)
                    }));
                    self.tt_from_within(a, limits, out);
                    super::reached(near.iter().copied().zip(out.iter().copied()))
                },
            )
            .collect()
    }

    fn memory_bytes(&self) -> u64 {
        let v = self.cch.view();
        let structure = 4 * (v.rank.len() * 3 + v.up_first_out.len() * 2)
            + 4 * (v.up_head.len() + v.down_head.len() + v.down_to_up.len());
        let metric = 4 * (self.metric.forward.len() + self.metric.backward.len());
        let own = 4
            * (self.depth.len() + self.node_of.len() + self.arc_tail.len() + self.head_depth.len())
            + 8 * (self.up_mid.len() + self.down_mid.len());
        let runs = 4 * self.run_first.len() + 8 * self.runs.len();
        let labels = self.shared_bytes.load(Ordering::Relaxed);
        (structure + metric + own + runs + self.landmarks.bytes() + labels) as u64
    }
}
