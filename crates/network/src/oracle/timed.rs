//! Travel times that follow the time of day.
//!
//! [`TravelTimes`] is either one fixed oracle (the daily mean, as every run before time-of-day
//! profiles) or a profile of 24 hourly networks (same nodes and edges, other times). The rule
//! that planning and execution share (the **leg rule**):
//!
//! > a leg — from a stop, or from the node where a vehicle is re-routed, to the next stop —
//! > is driven along the shortest path of the hour in which it *starts*, with that hour's edge
//! > times, to its end, even when it ends in a later hour.
//!
//! So a leg's time is `tt_h(a, b)` with `h` the hour of its departure, the planner evaluates a
//! route leg by leg with the hours its legs start in, and a vehicle that keeps its route keeps
//! the times it was promised: a plan made at 07:55 whose second leg starts at 08:02 already
//! used hour 8 for it. A leg in progress is not re-timed at an hour change (the planner sees
//! it as the vehicle's [`heading`](crate::oracle::timed) and keeps it).
//!
//! The rule is not FIFO at an hour that is faster than the one before (a leg started at
//! 19:59:59 may arrive after one started at 20:00:00); the planner does not wait, so this
//! changes no guarantee, only what is optimal. Lower bounds that hold whatever hour a leg
//! starts in come from the **lower metric**: every edge at its smallest time over the 24
//! hours. It is a fixed metric, so it obeys the triangle inequality, and no hour's shortest
//! time is below it: the look-ahead, candidate and request–request scans use it.
//!
//! Memory: hours with identical times share one metric; each metric's oracle is built on first
//! use and kept while the sum of the oracles held fits the memory budget, least recently used
//! ones dropped beyond it (an epoch holds the ones it uses through its [`Times`] view, so a
//! drop never pulls one from under a computation).

use super::{build, resolve, Backend, DijkstraOracle, TravelTimeOracle};
use crate::error::NetworkError;
use crate::graph::RoadNetwork;
use crate::types::Seconds;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

/// Milliseconds in an hour.
const HOUR_MS: i64 = 3_600_000;

/// The hour of the day (0..=23) instant `t` falls in (times past midnight wrap to the next
/// day's hours).
pub fn hour_of(t: Seconds) -> u8 {
    t.millis().div_euclid(HOUR_MS).rem_euclid(24) as u8
}

/// The hours of the day from `from` to `to` (each once past a day's span).
fn hours_between(from: Seconds, to: Seconds) -> impl Iterator<Item = u8> {
    let (a, b) = (
        from.millis().div_euclid(HOUR_MS),
        to.max(from).millis().div_euclid(HOUR_MS),
    );
    (a..=b.min(a + 23)).map(|k| k.rem_euclid(24) as u8)
}

/// The distinct metrics, ascending, of the hours from `from` to `to`.
fn distinct_metrics(metric_of_hour: &[u8; 24], from: Seconds, to: Seconds) -> Vec<usize> {
    let mut ms: Vec<usize> = hours_between(from, to)
        .map(|h| metric_of_hour[h as usize] as usize)
        .collect();
    ms.sort_unstable();
    ms.dedup();
    ms
}

/// Travel times of a run: fixed, or hourly (see the module docs).
pub struct TravelTimes {
    inner: Inner,
}

enum Inner {
    Fixed(Arc<dyn TravelTimeOracle>),
    Hourly(Hourly),
}

struct Hourly {
    /// Distinct metrics (hours with identical times share one).
    metrics: Vec<Arc<RoadNetwork>>,
    metric_of_hour: [u8; 24],
    lower: Arc<dyn TravelTimeOracle>,
    /// The instants the lower metric covers (`None`: all).
    span: Option<(Seconds, Seconds)>,
    backend: Backend,
    budget: u64,
    cache: Mutex<Cache>,
}

#[derive(Default)]
struct Cache {
    built: Vec<Option<Arc<dyn TravelTimeOracle>>>,
    last_use: Vec<u64>,
    clock: u64,
    builds: u64,
    build_s: f64,
    peak_bytes: u64,
}

