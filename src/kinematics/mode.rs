//! Wheel modes σ: the grounded/lifted state of every wheel pair (Sec. 4.2, Table 1, Table 3).
//!
//! A mode is written head to tail as a string of `G` (grounded) and `L` (lifted), e.g.
//! `LLGGGLGGLLGGLLG`. The admissibility conditions (i)–(v) of Sec. 4.2 are checked per phase by
//! [`Mode::check`]; [`enumerate`] lists every admissible mode of a phase and [`spread_set`] picks a
//! set of candidates "as different from each other as possible".

use std::fmt;
use std::str::FromStr;

use thiserror::Error;

/// The controller phase whose model a mode is used with (Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum ModelPhase {
    /// Phase 1: head pose control, model of Eq. (3); conditions (i)–(iv).
    #[serde(rename = "1")]
    HeadPose,
    /// Phase 2: two-point control, model of Eq. (7); conditions (i)–(v).
    #[serde(rename = "2")]
    TwoPoint,
}

impl ModelPhase {
    /// Parses `1` or `2`.
    pub fn from_number(p: u32) -> Option<Self> {
        match p {
            1 => Some(ModelPhase::HeadPose),
            2 => Some(ModelPhase::TwoPoint),
            _ => None,
        }
    }

    /// `1` or `2`.
    pub fn number(self) -> u32 {
        match self {
            ModelPhase::HeadPose => 1,
            ModelPhase::TwoPoint => 2,
        }
    }

    /// `n_σmax` of Table 1: `n + n_h − 2` in phase 1, `n + n_h − 5` in phase 2, from the condition
    /// that `B_σ` (`n_σ+3` rows) or `B~_σ` (`n_σ+6` rows) keeps full row rank with `n+n_h+1` columns.
    pub fn max_grounded(self, n: usize, n_h: usize) -> usize {
        let columns = n + n_h + 1;
        let extra_rows = match self {
            ModelPhase::HeadPose => 3,
            ModelPhase::TwoPoint => 6,
        };
        columns.saturating_sub(extra_rows)
    }
}

/// The grounded/lifted state of all `n` wheel pairs, head (wheel 1) to tail (wheel n).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Mode {
    grounded: Vec<bool>,
}

/// Why a string is not a mode, or a mode not admissible in a phase.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ModeError {
    #[error("mode `{0}` may contain only `G` (grounded) and `L` (lifted)")]
    BadChar(String),
    #[error("mode `{mode}` has {got} wheels, the robot has {expected}")]
    WrongLength {
        mode: String,
        got: usize,
        expected: usize,
    },
    #[error("mode `{mode}` is not admissible in phase {phase}: {reason}")]
    Inadmissible {
        mode: String,
        phase: u32,
        reason: String,
    },
}

impl Mode {
    /// A mode from the grounded flags, head to tail.
    pub fn from_grounded(grounded: Vec<bool>) -> Self {
        Mode { grounded }
    }

    /// Every wheel grounded.
    pub fn all_grounded(n: usize) -> Self {
        Mode {
            grounded: vec![true; n],
        }
    }

    /// Number of wheel pairs `n`.
    pub fn len(&self) -> usize {
        self.grounded.len()
    }

    /// True for a mode of zero wheels (never a valid robot).
    pub fn is_empty(&self) -> bool {
        self.grounded.is_empty()
    }

    /// Is wheel `i` (1-based, as in the paper) grounded?
    pub fn is_grounded(&self, wheel: usize) -> bool {
        self.grounded[wheel - 1]
    }

    /// Grounded flags, index 0 = wheel 1.
    pub fn grounded(&self) -> &[bool] {
        &self.grounded
    }

    /// `n_σ`, the number of grounded wheels.
    pub fn n_sigma(&self) -> usize {
        self.grounded.iter().filter(|g| **g).count()
    }

