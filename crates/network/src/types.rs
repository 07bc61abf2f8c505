//! Newtypes shared by the whole pipeline: node ids and fixed-point seconds.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::{Add, AddAssign, Sub, SubAssign};

/// Dense index of a node in a [`crate::RoadNetwork`] (`0..n`).
///
/// This is *not* the id the input file used; see [`crate::RoadNetwork::external_id`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct NodeId(pub u32);

impl NodeId {
    /// The index as `usize`, for indexing arrays.
    #[inline]
    pub fn idx(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for NodeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.0)
    }
}

/// A time instant (seconds of the simulated day) or a duration, in fixed point with
/// **millisecond** resolution.
///
/// All travel times, deadlines and delays in ridepool are `Seconds`. Integer arithmetic keeps
/// shortest-path sums exact and results bit-for-bit reproducible.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Seconds(i64);

impl Seconds {
    /// Zero.
    pub const ZERO: Seconds = Seconds(0);
    /// A value larger than any reachable time (used for "unreachable").
    pub const INFINITY: Seconds = Seconds(i64::MAX / 4);

    /// From whole seconds.
    #[inline]
    pub const fn new(s: i64) -> Self {
        Seconds(s * 1000)
    }
    /// From milliseconds.
    #[inline]
    pub const fn from_millis(ms: i64) -> Self {
        Seconds(ms)
    }
    /// From fractional seconds, rounded to the nearest millisecond.
    #[inline]
    pub fn from_secs_f64(s: f64) -> Self {
        Seconds((s * 1000.0).round() as i64)
    }
    /// Milliseconds.
    #[inline]
    pub const fn millis(self) -> i64 {
        self.0
    }
    /// Fractional seconds.
    #[inline]
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 / 1000.0
    }
    /// Whether this is [`Seconds::INFINITY`] or beyond.
    #[inline]
    pub fn is_infinite(self) -> bool {
        self.0 >= Self::INFINITY.0
    }
}

impl Add for Seconds {
    type Output = Seconds;
    #[inline]
    fn add(self, o: Seconds) -> Seconds {
        Seconds(self.0 + o.0)
    }
}
impl AddAssign for Seconds {
    #[inline]
    fn add_assign(&mut self, o: Seconds) {
        self.0 += o.0;
    }
}
impl Sub for Seconds {
    type Output = Seconds;
    #[inline]
    fn sub(self, o: Seconds) -> Seconds {
        Seconds(self.0 - o.0)
    }
}
impl SubAssign for Seconds {
    #[inline]
    fn sub_assign(&mut self, o: Seconds) {
        self.0 -= o.0;
    }
}
impl std::iter::Sum for Seconds {
    fn sum<I: Iterator<Item = Seconds>>(iter: I) -> Seconds {
        Seconds(iter.map(|s| s.0).sum())
    }
}

impl fmt::Display for Seconds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_infinite() {
            return write!(f, "inf");
        }
        write!(f, "{:.3}", self.as_secs_f64())
    }
}

/// A WGS84 coordinate in degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LatLon {
    /// Latitude, degrees north.
    pub lat: f64,
    /// Longitude, degrees east.
    pub lon: f64,
}

impl LatLon {
    /// Great-circle distance in metres (haversine, mean Earth radius).
    pub fn haversine_m(self, o: LatLon) -> f64 {
        const R: f64 = 6_371_008.8;
        let (p1, p2) = (self.lat.to_radians(), o.lat.to_radians());
        let dp = p2 - p1;
        let dl = (o.lon - self.lon).to_radians();
        let a = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
        2.0 * R * a.sqrt().asin()
    }

    /// Whether both parts are finite and in the WGS84 range.
    pub fn is_valid(self) -> bool {
        self.lat.is_finite()
            && self.lon.is_finite()
            && (-90.0..=90.0).contains(&self.lat)
            && (-180.0..=180.0).contains(&self.lon)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_fixed_point() {
        assert_eq!(Seconds::new(3).millis(), 3000);
        assert_eq!(Seconds::from_secs_f64(1.2345).millis(), 1235);
        assert_eq!(format!("{}", Seconds::from_millis(1500)), "1.500");
        assert!(Seconds::INFINITY.is_infinite());
    }

    #[test]
    fn haversine_one_degree_latitude() {
        let a = LatLon {
            lat: 40.0,
            lon: -74.0,
        };
        let b = LatLon {
            lat: 41.0,
            lon: -74.0,
        };
        let d = a.haversine_m(b);
        assert!((d - 111_195.0).abs() < 50.0, "{d}");
    }
}