/// What a [`TravelTimes`] holds and has built.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TimesStats {
    /// Distinct metrics (1 for fixed times).
    pub metrics: usize,
    /// Oracles built so far (the lower metric's excluded).
    pub builds: u64,
    /// Their build wall time, s.
    pub build_s: f64,
    /// Bytes of the oracles held now, the lower metric's included.
    pub bytes: u64,
    /// Most bytes held at once.
    pub peak_bytes: u64,
}

impl TravelTimes {
    /// One oracle for every hour.
    pub fn fixed(oracle: Arc<dyn TravelTimeOracle>) -> Self {
        TravelTimes {
            inner: Inner::Fixed(oracle),
        }
    }

    /// A profile of 24 hourly networks (`hours[h]` for hour `h`, all of one topology), each
    /// hour's oracle of `backend` built on first use, within `budget` bytes in all. The lower
    /// metric's oracle is built now. A budget that cannot hold the lower metric and two hours
    /// (an epoch near an hour change uses two) is [`NetworkError::OracleMemory`].
    pub fn hourly(
        hours: Vec<RoadNetwork>,
        backend: Backend,
        budget: u64,
    ) -> Result<Self, NetworkError> {
        Self::hourly_over(hours, backend, budget, None)
    }

    /// [`TravelTimes::hourly`] for legs that depart only from `span.0` to `span.1`: the
    /// lower metric is the minimum over those hours alone (tighter bounds; all 24 hours
    /// with `None`). A view whose horizon leaves the span counts a fallback
    /// ([`Times::fallbacks`]), so a span too short shows rather than passing silently.
    pub fn hourly_over(
        hours: Vec<RoadNetwork>,
        backend: Backend,
        budget: u64,
        span: Option<(Seconds, Seconds)>,
    ) -> Result<Self, NetworkError> {
        let profile_error = |problem: String| NetworkError::Profile {
            source_name: hours
                .first()
                .map_or(String::new(), |n| n.name().to_string()),
            problem,
        };
        if hours.len() != 24 {
            return Err(profile_error(format!("{} hours, not 24", hours.len())));
        }
        if let Some(h) = hours.iter().position(|n| !n.same_topology(&hours[0])) {
            return Err(profile_error(format!(
                "hour {h} has other nodes or edges than hour 0"
            )));
        }
        let n = hours[0].num_nodes();
        let backend = resolve(n, backend, budget / 3)?;
        let mut metrics: Vec<Arc<RoadNetwork>> = Vec::new();
        let mut metric_of_hour = [0u8; 24];
        for (h, net) in hours.into_iter().enumerate() {
            let same = metrics
                .iter()
                .position(|m| m.edge_times_ms() == net.edge_times_ms());
            metric_of_hour[h] = match same {
                Some(m) => m as u8,
                None => {
                    metrics.push(Arc::new(net));
                    (metrics.len() - 1) as u8
                }
            };
        }
        let in_span: Vec<usize> = match span {
            None => (0..metrics.len()).collect(),
            Some((from, to)) => distinct_metrics(&metric_of_hour, from, to),
        };
        let min_ms: Vec<u32> = (0..metrics[0].num_edges())
            .map(|e| {
                in_span
                    .iter()
                    .map(|&m| metrics[m].edge_times_ms()[e])
                    .min()
                    .unwrap_or(1)
            })
            .collect();
        let lower_net = metrics[0]
            .with_edge_times(min_ms)
            .expect("edgewise minimum of one topology's positive times");
        let lower = build(Arc::new(lower_net), backend);
        let k = metrics.len();
        let cache = Cache {
            built: vec![None; k],
            last_use: vec![0; k],
            peak_bytes: lower.memory_bytes(),
            ..Cache::default()
        };
        Ok(TravelTimes {
            inner: Inner::Hourly(Hourly {
                metrics,
                metric_of_hour,
                lower,
                span,
                backend,
                budget,
                cache: Mutex::new(cache),
            }),
        })
    }

