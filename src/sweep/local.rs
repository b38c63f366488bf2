//! `serpens sweep run`: the cases of a sweep on this machine, `jobs` at a time.
//!
//! Each worker thread takes the next case not yet done, runs it and writes its result file;
//! the controller's own parallelism (the mode selection) keeps the global thread pool. A case
//! with a result file is skipped, so an interrupted sweep resumes where it stopped. The
//! progress bar (done, passed, failed, ETA) is drawn on standard error when it is a terminal.

use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::case::{run_case, Status};
use super::spec::{Sweep, Trees};
use super::store::{self, Collected, Plan};
use super::SweepError;

/// Options of a local run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Cases run at once (≥ 1).
    pub jobs: usize,
    /// Keep the telemetry and report of passed cases too.
    pub keep_passed: bool,
    /// Draw the progress bar (when standard error is a terminal).
    pub progress: bool,
}

/// Runs every case of `sweep` not yet done in `dir`, then merges the results.
pub fn run(
    sweep: &Sweep,
    trees: &Trees,
    dir: &Path,
    opts: &RunOptions,
) -> Result<Collected, SweepError> {
    let plan = Plan::new(sweep, opts.keep_passed);
    plan.write_or_check(dir, sweep)?;
    let todo: Vec<u64> = plan
        .cases
        .iter()
        .map(|c| c.index)
        .filter(|i| store::read_result(dir, *i).is_none())
        .collect();
    let done_before = plan.cases.len() - todo.len();
    let bar = progress_bar(plan.cases.len() as u64, opts.progress);
    bar.set_position(done_before as u64);
    let (mut passed, mut failed) = (0usize, 0usize);
    for c in &plan.cases {
        if let Some(r) = store::read_result(dir, c.index) {
            match r.status {
                Status::Passed => passed += 1,
                _ => failed += 1,
            }
        }
    }
    bar.set_message(format!("passed {passed}  failed {failed}"));
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel();
    let mut write_error = None;
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.max(1).min(todo.len().max(1)) {
            let tx = tx.clone();
            let (next, todo) = (&next, &todo);
            s.spawn(move || loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = todo.get(k) else { break };
                let record = run_case(sweep, trees, i, dir, opts.keep_passed);
                let written = store::write_result(dir, &record);
                if tx.send((record.status, written)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (status, written) in rx {
            if let Err(e) = written {
                write_error.get_or_insert(e);
            }
            match status {
                Status::Passed => passed += 1,
                _ => failed += 1,
            }
            bar.inc(1);
            bar.set_message(format!("passed {passed}  failed {failed}"));
        }
    });
    bar.finish_and_clear();
    if let Some(e) = write_error {
        return Err(e);
    }
    store::collect(dir)
}

fn progress_bar(total: u64, wanted: bool) -> ProgressBar {
    let target = if wanted && std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    if let Ok(style) =
        ProgressStyle::with_template("{bar:30} {pos}/{len} cases  {msg}  ETA {eta}  ({elapsed})")
    {
        bar.set_style(style);
    }
    bar
}
