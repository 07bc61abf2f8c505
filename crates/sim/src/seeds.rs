//! Every random stream of a run, derived from the scenario's one seed — here and nowhere
//! else. Each consumer seeds its own generator (ChaCha8, or Xoshiro for k-means) from its
//! field, so the streams are independent of the order in which they are used.
//!
//! | stream | used by | derivation |
//! |---|---|---|
//! | `fleet` | initial vehicle nodes | `seed ^ 0xF1EE_7000_0000_0001` |
//! | `trip_sampling` | `sample` (keep each trip with probability p) | `seed` |
//! | `demand` | uniform and zone synthesis; synthesized history days take SplitMix64 steps from it (`history_seeds`), all different from it | `seed` |
//! | `history_clusters` | k-means of the network's nodes (proactive rebalancing) | `seed` |
//! | `dispatch` | request k-means of the RV partition; one-to-one sampling (mixed with the epoch time there) | `seed` |
//!
//! The streams that equal `seed` feed different generators for different purposes; they
//! were kept so that results published before this module existed reproduce byte for byte.

/// The random streams of one run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Seeds {
    /// Initial vehicle placement.
    pub fleet: u64,
    /// Down-sampling of trip files.
    pub trip_sampling: u64,
    /// Synthetic demand (and, by SplitMix64 steps, synthesized history days).
    pub demand: u64,
    /// Node clusters of the history model.
    pub history_clusters: u64,
    /// The dispatcher: RV partition k-means and one-to-one sampling.
    pub dispatch: u64,
}

/// Salt so that fleet placement and demand use different random streams from one seed.
const FLEET_SALT: u64 = 0xF1EE_7000_0000_0001;

impl Seeds {
    /// The streams of scenario seed `seed`.
    pub fn from_seed(seed: u64) -> Self {
        Seeds {
            fleet: seed ^ FLEET_SALT,
            trip_sampling: seed,
            demand: seed,
            history_clusters: seed,
            dispatch: seed,
        }
    }
}