    /// Whether every hour has the same times.
    pub fn is_fixed(&self) -> bool {
        matches!(self.inner, Inner::Fixed(_))
    }

    /// The network's topology, coordinates and lengths (for hourly times: with the lower
    /// metric's times).
    pub fn network(&self) -> &RoadNetwork {
        match &self.inner {
            Inner::Fixed(o) => o.network(),
            Inner::Hourly(h) => h.lower.network(),
        }
    }

    /// The network whose edge times hour `h` uses.
    pub fn hour_network(&self, h: u8) -> &RoadNetwork {
        match &self.inner {
            Inner::Fixed(o) => o.network(),
            Inner::Hourly(x) => &x.metrics[x.metric_of_hour[h as usize % 24] as usize],
        }
    }

    /// The oracle of the lower metric (the fixed oracle itself for fixed times).
    pub fn lower(&self) -> &dyn TravelTimeOracle {
        match &self.inner {
            Inner::Fixed(o) => o.as_ref(),
            Inner::Hourly(h) => h.lower.as_ref(),
        }
    }

    /// The oracle of hour `h`, built if it is not held (dropping least recently used ones
    /// beyond the budget).
    pub fn oracle_for_hour(&self, h: u8) -> Arc<dyn TravelTimeOracle> {
        match &self.inner {
            Inner::Fixed(o) => o.clone(),
            Inner::Hourly(x) => x.oracle(x.metric_of_hour[h as usize % 24] as usize),
        }
    }

    /// The oracle for a leg departing at `t` (see [`TravelTimes::oracle_for_hour`]).
    pub fn oracle_at(&self, t: Seconds) -> Arc<dyn TravelTimeOracle> {
        self.oracle_for_hour(hour_of(t))
    }

    /// An epoch's view: every hour from `from` to `to` resolved now (built where needed), so
    /// that queries inside the epoch's parallel work never build.
    pub fn view(&self, from: Seconds, to: Seconds) -> Times<'_> {
        match &self.inner {
            Inner::Fixed(o) => Times::fixed(o.as_ref()),
            Inner::Hourly(x) => {
                let slots: Vec<OnceLock<Arc<dyn TravelTimeOracle>>> =
                    (0..x.metrics.len()).map(|_| OnceLock::new()).collect();
                for m in x.metrics_between(from, to) {
                    let _ = slots[m].set(x.oracle(m));
                }
                let hour = |t: Seconds| t.millis().div_euclid(HOUR_MS);
                let outside = x
                    .span
                    .is_some_and(|(a, b)| hour(from) < hour(a) || hour(to) > hour(b));
                Times {
                    src: Src::Hourly {
                        x,
                        slots,
                        fallbacks: AtomicU64::new(u64::from(outside)),
                    },
                }
            }
        }
    }

    /// Short backend name (with `hourly` for a profile).
    pub fn backend(&self) -> String {
        match &self.inner {
            Inner::Fixed(o) => o.backend().to_string(),
            Inner::Hourly(h) => format!("{} (hourly)", h.lower.backend()),
        }
    }

    /// What is held and has been built.
    pub fn stats(&self) -> TimesStats {
        match &self.inner {
            Inner::Fixed(o) => TimesStats {
                metrics: 1,
                builds: 0,
                build_s: 0.0,
                bytes: o.memory_bytes(),
                peak_bytes: o.memory_bytes(),
            },
            Inner::Hourly(h) => {
                let c = h.cache.lock().expect("oracle cache lock");
                TimesStats {
                    metrics: h.metrics.len(),
                    builds: c.builds,
                    build_s: c.build_s,
                    bytes: h.held_bytes(&c),
                    peak_bytes: c.peak_bytes,
                }
            }
        }
    }
}

impl Hourly {
    fn held_bytes(&self, c: &Cache) -> u64 {
        self.lower.memory_bytes()
            + c.built
                .iter()
                .flatten()
                .map(|o| o.memory_bytes())
                .sum::<u64>()
    }

