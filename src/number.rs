//! Finite, and in range: the one check every number of the mission, robot and world files
//! goes through ([`check`]), so that no NaN or infinity written in a file reaches the
//! controller or a servo. Each format states its ranges field by field (`docs/missions.md`,
//! `docs/robot-file.md`, `docs/world-file.md`); the message names the range and the value,
//! and the caller puts the file, line and column (or the field path) in front.

use std::fmt;

/// The values a number may take (always finite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Any finite number.
    Finite,
    /// `v > 0`.
    Positive,
    /// `v ≥ 0`.
    NonNegative,
    /// `v ≥ lo`.
    AtLeast(f64),
    /// `lo ≤ v ≤ hi`.
    Closed(f64, f64),
    /// `lo < v ≤ hi`.
    OpenClosed(f64, f64),
    /// `lo < v < hi`.
    Open(f64, f64),
    /// `|v| ≤ limit`.
    AbsAtMost(f64),
}

impl Range {
    /// Is the finite value `v` in the range?
    pub fn contains(self, v: f64) -> bool {
        match self {
            Range::Finite => true,
            Range::Positive => v > 0.0,
            Range::NonNegative => v >= 0.0,
            Range::AtLeast(lo) => v >= lo,
            Range::Closed(lo, hi) => lo <= v && v <= hi,
            Range::OpenClosed(lo, hi) => lo < v && v <= hi,
            Range::Open(lo, hi) => lo < v && v < hi,
            Range::AbsAtMost(limit) => v.abs() <= limit,
        }
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Range::Finite => write!(f, "a finite number"),
            Range::Positive => write!(f, "a finite number > 0"),
            Range::NonNegative => write!(f, "a finite number ≥ 0"),
            Range::AtLeast(lo) => write!(f, "a finite number ≥ {lo}"),
            Range::Closed(lo, hi) => write!(f, "a finite number in [{lo}, {hi}]"),
            Range::OpenClosed(lo, hi) => write!(f, "a finite number in ({lo}, {hi}]"),
            Range::Open(lo, hi) => write!(f, "a finite number in ({lo}, {hi})"),
            Range::AbsAtMost(limit) => write!(f, "a finite number with |v| ≤ {limit}"),
        }
    }
}

/// `Ok(v)` if `v` is finite and in `range`; otherwise the message "must be <range>, got <v>".
pub fn check(v: f64, range: Range) -> Result<f64, String> {
    if v.is_finite() && range.contains(v) {
        Ok(v)
    } else {
        Err(format!("must be {range}, got {v}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_numbers_are_outside_every_range() {
        for range in [
            Range::Finite,
            Range::Positive,
            Range::NonNegative,
            Range::AtLeast(-1e300),
            Range::Closed(f64::NEG_INFINITY, f64::INFINITY),
            Range::OpenClosed(-1.0, 1.0),
            Range::Open(-1.0, 1.0),
            Range::AbsAtMost(f64::INFINITY),
        ] {
            for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let e = check(v, range).unwrap_err();
                assert!(e.starts_with("must be a finite number"), "{e}");
            }
        }
    }

    #[test]
    fn bounds_are_open_or_closed_as_named() {
        assert!(check(0.0, Range::Positive).is_err());
        assert_eq!(check(0.0, Range::NonNegative), Ok(0.0));
        assert!(check(0.0, Range::OpenClosed(0.0, 1.0)).is_err());
        assert_eq!(check(1.0, Range::OpenClosed(0.0, 1.0)), Ok(1.0));
        assert!(check(1.0, Range::Open(0.0, 1.0)).is_err());
        assert_eq!(check(-2.0, Range::AbsAtMost(2.0)), Ok(-2.0));
        assert!(check(-2.5, Range::AbsAtMost(2.0)).is_err());
        assert_eq!(
            check(3.0, Range::Closed(0.0, 1.0)).unwrap_err(),
            "must be a finite number in [0, 1], got 3"
        );
    }
}
