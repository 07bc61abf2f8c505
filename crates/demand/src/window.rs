//! Times of day: `H:MM[:SS]` parsing and `HH:MM-HH:MM` windows.

use crate::error::{DemandError, Result};
use ridepool_network::Seconds;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Parses `H:MM`, `H:MM:SS` or `H:MM:SS.fff` (hours may exceed 23 for after-midnight times).
pub fn parse_time_of_day(s: &str) -> Option<Seconds> {
    let mut parts = s.trim().split(':');
    let h: i64 = parts.next()?.parse().ok()?;
    let m: i64 = parts.next()?.parse().ok()?;
    let sec: f64 = match parts.next() {
        Some(x) => x.parse().ok()?,
        None => 0.0,
    };
    if parts.next().is_some()
        || !(0..1000).contains(&h)
        || !(0..60).contains(&m)
        || !(0.0..60.0).contains(&sec)
    {
        return None;
    }
    Some(Seconds::from_millis(
        (h * 3600 + m * 60) * 1000 + (sec * 1000.0).round() as i64,
    ))
}

/// A half-open interval `[start, end)` of the simulated day.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TimeWindow {
    /// First instant included.
    pub start: Seconds,
    /// First instant excluded.
    pub end: Seconds,
}

impl TimeWindow {
    /// The whole day, 00:00–24:00.
    pub const DAY: TimeWindow = TimeWindow {
        start: Seconds::ZERO,
        end: Seconds::new(86_400),
    };

    /// Parses `HH:MM-HH:MM` (seconds allowed).
    pub fn parse(s: &str) -> Result<Self> {
        let err = |p: &str| DemandError::option("--window", format!("`{s}`: {p}"));
        let (a, b) = s
            .split_once('-')
            .ok_or_else(|| err("expected HH:MM-HH:MM"))?;
        let start = parse_time_of_day(a).ok_or_else(|| err("bad start time"))?;
        let end = parse_time_of_day(b).ok_or_else(|| err("bad end time"))?;
        if end <= start {
            return Err(err("end must be after start"));
        }
        Ok(TimeWindow { start, end })
    }

    /// Whether `t` lies in the window.
    pub fn contains(&self, t: Seconds) -> bool {
        self.start <= t && t < self.end
    }

    /// Length of the window.
    pub fn len(&self) -> Seconds {
        self.end - self.start
    }

    /// Whether the window is empty.
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

impl fmt::Display for TimeWindow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let hm = |t: Seconds| {
            let s = t.millis() / 1000;
            format!("{:02}:{:02}", s / 3600, (s % 3600) / 60)
        };
        write!(f, "{}-{}", hm(self.start), hm(self.end))
    }
}

impl std::str::FromStr for TimeWindow {
    type Err = DemandError;
    fn from_str(s: &str) -> Result<Self> {
        TimeWindow::parse(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_times_and_windows() {
        assert_eq!(parse_time_of_day("0:00:05"), Some(Seconds::new(5)));
        assert_eq!(
            parse_time_of_day("13:07"),
            Some(Seconds::new(13 * 3600 + 7 * 60))
        );
        assert_eq!(parse_time_of_day("7:60"), None);
        assert_eq!(parse_time_of_day("x:00"), None);
        let w = TimeWindow::parse("06:00-12:00").expect("ok");
        assert_eq!(w.len(), Seconds::new(6 * 3600));
        assert!(w.contains(Seconds::new(6 * 3600)) && !w.contains(Seconds::new(12 * 3600)));
        assert_eq!(w.to_string(), "06:00-12:00");
        assert!(TimeWindow::parse("12:00-06:00").is_err());
        assert!(TimeWindow::parse("noon").is_err());
    }
}
