//! The dispatcher's configuration, in three parts:
//!
//! * [`Techniques`]: which of the paper's techniques are on (deadline checks, feasibility
//!   cache, RV partition, rebalancing policy); a method is a preset of these;
//! * [`DispatchTuning`]: every numeric knob (penalty, caps, budgets, planner, solver,
//!   rebalancing parameters), read from TOML as the scenario's `[dispatch]` table (unknown keys
//!   rejected, absent keys at their defaults). **This is the one definition of each knob**:
//!   adding one is a field here (with its default and its check in [`DispatchTuning::validate`])
//!   plus its use;
//! * [`ServiceLimits`]: Ω and Δ, as [`Seconds`], built once per run. The dispatcher does not
//!   read them for deadlines (those travel with each request in the snapshot); they set the
//!   proactive rebalancer's idle range, and the simulator stamps the deadlines with them.

use ridepool_network::Seconds;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Parses a kebab-case variant name the way the TOML does (one spelling for flags and files);
/// the error lists the choices.
fn from_kebab<T: serde::de::DeserializeOwned>(s: &str, choices: &str) -> Result<T, String> {
    use serde::de::IntoDeserializer;
    let de: serde::de::value::StrDeserializer<'_, serde::de::value::Error> = s.into_deserializer();
    T::deserialize(de).map_err(|_| format!("`{s}`: use {choices}"))
}

/// How the route planner checks deadlines while enumerating stop orders.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pruning {
    /// PNAS: a deadline is checked when the route reaches that stop.
    #[default]
    AtArrival,
    /// Liu & Samaranayake's "proactive constraint checks": after each stop, every remaining
    /// stop is checked against a lower bound of its arrival time; the branch is pruned at the
    /// first violation. Exact (it prunes only branches with no feasible completion).
    LookAhead,
}

impl std::str::FromStr for Pruning {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        from_kebab(s, "at-arrival or look-ahead")
    }
}

impl fmt::Display for Pruning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Pruning::AtArrival => "at-arrival",
            Pruning::LookAhead => "look-ahead",
        })
    }
}

/// How the RV work is split across workers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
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

impl std::str::FromStr for Partition {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        from_kebab(s, "none, kmeans or round-robin")
    }
}

impl fmt::Display for Partition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Partition::None => "none",
            Partition::Kmeans => "kmeans",
            Partition::RoundRobin => "round-robin",
        })
    }
}

/// Which rebalancing policy to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RebalancerKind {
    /// No rebalancing.
    None,
    /// PNAS: shared targets, rebalancing vehicles re-routed every epoch.
    #[default]
    Pnas,
    /// Liu & Samaranayake: one-to-one, capped by sampling, no re-routing.
    OneToOne,
    /// One-to-one plus virtual requests from historical demand (needs a history model).
    Proactive,
}

impl std::str::FromStr for RebalancerKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        from_kebab(s, "none, pnas, one-to-one or proactive")
    }
}

impl fmt::Display for RebalancerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RebalancerKind::None => "none",
            RebalancerKind::Pnas => "pnas",
            RebalancerKind::OneToOne => "one-to-one",
            RebalancerKind::Proactive => "proactive",
        })
    }
}

/// The techniques of one run (a method's preset with any overrides applied).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Techniques {
    /// Deadline checks of the exhaustive route search.
    pub pruning: Pruning,
    /// Feasibility cache of single-request trips (exact while travel times do not decrease).
    pub cache: bool,
    /// How RV work is split.
    pub partition: Partition,
    /// Rebalancing policy.
    pub rebalancer: RebalancerKind,
}

/// Route planner options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Exhaustive search when a route has at most this many stops; insertion heuristic above.
    pub exhaustive_max_stops: usize,
    /// Before planning a trip for a vehicle with passengers on board, test its own stops
    /// without them, and skip the trip if they cannot be served in time (exact: such a trip
    /// is infeasible; it changes only the work, `crate::planner` `relaxed`). Off only to
    /// show that.
    pub refute_without_passengers: bool,
    /// Where a vehicle's state moved on from the last epoch in a way that provably keeps a
    /// trip's cheapest order (same passengers, no stop reached earlier, that order starting
    /// where the least shift is), take that order again instead of searching (exact: the
    /// search would return it; fixed times only; `crate::reuse`). Off only to show that.
    pub reuse_orders: bool,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            exhaustive_max_stops: 12,
            refute_without_passengers: true,
            reuse_orders: true,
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