    /// The metrics of every hour from `from` to `to`.
    fn metrics_between(&self, from: Seconds, to: Seconds) -> Vec<usize> {
        distinct_metrics(&self.metric_of_hour, from, to)
    }

    fn oracle(&self, m: usize) -> Arc<dyn TravelTimeOracle> {
        let mut c = self.cache.lock().expect("oracle cache lock");
        c.clock += 1;
        let now = c.clock;
        c.last_use[m] = now;
        if let Some(o) = &c.built[m] {
            return o.clone();
        }
        let t = Instant::now();
        let o = build(self.metrics[m].clone(), self.backend);
        c.build_s += t.elapsed().as_secs_f64();
        c.builds += 1;
        c.built[m] = Some(o.clone());
        while self.held_bytes(&c) > self.budget {
            let victim = (0..c.built.len())
                .filter(|&k| k != m && c.built[k].is_some())
                .min_by_key(|&k| c.last_use[k]);
            match victim {
                Some(k) => c.built[k] = None,
                None => break,
            }
        }
        let held = self.held_bytes(&c);
        c.peak_bytes = c.peak_bytes.max(held);
        o
    }

    /// Whether every hour from `from` to `to` uses one metric (allocation-free: asked per
    /// request–vehicle pair by the feasibility cache).
    fn constant_between(&self, from: Seconds, to: Seconds) -> bool {
        let m = self.metric_of_hour[hour_of(from) as usize];
        hours_between(from, to).all(|h| self.metric_of_hour[h as usize] == m)
    }
}

/// An epoch's travel times: the oracle for a leg departing at any instant of the epoch's
/// horizon, and the lower metric. Cheap to query from many threads.
pub struct Times<'a> {
    src: Src<'a>,
}

enum Src<'a> {
    Fixed(&'a dyn TravelTimeOracle),
    Hourly {
        x: &'a Hourly,
        slots: Vec<OnceLock<Arc<dyn TravelTimeOracle>>>,
        fallbacks: AtomicU64,
    },
}

impl<'a> Times<'a> {
    /// One oracle for every instant.
    pub fn fixed(oracle: &'a dyn TravelTimeOracle) -> Self {
        Times {
            src: Src::Fixed(oracle),
        }
    }

    /// Whether every instant has the same times.
    pub fn is_fixed(&self) -> bool {
        matches!(self.src, Src::Fixed(_))
    }

    /// The oracle for a leg departing at `t`. An hour outside the view's horizon is answered
    /// by plain Dijkstra on that hour's network (exact, slow, and counted in
    /// [`Times::fallbacks`]: a horizon computed too short, never expected).
    pub fn at(&self, t: Seconds) -> &dyn TravelTimeOracle {
        match &self.src {
            Src::Fixed(o) => *o,
            Src::Hourly {
                x,
                slots,
                fallbacks,
            } => {
                let m = x.metric_of_hour[hour_of(t) as usize] as usize;
                slots[m]
                    .get_or_init(|| {
                        fallbacks.fetch_add(1, Ordering::Relaxed);
                        Arc::new(DijkstraOracle::new(x.metrics[m].clone()))
                    })
                    .as_ref()
            }
        }
    }

    /// The lower metric: no leg, whenever it starts, is faster than its time here.
    pub fn lower(&self) -> &dyn TravelTimeOracle {
        match &self.src {
            Src::Fixed(o) => *o,
            Src::Hourly { x, .. } => x.lower.as_ref(),
        }
    }

    /// A small key of the metric a leg departing at `t` uses: equal keys, equal times (always
    /// 0 for fixed times).
    #[inline]
    pub fn metric_key(&self, t: Seconds) -> u8 {
        match &self.src {
            Src::Fixed(_) => 0,
            Src::Hourly { x, .. } => x.metric_of_hour[hour_of(t) as usize],
        }
    }

