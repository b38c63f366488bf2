//! The true ground contact against the commanded wheel mode. The models of phases 1 and 2
//! assume that exactly the mode's wheels touch the floor; a body that tips (the plant settles
//! on another facet of its wheel contacts, `ground`) breaks that assumption and the estimate
//! drifts without anything the robot can sense. [`SupportWatch`] notices it in the truth, for
//! the diagnosis of a run only: nothing here reaches a mission's transitions.
//!
//! Only the base wheels behind the head part (`n_h + 1 …= n`) are compared: the head part's
//! wheels go up and down with the head over seconds (raising, lowering it), which is the
//! mission's doing, not a tip. A difference counts once it has lasted [`PERSIST_S`]: a mode
//! switch lifts and lowers wheels through the servos in a step or two.

use crate::backend::truth::PlantEventKind;
use crate::kinematics::Mode;

/// How long a difference must last before it is reported (s): longer than the servo transient
/// of a mode switch (the 5 mm lift at the servos' speed takes well under 0.1 s).
pub const PERSIST_S: f64 = 0.5;

/// Watches the settled support against the commanded mode, step by step.
#[derive(Debug, Clone, Default)]
pub struct SupportWatch {
    /// The present difference, as its first step found it (with its start time).
    since: Option<PlantEventKind>,
    /// Has the present difference been reported?
    reported: bool,
}

impl SupportWatch {
    /// Takes in one step at `time_s`: the commanded `mode` (`None` before the first command)
    /// and the plant's `grounded` wheels, head to tail; `n_h` head-part wheels are skipped.
    /// Returns the event to log, once per difference, when it has lasted [`PERSIST_S`].
    pub fn step(
        &mut self,
        time_s: f64,
        mode: Option<&Mode>,
        grounded: &[bool],
        n_h: usize,
    ) -> Option<PlantEventKind> {
        let Some(kind) = mode.and_then(|m| difference(time_s, m, grounded, n_h)) else {
            self.since = None;
            self.reported = false;
            return None;
        };
        let first = self.since.get_or_insert(kind);
        let t0 = match first {
            PlantEventKind::ContactDiffers { since_s, .. } => *since_s,
            _ => time_s,
        };
        if !self.reported && time_s - t0 >= PERSIST_S - 1e-9 {
            self.reported = true;
            return Some(first.clone());
        }
        None
    }
}

/// The base wheels where `grounded` differs from `mode`, as an event; `None` if they agree.
fn difference(time_s: f64, mode: &Mode, grounded: &[bool], n_h: usize) -> Option<PlantEventKind> {
    let pattern = |g: &[bool]| -> String { g.iter().map(|&d| if d { 'G' } else { 'L' }).collect() };
    let mut lifted = Vec::new();
    let mut down = Vec::new();
    for (i, (&want, &got)) in mode.grounded().iter().zip(grounded).enumerate().skip(n_h) {
        match (want, got) {
            (true, false) => lifted.push(i + 1),
            (false, true) => down.push(i + 1),
            _ => {}
        }
    }
    if lifted.is_empty() && down.is_empty() {
        return None;
    }
    Some(PlantEventKind::ContactDiffers {
        since_s: time_s,
        mode: mode.to_string(),
        settled: pattern(grounded),
        lifted,
        down,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(s: &str) -> Vec<bool> {
        s.chars().map(|c| c == 'G').collect()
    }

    #[test]
    fn a_lasting_difference_is_reported_once_at_its_start() {
        let mode = Mode::from_grounded(g("LLGGLG"));
        let mut w = SupportWatch::default();
        let mut got = Vec::new();
        for i in 0..100 {
            let t = 0.01 * f64::from(i);
            if let Some(e) = w.step(t, Some(&mode), &g("LLGLLG"), 2) {
                got.push(e);
            }
        }
        assert_eq!(got.len(), 1);
        assert_eq!(
            got[0],
            PlantEventKind::ContactDiffers {
                since_s: 0.0,
                mode: "LLGGLG".into(),
                settled: "LLGLLG".into(),
                lifted: vec![4],
                down: vec![],
            }
        );
    }

    #[test]
    fn a_short_transient_and_the_head_part_are_not_reported() {
        let mode = Mode::from_grounded(g("LLGGLG"));
        let mut w = SupportWatch::default();
        for i in 0..200 {
            let t = 0.01 * f64::from(i);
            // Head part down (lowering the head) all along; a base wheel off for 0.3 s in
            // every second.
            let settled = if i % 100 < 30 { "GGGLLG" } else { "GGGGLG" };
            assert_eq!(w.step(t, Some(&mode), &g(settled), 2), None, "t = {t}");
        }
        assert_eq!(w.step(2.0, None, &g("GGGGGG"), 2), None);
    }

    #[test]
    fn a_wheel_that_stays_down_is_named_too() {
        let mode = Mode::from_grounded(g("LLGLGG"));
        let mut w = SupportWatch::default();
        let mut got = None;
        for i in 0..60 {
            got = got.or(w.step(0.01 * f64::from(i), Some(&mode), &g("LLGGGG"), 2));
        }
        match got {
            Some(PlantEventKind::ContactDiffers { lifted, down, .. }) => {
                assert!(lifted.is_empty());
                assert_eq!(down, vec![4]);
            }
            other => panic!("{other:?}"),
        }
    }
}
