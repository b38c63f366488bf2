//! The progress bar of `serpens run` (drawn only when stdout is a terminal): mission time
//! against the time limit, the phase, and the real-time factor (mission time over wall time).

use std::io::IsTerminal;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::observer::TickObserver;
use super::record::{Summary, TickRecord};

/// A [`TickObserver`] that draws the bar; hidden when stdout is not a terminal.
pub struct RunProgress {
    bar: ProgressBar,
    started: Instant,
}

impl RunProgress {
    /// A bar over `time_limit_s` of mission time, drawn on stdout if it is a terminal.
    pub fn new(time_limit_s: f64) -> RunProgress {
        let target = if std::io::stdout().is_terminal() {
            ProgressDrawTarget::stdout()
        } else {
            ProgressDrawTarget::hidden()
        };
        RunProgress::with_target(time_limit_s, target)
    }

    /// The same with a chosen draw target (tests draw into memory).
    pub fn with_target(time_limit_s: f64, target: ProgressDrawTarget) -> RunProgress {
        // Mission time in tenths of a second, so the bar's position is an integer.
        let bar = ProgressBar::with_draw_target(Some(tenths(time_limit_s)), target);
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        RunProgress {
            bar,
            started: Instant::now(),
        }
    }

    /// The bar's message after `tick`: mission time, phase and real-time factor.
    pub fn message(t_s: f64, phase: &str, wall_s: f64) -> String {
        let rtf = if wall_s > 0.0 { t_s / wall_s } else { 0.0 };
        format!("t {t_s:.1} s · {phase} · {rtf:.1}× real time")
    }
}

fn tenths(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 10.0).round() as u64
    } else {
        0
    }
}

impl TickObserver for RunProgress {
    fn tick(&mut self, tick: &TickRecord) {
        self.bar.set_position(tenths(tick.t));
        self.bar.set_message(RunProgress::message(
            tick.t,
            &tick.phase,
            self.started.elapsed().as_secs_f64(),
        ));
    }

    fn summary(&mut self, _summary: &Summary) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_gives_time_phase_and_real_time_factor() {
        assert_eq!(
            RunProgress::message(12.0, "open_door", 4.0),
            "t 12.0 s · open_door · 3.0× real time"
        );
        assert_eq!(
            RunProgress::message(1.0, "a", 0.0),
            "t 1.0 s · a · 0.0× real time"
        );
    }

    #[test]
    fn the_bar_follows_mission_time_and_hides_off_a_terminal() {
        let mut p = RunProgress::with_target(10.0, ProgressDrawTarget::hidden());
        let tick = TickRecord {
            t: 2.5,
            phase: "p".into(),
            ..TickRecord::default()
        };
        p.tick(&tick);
        assert_eq!(p.bar.position(), 25);
        assert_eq!(p.bar.length(), Some(100));
        assert!(p.bar.is_hidden());
        assert!(
            p.bar.message().starts_with("t 2.5 s · p · "),
            "{}",
            p.bar.message()
        );
    }
}
