//! The dispatcher's configuration: a typed struct read from TOML (unknown keys rejected).

use serde::{Deserialize, Serialize};
use std::fmt;

/// How the route planner checks deadlines while enumerating stop orders.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pruning {
    /// PNAS: a deadline is checked when the route reaches that stop.
    #[default]
    AtArrival,
    /// Liu & Samaranayake: after each stop, every remaining stop is checked against a lower
    /// bound of its arrival time; the branch is pruned at the first violation. Exact.
    Proactive,
}

/// Route planner options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Exhaustive search when a route has at most this many stops; insertion heuristic above.
    pub exhaustive_max_stops: usize,
    /// Deadline-check strategy of the exhaustive search.
    pub pruning: Pruning,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            exhaustive_max_stops: 12,
            pruning: Pruning::AtArrival,
        }
    }
}

/// Assignment ILP solver options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverConfig {
    /// Wall-clock limit of each MIP stage in seconds (0 = none). The LP relaxation is not
    /// limited; when the limit stops a MIP, the best of the greedy, the LP-guided greedy and
    /// HiGHS's incumbent is used and the gap to the LP bound reported. When it binds, results
    /// depend on machine speed and load, so runs are no longer byte-reproducible; use
    /// `node_limit` for a budget that is.
    pub time_limit_s: f64,
    /// Branch-and-bound node limit of each MIP stage (0 = none): a deterministic budget, the
    /// same answer on every machine.
    pub node_limit: u32,
    /// Relative MIP gap at which HiGHS may stop.
    pub mip_gap: f64,
    /// HiGHS threads (1 keeps results deterministic).
    pub threads: u32,
}

impl Default for SolverConfig {
    fn default() -> Self {
        SolverConfig {
            time_limit_s: 0.0,
            node_limit: 0,
            mip_gap: 1e-9,
            threads: 1,
        }
    }
}

/// How the RV work is split across workers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Partition {
    /// No explicit partition: requests are spread over the thread pool one by one (PNAS).
    #[default]
    None,
    /// k-means on request origins, k = workers; each worker gets a self-contained package.
    Kmeans,
    /// Requests dealt out in turn; each worker gets a self-contained package.
    RoundRobin,
}

/// Which rebalancing policy to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RebalancerKind {
    /// No rebalancing.
    None,
    /// PNAS: shared targets, rebalancing vehicles re-routed every epoch.
    #[default]
    Pnas,
    /// Liu & Samaranayake: one-to-one, capped by sampling, no re-routing.
    OneToOne,
    /// One-to-one plus virtual requests from historical demand.
    Proactive,
}

/// Caps of the one-to-one rebalancing (paper defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OneToOneConfig {
    /// At most this many target requests (sampled if more).
    pub r_max: usize,
    /// At most this many vehicles …
    pub v_max: usize,
    /// … and at most γ per target.
    pub gamma: f64,
}

impl Default for OneToOneConfig {
    fn default() -> Self {
        OneToOneConfig {
            r_max: 600,
            v_max: 300,
            gamma: 3.0,
        }
    }
}

/// Proactive rebalancing parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProactiveConfig {
    /// Walking range α in metres; `k = area / (2π α²)` clusters.
    pub alpha_m: f64,
    /// Number of clusters (0 = from α).
    pub clusters: usize,
    /// Keep virtual requests with marginal probability ≥ this.
    pub p_min: f64,
    /// Interval length of the history model, seconds.
    pub interval_s: f64,
    /// Virtual requests are those of the interval containing `now + lookahead_s`.
    pub lookahead_s: f64,
    /// Skip a cluster with an idle vehicle within this fraction of Ω of its representative.
    pub idle_range_factor: f64,
}

impl Default for ProactiveConfig {
    fn default() -> Self {
        ProactiveConfig {
            alpha_m: 400.0,
            clusters: 0,
            p_min: 0.75,
            interval_s: 300.0,
            lookahead_s: 0.0,
            idle_range_factor: 0.5,
        }
    }
}