    /// 1-based numbers of the grounded wheels, in increasing order (the row order of `A_σ`).
    pub fn grounded_wheels(&self) -> impl Iterator<Item = usize> + '_ {
        self.grounded
            .iter()
            .enumerate()
            .filter(|(_, g)| **g)
            .map(|(i, _)| i + 1)
    }

    /// Parses a mode and checks its length against the robot's `n`.
    pub fn parse_for(s: &str, n: usize) -> Result<Self, ModeError> {
        let mode: Mode = s.parse()?;
        if mode.len() != n {
            return Err(ModeError::WrongLength {
                mode: s.to_string(),
                got: mode.len(),
                expected: n,
            });
        }
        Ok(mode)
    }

    /// Number of adjacent pairs of lifted wheels among the base wheels `n_h+1..n`, the quantity
    /// that condition (i) bounds by `n_c`: a run of `k` lifted base wheels counts `k − 1` pairs.
    pub fn adjacent_lifted_pairs(&self, n_h: usize) -> usize {
        let base = &self.grounded[n_h.min(self.grounded.len())..];
        base.windows(2).filter(|w| !w[0] && !w[1]).count()
    }

    /// Checks conditions (i)–(iv) (phase 1) or (i)–(v) (phase 2) of Sec. 4.2.
    pub fn check(&self, phase: ModelPhase, n_h: usize, n_c: usize) -> Result<(), ModeError> {
        let n = self.len();
        let fail = |reason: String| {
            Err(ModeError::Inadmissible {
                mode: self.to_string(),
                phase: phase.number(),
                reason,
            })
        };
        if n_h + 1 > n {
            return fail(format!(
                "the robot has no base wheel (n_h = {n_h}, n = {n})"
            ));
        }
        let pairs = self.adjacent_lifted_pairs(n_h);
        if pairs > n_c {
            return fail(format!(
                "(i) {pairs} adjacent lifted base wheel pairs, at most n_c = {n_c}"
            ));
        }
        let n_sigma = self.n_sigma();
        let n_max = phase.max_grounded(n, n_h);
        if !(3..=n_max).contains(&n_sigma) {
            return fail(format!(
                "(ii) n_σ = {n_sigma} grounded wheels, need 3 ≤ n_σ ≤ {n_max}"
            ));
        }
        if let Some(i) = (1..=n_h).find(|&i| self.is_grounded(i)) {
            return fail(format!("(iii) head-part wheel {i} must be lifted"));
        }
        if !self.is_grounded(n_h + 1) {
            return fail(format!(
                "(iv) wheel {} (the first base wheel) must be grounded",
                n_h + 1
            ));
        }
        if phase == ModelPhase::TwoPoint && self.is_grounded(n) {
            return fail(format!("(v) the tail wheel {n} must be lifted"));
        }
        Ok(())
    }

    /// Hamming distance: the number of wheels whose state differs.
    pub fn distance(&self, other: &Mode) -> usize {
        self.grounded
            .iter()
            .zip(&other.grounded)
            .filter(|(a, b)| a != b)
            .count()
    }
}

impl FromStr for Mode {
    type Err = ModeError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let grounded = s
            .trim()
            .chars()
            .map(|c| match c {
                'G' | 'g' => Ok(true),
                'L' | 'l' => Ok(false),
                _ => Err(ModeError::BadChar(s.to_string())),
            })
            .collect::<Result<Vec<_>, _>>()?;
        if grounded.is_empty() {
            return Err(ModeError::BadChar(s.to_string()));
        }
        Ok(Mode { grounded })
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for &g in &self.grounded {
            f.write_str(if g { "G" } else { "L" })?;
        }
        Ok(())
    }
}

