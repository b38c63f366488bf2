//! Operator input (gamepad buttons and axes), where it comes from, and scripted operators.
//!
//! In the paper the operator gave the targets' rates `ẇ_d` and the phase switches with a gamepad
//! (Sec. 6). A mission sees the input as `state.operator`; teleoperated targets integrate axes.
//! The runtime samples an [`OperatorSource`] once per control cycle:
//!
//! - [`OperatorScript`] (`script`): a scripted operator file (tests, replays); deterministic.
//! - [`SharedOperator`]: a source shared with a thread that feeds it (live devices):
//!   - [`live`]: [`LiveOperator`], a person at a [`keyboard`] (crossterm; the key map and its
//!     timing are [`keymap`]) or a [`gamepad`] (gilrs, cargo feature `gamepad`);
//!   - [`console`]: the progress lines and the status line while a person drives.

pub mod console;
#[cfg(feature = "gamepad")]
pub mod gamepad;
pub mod keyboard;
pub mod keymap;
pub mod live;
mod script;

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::sync::{Arc, Mutex};

use serde::Deserialize;

pub use console::Console;
pub use live::{LiveError, LiveKind, LiveOperator};
pub use script::{operator_file_schema, OperatorError, OperatorScript};

/// What the operator holds at one instant.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorInput {
    /// Buttons that are down.
    #[serde(default)]
    pub buttons: BTreeSet<String>,
    /// Axis values in `[-1, 1]`; an axis not listed is 0.
    #[serde(default)]
    pub axes: BTreeMap<String, f64>,
}

impl OperatorInput {
    /// Is `button` down?
    pub fn pressed(&self, button: &str) -> bool {
        self.buttons.contains(button)
    }

    /// The value of `axis` (0 when absent), clamped to `[-1, 1]`.
    pub fn axis(&self, axis: &str) -> f64 {
        self.axes
            .get(axis)
            .copied()
            .filter(|v| v.is_finite())
            .unwrap_or(0.0)
            .clamp(-1.0, 1.0)
    }
}

/// Where the operator input comes from. The runtime calls [`sample`](Self::sample) once per
/// control cycle, then [`abort_requested`](Self::abort_requested); it turns buttons into presses
/// itself (a button acts in the cycle it goes down), so a source reports what is held.
pub trait OperatorSource: Send + fmt::Debug {
    /// What the operator holds at mission time `t_s` (s, increasing from call to call).
    fn sample(&mut self, t_s: f64) -> OperatorInput;

    /// The operator (or a lost device) asks to abort the run: the reason. The runtime then takes
    /// the mission's abort path (`on_abort`, the backend stopped safely). Default: never.
    fn abort_requested(&mut self) -> Option<String> {
        None
    }
}

/// A source shared between the run, which samples it, and whatever feeds it (a thread reading a
/// keyboard or a gamepad). Cloning shares the same source.
#[derive(Clone)]
pub struct SharedOperator(Arc<Mutex<dyn OperatorSource>>);

impl SharedOperator {
    /// Shares `source`.
    pub fn new(source: impl OperatorSource + 'static) -> SharedOperator {
        SharedOperator(Arc::new(Mutex::new(source)))
    }

    /// Shares a source that is already behind an `Arc<Mutex<_>>` (its feeder keeps a clone).
    pub fn from_arc<S: OperatorSource + 'static>(source: Arc<Mutex<S>>) -> SharedOperator {
        SharedOperator(source)
    }
}

impl fmt::Debug for SharedOperator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0.try_lock() {
            Ok(s) => f.debug_tuple("SharedOperator").field(&*s).finish(),
            Err(_) => f.write_str("SharedOperator(<in use>)"),
        }
    }
}

/// What a shared source reports when its feeder panicked while holding it.
const POISONED: &str = "operator input failed (its thread panicked)";

impl OperatorSource for SharedOperator {
    /// The shared source's input; nothing held if its feeder panicked (the run then aborts).
    fn sample(&mut self, t_s: f64) -> OperatorInput {
        match self.0.lock() {
            Ok(mut s) => s.sample(t_s),
            Err(_) => OperatorInput::default(),
        }
    }

    fn abort_requested(&mut self) -> Option<String> {
        match self.0.lock() {
            Ok(mut s) => s.abort_requested(),
            Err(_) => Some(POISONED.into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn a_script_is_a_source_that_gives_what_at_gives() {
        let script = OperatorScript::from_yaml(
            "- { time_s: 0.0, axes: { left_y: 0.5 } }\n- { time_s: 2.0, buttons: [next] }\n",
            Path::new("o.yaml"),
        )
        .unwrap();
        let mut shared = SharedOperator::new(script.clone());
        let mut boxed: Box<dyn OperatorSource> = Box::new(script.clone());
        for t in [-1.0, 0.0, 1.9, 2.0, 5.0] {
            assert_eq!(boxed.sample(t), script.at(t), "t = {t}");
            assert_eq!(shared.sample(t), script.at(t), "t = {t}");
        }
        assert_eq!(boxed.abort_requested(), None);
        assert_eq!(shared.abort_requested(), None);
    }

    #[test]
    fn a_poisoned_shared_source_asks_to_abort() {
        let inner = Arc::new(Mutex::new(OperatorScript::default()));
        let mut shared = SharedOperator::from_arc(inner.clone());
        let _ = std::thread::spawn(move || {
            let _guard = inner.lock();
            panic!("feeder dies holding the lock");
        })
        .join();
        assert_eq!(shared.sample(0.0), OperatorInput::default());
        assert_eq!(shared.abort_requested().as_deref(), Some(POISONED));
    }
}