/// Everything the dispatcher is configured with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DispatchConfig {
    /// Ω: pickup by `t_r + Ω`, seconds.
    pub max_wait_s: f64,
    /// Δ: drop-off by `t_r + t*_r + Δ`, seconds (total delay, wait included).
    pub max_delay_s: f64,
    /// Penalty per unassigned request in the ILP, seconds of delay.
    pub c_ko_s: f64,
    /// Largest trip considered (0 = vehicle capacity).
    pub max_trip_size: usize,
    /// Keep only the nearest N candidate vehicles per request (0 = all).
    pub max_vehicles_per_request: usize,
    /// Keep only the nearest N requests per vehicle in the RV graph (0 = all).
    pub max_requests_per_vehicle: usize,
    /// RTV search budget per vehicle, milliseconds (0 = none: exact).
    pub rtv_budget_ms: u64,
    /// Route planner.
    pub planner: PlannerConfig,
    /// ILP solver.
    pub solver: SolverConfig,
    /// Feasibility cache of single-request trips (exact while travel times do not decrease).
    pub cache: bool,
    /// How RV work is split.
    pub partition: Partition,
    /// Workers for the partitioned RV step (0 = the thread pool's size).
    pub workers: usize,
    /// Rebalancing policy.
    pub rebalancer: RebalancerKind,
    /// One-to-one caps.
    pub one_to_one: OneToOneConfig,
    /// Proactive rebalancing.
    pub proactive: ProactiveConfig,
    /// Seed of the rebalancing samples and the request k-means.
    pub seed: u64,
}

impl Default for DispatchConfig {
    fn default() -> Self {
        DispatchConfig {
            max_wait_s: 300.0,
            max_delay_s: 600.0,
            c_ko_s: 10_000.0,
            max_trip_size: 0,
            max_vehicles_per_request: 0,
            max_requests_per_vehicle: 0,
            rtv_budget_ms: 0,
            planner: PlannerConfig::default(),
            solver: SolverConfig::default(),
            cache: false,
            partition: Partition::None,
            workers: 0,
            rebalancer: RebalancerKind::Pnas,
            one_to_one: OneToOneConfig::default(),
            proactive: ProactiveConfig::default(),
            seed: 1,
        }
    }
}

/// A configuration value that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("config key `{key}`: {problem}")]
pub struct ConfigError {
    /// The key.
    pub key: String,
    /// What is wrong.
    pub problem: String,
}

impl DispatchConfig {
    /// Checks values and their consistency.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let err = |k: &str, p: String| {
            Err(ConfigError {
                key: k.into(),
                problem: p,
            })
        };
        let finite_pos = |x: f64| x.is_finite() && x > 0.0;
        if !finite_pos(self.max_wait_s) {
            return err(
                "max_wait_s",
                format!("{} must be positive", self.max_wait_s),
            );
        }
        if !finite_pos(self.max_delay_s) {
            return err(
                "max_delay_s",
                format!("{} must be positive", self.max_delay_s),
            );
        }
        if self.max_delay_s < self.max_wait_s {
            return err(
                "max_delay_s",
                format!(
                    "Δ = {} is less than Ω = {}: total delay includes the wait",
                    self.max_delay_s, self.max_wait_s
                ),
            );
        }
        if !finite_pos(self.c_ko_s) {
            return err("c_ko_s", format!("{} must be positive", self.c_ko_s));
        }
        if !(self.solver.time_limit_s.is_finite() && self.solver.time_limit_s >= 0.0) {
            return err("solver.time_limit_s", "must be ≥ 0".into());
        }
        if !(self.solver.mip_gap.is_finite() && self.solver.mip_gap >= 0.0) {
            return err("solver.mip_gap", "must be ≥ 0".into());
        }
        if self.solver.threads == 0 {
            return err("solver.threads", "must be ≥ 1".into());
        }
        let p = &self.proactive;
        if !(p.p_min > 0.0 && p.p_min <= 1.0) {
            return err("proactive.p_min", format!("{} is not in (0, 1]", p.p_min));
        }
        if !(p.interval_s.is_finite() && p.interval_s >= 1.0) {
            return err("proactive.interval_s", "must be at least 1 s".into());
        }
        if !(p.alpha_m.is_finite() && p.alpha_m > 0.0) {
            return err("proactive.alpha_m", "must be positive".into());
        }
        if !(p.lookahead_s.is_finite() && p.lookahead_s >= 0.0) {
            return err("proactive.lookahead_s", "must be ≥ 0".into());
        }
        if !(p.idle_range_factor.is_finite() && p.idle_range_factor >= 0.0) {
            return err("proactive.idle_range_factor", "must be ≥ 0".into());
        }
        let o = &self.one_to_one;
        if o.r_max == 0 || o.v_max == 0 || !(o.gamma.is_finite() && o.gamma > 0.0) {
            return err(
                "one_to_one",
                "r_max, v_max and gamma must be positive".into(),
            );
        }
        if !(2..=32).contains(&self.planner.exhaustive_max_stops) {
            return err("planner.exhaustive_max_stops", "must be in 2..=32".into());
        }
        Ok(())
    }
}

impl fmt::Display for Pruning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Pruning::AtArrival => "at-arrival",
            Pruning::Proactive => "proactive",
        })
    }
}
