//! The run's one clock, owned here and nowhere else (backends never sleep).
//!
//! - [`Clock::Simulated`]: mission time is the backend's (a simulator integrates `t_s` in each
//!   `advance`); cycles follow each other as fast as they compute, and a selection boundary
//!   waits for its selection ([`SelectionWait::Block`]), so a run gives the same telemetry every
//!   time. There are no deadlines: no compute time or missed deadline is recorded.
//! - [`Clock::Wall`]: a monotonic clock paces the cycles at `t_s` (hardware, or `--realtime` in
//!   simulation). Cycle `k` is due `(k+1)·t_s` after the run's start; a cycle that is still
//!   working then has **missed its deadline** (the next one starts at once, the schedule is not
//!   shifted); otherwise the loop sleeps to the due time. Selections never hold up a cycle
//!   ([`SelectionWait::Poll`]). Each cycle's compute time (its start to its command) is
//!   recorded.

use std::time::{Duration, Instant};

use crate::control::SelectionWait;

/// How one cycle went on the wall clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct CycleTiming {
    /// From the cycle's start to its command sent and `t_s` let pass on the backend (ms).
    pub compute_ms: f64,
    /// The cycle's command went out after its due time.
    pub missed_deadline: bool,
    /// How far past its due time (ms; 0 if on time).
    pub late_ms: f64,
}

/// Simulated time or the wall clock.
#[derive(Debug, Clone, Copy)]
pub(super) enum Clock {
    Simulated,
    Wall {
        /// The run's start: cycle `k` is due `(k+1)·t_s` after it.
        start: Instant,
        /// The present cycle's start.
        cycle_start: Instant,
    },
}

impl Clock {
    /// The wall clock when `realtime`, else simulated time.
    pub(super) fn new(realtime: bool) -> Self {
        if realtime {
            let now = Instant::now();
            Clock::Wall {
                start: now,
                cycle_start: now,
            }
        } else {
            Clock::Simulated
        }
    }

    /// How a selection boundary treats a selection still running.
    pub(super) fn selection_wait(&self) -> SelectionWait {
        match self {
            Clock::Simulated => SelectionWait::Block,
            Clock::Wall { .. } => SelectionWait::Poll,
        }
    }

    /// Marks the start of a cycle.
    pub(super) fn begin_cycle(&mut self) {
        if let Clock::Wall { cycle_start, .. } = self {
            *cycle_start = Instant::now();
        }
    }

    /// The timing of cycle `tick_index` (from 0) so far, against its due time with control
    /// step `t_s` (s); `None` on simulated time.
    pub(super) fn timing(&self, tick_index: u64, t_s: f64) -> Option<CycleTiming> {
        let Clock::Wall { start, cycle_start } = self else {
            return None;
        };
        let now = Instant::now();
        let due = *start + Duration::from_secs_f64((tick_index + 1) as f64 * t_s);
        let late = now.saturating_duration_since(due);
        Some(CycleTiming {
            compute_ms: now.duration_since(*cycle_start).as_secs_f64() * 1e3,
            missed_deadline: now > due,
            late_ms: late.as_secs_f64() * 1e3,
        })
    }

    /// Sleeps until cycle `tick_index` (from 0) is due to end, if it is not already past.
    pub(super) fn wait_for_cycle_end(&self, tick_index: u64, t_s: f64) {
        if let Clock::Wall { start, .. } = self {
            let due = *start + Duration::from_secs_f64((tick_index + 1) as f64 * t_s);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simulated_time_has_no_deadlines_and_blocks_selections() {
        let c = Clock::new(false);
        assert_eq!(c.selection_wait(), SelectionWait::Block);
        assert_eq!(c.timing(0, 0.1), None);
        let t0 = Instant::now();
        c.wait_for_cycle_end(1000, 0.1);
        assert!(t0.elapsed() < Duration::from_millis(50));
    }

    #[test]
    fn the_wall_clock_paces_cycles_and_counts_a_late_one() {
        let mut c = Clock::new(true);
        assert_eq!(c.selection_wait(), SelectionWait::Poll);
        c.begin_cycle();
        let on_time = c.timing(0, 0.2).unwrap();
        assert!(
            !on_time.missed_deadline && on_time.late_ms == 0.0,
            "{on_time:?}"
        );
        c.wait_for_cycle_end(0, 0.2);
        // Cycle 1 works past its due time (0.4 s after the start).
        c.begin_cycle();
        std::thread::sleep(Duration::from_millis(250));
        let late = c.timing(1, 0.2).unwrap();
        assert!(late.missed_deadline && late.late_ms > 0.0, "{late:?}");
        assert!(late.compute_ms >= 250.0, "{late:?}");
    }
}