/// Every numeric knob of the dispatcher: the scenario's `[dispatch]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DispatchTuning {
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
    /// Workers for the partitioned RV step (0 = the thread pool's size).
    pub workers: usize,
    /// One-to-one caps.
    pub one_to_one: OneToOneConfig,
    /// Proactive rebalancing.
    pub proactive: ProactiveConfig,
}

impl Default for DispatchTuning {
    fn default() -> Self {
        DispatchTuning {
            c_ko_s: 10_000.0,
            max_trip_size: 0,
            max_vehicles_per_request: 0,
            max_requests_per_vehicle: 0,
            rtv_budget_ms: 0,
            planner: PlannerConfig::default(),
            solver: SolverConfig::default(),
            workers: 0,
            one_to_one: OneToOneConfig::default(),
            proactive: ProactiveConfig::default(),
        }
    }
}

/// A configuration value that cannot be used; `key` is relative to the `[dispatch]` table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("config key `{key}`: {problem}")]
pub struct ConfigError {
    /// The key.
    pub key: String,
    /// What is wrong.
    pub problem: String,
}

impl DispatchTuning {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let err = |k: &str, p: String| {
            Err(ConfigError {
                key: k.into(),
                problem: p,
            })
        };
        if !(self.c_ko_s.is_finite() && self.c_ko_s > 0.0) {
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

/// Ω and Δ of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ServiceLimits {
    /// Ω: pickup by `t_r + Ω`.
    pub max_wait: Seconds,
    /// Δ: drop-off by `t_r + t*_r + Δ` (total delay, wait included).
    pub max_delay: Seconds,
}

impl Default for ServiceLimits {
    fn default() -> Self {
        ServiceLimits {
            max_wait: Seconds::new(300),
            max_delay: Seconds::new(600),
        }
    }
}

impl ServiceLimits {
    /// From seconds, checked: both positive and finite, Δ ≥ Ω. The error names the key
    /// (`max_wait_s` or `max_delay_s`).
    pub fn from_secs(max_wait_s: f64, max_delay_s: f64) -> Result<Self, ConfigError> {
        let err = |k: &str, p: String| {
            Err(ConfigError {
                key: k.into(),
                problem: p,
            })
        };
        let finite_pos = |x: f64| x.is_finite() && x > 0.0;
        if !finite_pos(max_wait_s) {
            return err("max_wait_s", format!("{max_wait_s} must be positive"));
        }
        if !finite_pos(max_delay_s) {
            return err("max_delay_s", format!("{max_delay_s} must be positive"));
        }
        if max_delay_s < max_wait_s {
            return err(
                "max_delay_s",
                format!(
                    "Δ = {max_delay_s} is less than Ω = {max_wait_s}: total delay includes the wait"
                ),
            );
        }
        Ok(ServiceLimits {
            max_wait: Seconds::from_secs_f64(max_wait_s),
            max_delay: Seconds::from_secs_f64(max_delay_s),
        })
    }
}

/// Everything the dispatcher is configured with.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DispatchConfig {
    /// The techniques.
    pub techniques: Techniques,
    /// The knobs.
    pub tuning: DispatchTuning,
    /// Ω and Δ.
    pub limits: ServiceLimits,
    /// Seed of the rebalancing samples and the request k-means (the scenario's dispatch
    /// stream).
    pub seed: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_parse_like_the_toml_and_name_the_choices() {
        for p in [Pruning::AtArrival, Pruning::LookAhead] {
            assert_eq!(p.to_string().parse::<Pruning>(), Ok(p));
        }
        for p in [Partition::None, Partition::Kmeans, Partition::RoundRobin] {
            assert_eq!(p.to_string().parse::<Partition>(), Ok(p));
        }
        for r in [
            RebalancerKind::None,
            RebalancerKind::Pnas,
            RebalancerKind::OneToOne,
            RebalancerKind::Proactive,
        ] {
            assert_eq!(r.to_string().parse::<RebalancerKind>(), Ok(r));
        }
        assert_eq!(
            "proactive".parse::<Pruning>(),
            Err("`proactive`: use at-arrival or look-ahead".to_string())
        );
    }
}
