//! Observers of a run's telemetry: what a run shows as it goes (the progress bar, a live view)
//! gets each tick record the run's recorder makes, one call per control cycle, in the loop's
//! own thread. An observer must return at once: one that does slow work hands the record to a
//! thread of its own through a bounded channel and drops what does not fit.

use std::fmt;
use std::sync::{Arc, Mutex};

use super::record::{Header, Summary, TickRecord};

/// Gets the telemetry of a run as it is recorded.
pub trait TickObserver: Send {
    /// The run starts: its header (once, before the first tick).
    fn header(&mut self, _header: &Header) {}
    /// One control cycle's record.
    fn tick(&mut self, tick: &TickRecord);
    /// The run ended with this summary.
    fn summary(&mut self, _summary: &Summary) {}
}

/// One observer, shared between the caller (which keeps it, e.g. to finish it) and the run.
pub type SharedObserver = Arc<Mutex<dyn TickObserver>>;

/// The observers of a run, called in order.
#[derive(Clone, Default)]
pub struct TickObservers(pub Vec<SharedObserver>);

impl TickObservers {
    /// No observer: the recorder need not build records for them.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Adds one observer.
    pub fn push(&mut self, o: SharedObserver) {
        self.0.push(o);
    }

    fn each(&self, mut f: impl FnMut(&mut dyn TickObserver)) {
        for o in &self.0 {
            // A poisoned observer (it panicked before) is skipped, never the run stopped.
            if let Ok(mut g) = o.lock() {
                f(&mut *g);
            }
        }
    }

    /// Calls [`TickObserver::header`] of each.
    pub fn header(&self, h: &Header) {
        self.each(|o| o.header(h));
    }

    /// Calls [`TickObserver::tick`] of each.
    pub fn tick(&self, t: &TickRecord) {
        self.each(|o| o.tick(t));
    }

    /// Calls [`TickObserver::summary`] of each.
    pub fn summary(&self, s: &Summary) {
        self.each(|o| o.summary(s));
    }
}

impl fmt::Debug for TickObservers {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "TickObservers({})", self.0.len())
    }
}