impl serde::Serialize for Mode {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for Mode {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Every admissible mode of a phase, in lexicographic order of the wheel states from the head
/// (`G` before `L`). Walks only the base wheels after wheel `n_h+1` and prunes on condition (i)
/// and on the grounded count, so it stays fast for long robots.
pub fn enumerate(n: usize, n_h: usize, n_c: usize, phase: ModelPhase) -> Vec<Mode> {
    let mut out = Vec::new();
    if n_h + 1 > n {
        return out;
    }
    let mut grounded = vec![false; n];
    grounded[n_h] = true;
    let n_max = phase.max_grounded(n, n_h);
    fn walk(
        i: usize,
        grounded: &mut Vec<bool>,
        pairs: usize,
        n_sigma: usize,
        limits: (usize, usize, usize, ModelPhase),
        out: &mut Vec<Mode>,
    ) {
        let (n_h, n_c, n_max, phase) = limits;
        let n = grounded.len();
        if n_sigma > n_max || pairs > n_c {
            return;
        }
        if i == n {
            if n_sigma >= 3 && !(phase == ModelPhase::TwoPoint && grounded[n - 1]) {
                out.push(Mode {
                    grounded: grounded.clone(),
                });
            }
            return;
        }
        for g in [true, false] {
            grounded[i] = g;
            let new_pair = !g && i > n_h && !grounded[i - 1];
            walk(
                i + 1,
                grounded,
                pairs + usize::from(new_pair),
                n_sigma + usize::from(g),
                limits,
                out,
            );
        }
        grounded[i] = false;
    }
    walk(
        n_h + 1,
        &mut grounded,
        0,
        1,
        (n_h, n_c, n_max, phase),
        &mut out,
    );
    out
}

/// Picks `k` modes from `candidates` that are as different from each other as possible:
/// greedy farthest-point selection on the Hamming distance. The first pick is the candidate whose
/// grounded wheels are spread most evenly (largest minimum gap between grounded wheels, ties to the
/// earliest); each next pick maximises its minimum distance to the picks so far (ties to the
/// earliest candidate). Deterministic for a given candidate order.
pub fn spread_set(candidates: &[Mode], k: usize) -> Vec<Mode> {
    if candidates.is_empty() || k == 0 {
        return Vec::new();
    }
    let evenness = |m: &Mode| {
        let w: Vec<usize> = m.grounded_wheels().collect();
        w.windows(2).map(|p| p[1] - p[0]).min().unwrap_or(0)
    };
    let mut first = 0;
    for (i, m) in candidates.iter().enumerate() {
        if evenness(m) > evenness(&candidates[first]) {
            first = i;
        }
    }
    let mut picked = vec![first];
    let mut min_dist: Vec<usize> = candidates
        .iter()
        .map(|m| m.distance(&candidates[first]))
        .collect();
    while picked.len() < k.min(candidates.len()) {
        let mut best = None;
        for (i, &d) in min_dist.iter().enumerate() {
            if picked.contains(&i) {
                continue;
            }
            if best.is_none_or(|(_, bd)| d > bd) {
                best = Some((i, d));
            }
        }
        let Some((next, _)) = best else { break };
        picked.push(next);
        for (i, m) in candidates.iter().enumerate() {
            min_dist[i] = min_dist[i].min(m.distance(&candidates[next]));
        }
    }
    picked.into_iter().map(|i| candidates[i].clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_print_round_trip() {
        let m: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        assert_eq!(m.to_string(), "LLGGGLGGLLGGLLG");
        assert_eq!(m.n_sigma(), 8);
        assert_eq!(
            m.grounded_wheels().collect::<Vec<_>>(),
            vec![3, 4, 5, 7, 8, 11, 12, 15]
        );
        assert!("LLGX".parse::<Mode>().is_err());
        assert!(Mode::parse_for("LLG", 15).is_err());
    }

    #[test]
    fn max_grounded_follows_table_1() {
        assert_eq!(ModelPhase::HeadPose.max_grounded(15, 2), 15);
        assert_eq!(ModelPhase::TwoPoint.max_grounded(15, 2), 12);
    }

    /// Conditions (i)–(v) of Sec. 4.2 written out for a pattern of `n` wheels (`true` =
    /// grounded, index 0 = wheel 1), independently of [`Mode::check`]: (i) at most `n_c`
    /// adjacent pairs of lifted wheels among the base wheels `n_h+1..n`; (ii)
    /// `3 ≤ n_σ ≤ n_σmax` with `n_σmax` of Table 1 (`n + n_h − 2` or `n + n_h − 5`); (iii) wheels
    /// `1..n_h` lifted; (iv) wheel `n_h+1` grounded; (v) in phase 2, wheel `n` lifted.
    fn admissible_as_written(g: &[bool], n_h: usize, n_c: usize, phase: ModelPhase) -> bool {
        let n = g.len();
        let wheel = |i: usize| g[i - 1];
        let lifted_pairs = (n_h + 1..n).filter(|&i| !wheel(i) && !wheel(i + 1)).count();
        let n_sigma = g.iter().filter(|&&x| x).count();
        let n_sigma_max = match phase {
            ModelPhase::HeadPose => n + n_h - 2,
            ModelPhase::TwoPoint => n + n_h - 5,
        };
        lifted_pairs <= n_c
            && (3..=n_sigma_max).contains(&n_sigma)
            && (1..=n_h).all(|i| !wheel(i))
            && wheel(n_h + 1)
            && (phase == ModelPhase::HeadPose || !wheel(n))
    }

    #[test]
    fn enumeration_is_the_brute_force_over_all_patterns() {
        // Every one of the 2^n patterns: the paper robot (n_c = 2, the project's setting) and
        // smaller ones, one (n_c = 3) where the bounds of (ii) decide as well.
        for (n, n_h, n_c) in [(15, 2, 2), (8, 2, 1), (10, 3, 0), (6, 1, 3)] {
            for phase in [ModelPhase::HeadPose, ModelPhase::TwoPoint] {
                let brute: Vec<Vec<bool>> = (0u32..(1 << n))
                    .map(|bits| (0..n).map(|i| bits & (1 << (n - 1 - i)) == 0).collect())
                    .filter(|g: &Vec<bool>| admissible_as_written(g, n_h, n_c, phase))
                    .collect();
                let listed: Vec<Vec<bool>> = enumerate(n, n_h, n_c, phase)
                    .into_iter()
                    .map(|m| m.grounded)
                    .collect();
                // (6 wheels, n_h = 1 have n_σmax = 2 in phase 2: no admissible mode at all.)
                assert_eq!(brute.is_empty(), (n, phase) == (6, ModelPhase::TwoPoint));
                assert_eq!(listed.len(), brute.len(), "{n} wheels, phase {phase:?}");
                assert_eq!(listed, brute, "{n} wheels, phase {phase:?}");
            }
        }
    }

    #[test]
    fn enumeration_agrees_with_check() {
        // Brute force over all 2^n strings of a small robot.
        let (n, n_h, n_c) = (8, 2, 1);
        for phase in [ModelPhase::HeadPose, ModelPhase::TwoPoint] {
            let listed = enumerate(n, n_h, n_c, phase);
            let mut brute = Vec::new();
            for bits in 0u32..(1 << n) {
                let m =
                    Mode::from_grounded((0..n).map(|i| bits & (1 << (n - 1 - i)) == 0).collect());
                if m.check(phase, n_h, n_c).is_ok() {
                    brute.push(m);
                }
            }
            assert_eq!(listed, brute, "phase {phase:?}");
        }
    }

    #[test]
    fn conditions_are_reported() {
        let check = |s: &str, p| Mode::parse_for(s, 15).unwrap().check(p, 2, 2);
        assert!(check("LLGGGLGGLLGGLLG", ModelPhase::HeadPose).is_ok());
        assert!(check("LLGGGLGGLLGGLLG", ModelPhase::TwoPoint).is_err()); // (v)
        assert!(check("GLGGGLGGLLGGLLG", ModelPhase::HeadPose).is_err()); // (iii)
        assert!(check("LLLGGLGGLLGGLLG", ModelPhase::HeadPose).is_err()); // (iv)
        assert!(check("LLGLLLLGGGGGGGG", ModelPhase::HeadPose).is_err()); // (i)
        assert!(check("LLGLGLLLGLLLLLL", ModelPhase::TwoPoint).is_err()); // (i) and (ii)
    }

    #[test]
    fn spread_set_is_diverse() {
        let all = enumerate(15, 2, 2, ModelPhase::HeadPose);
        let set = spread_set(&all, 5);
        assert_eq!(set.len(), 5);
        for a in &set {
            for b in &set {
                if a != b {
                    assert!(a.distance(b) >= 6, "{a} {b}");
                }
            }
        }
    }
}