    /// Whether every instant from `from` to `to` has the same times (always, for fixed ones).
    pub fn constant_between(&self, from: Seconds, to: Seconds) -> bool {
        match &self.src {
            Src::Fixed(_) => true,
            Src::Hourly { x, .. } => x.constant_between(from, to),
        }
    }

    /// The network (topology, coordinates, lengths).
    pub fn network(&self) -> &RoadNetwork {
        self.lower().network()
    }

    /// Queries answered outside the resolved horizon (see [`Times::at`]), plus one if the
    /// horizon leaves the span the lower metric covers ([`TravelTimes::hourly_over`]).
    pub fn fallbacks(&self) -> u64 {
        match &self.src {
            Src::Fixed(_) => 0,
            Src::Hourly { fallbacks, .. } => fallbacks.load(Ordering::Relaxed),
        }
    }
}

impl<'a> From<&'a dyn TravelTimeOracle> for Times<'a> {
    fn from(o: &'a dyn TravelTimeOracle) -> Self {
        Times::fixed(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import;
    use crate::types::NodeId;

    fn scaled(net: &RoadNetwork, f: u32) -> RoadNetwork {
        let t = net.edge_times_ms().iter().map(|&x| x * f).collect();
        net.with_edge_times(t).expect("scaled times")
    }

    #[test]
    fn hours_change_at_the_full_hour() {
        assert_eq!(hour_of(Seconds::new(7 * 3600 + 3599)), 7);
        assert_eq!(hour_of(Seconds::new(8 * 3600)), 8);
        assert_eq!(hour_of(Seconds::new(24 * 3600 + 5)), 0);
    }

    #[test]
    fn each_leg_takes_its_departure_hours_times_and_the_lower_metric_bounds_all() {
        let (net, _) = import::load("grid:5x5", &Default::default()).expect("grid");
        let hours: Vec<RoadNetwork> = (0..24)
            .map(|h| {
                let f = match h {
                    7..=9 => 3,
                    12..=13 => 2,
                    _ => 1,
                };
                scaled(&net, f)
            })
            .collect();
        let times = TravelTimes::hourly(hours, Backend::Matrix, u64::MAX).expect("hourly");
        assert_eq!(times.stats().metrics, 3);
        let view = times.view(Seconds::new(6 * 3600), Seconds::new(8 * 3600));
        let (a, b) = (NodeId(0), NodeId(24));
        let off = view.at(Seconds::new(7 * 3600 - 1)).tt(a, b);
        let peak = view.at(Seconds::new(7 * 3600)).tt(a, b);
        assert_eq!(peak.millis(), 3 * off.millis());
        assert_eq!(view.lower().tt(a, b), off);
        assert!(view.constant_between(Seconds::new(7 * 3600), Seconds::new(9 * 3600)));
        assert!(!view.constant_between(Seconds::new(6 * 3600), Seconds::new(7 * 3600)));
        assert_eq!(view.fallbacks(), 0);
        // Hour 12 is outside the view: answered exactly, and counted.
        assert_eq!(
            view.at(Seconds::new(12 * 3600)).tt(a, b).millis(),
            2 * off.millis()
        );
        assert_eq!(view.fallbacks(), 1);
    }

    #[test]
    fn the_budget_drops_the_least_recently_used_hour() {
        let (net, _) = import::load("grid:6x6", &Default::default()).expect("grid");
        let hours: Vec<RoadNetwork> = (0..24).map(|h| scaled(&net, 1 + h % 3)).collect();
        let table = super::super::matrix_bytes(36);
        let times = TravelTimes::hourly(hours, Backend::Matrix, 3 * table).expect("hourly");
        for h in 0..24 {
            times.oracle_for_hour(h);
        }
        let s = times.stats();
        assert_eq!(s.metrics, 3);
        assert!(s.bytes <= 3 * table && s.peak_bytes <= 3 * table, "{s:?}");
        assert!(s.builds > 3, "hours evicted and rebuilt: {s:?}");
    }
}
