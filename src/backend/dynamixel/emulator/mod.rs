//! An emulated chain of XM540-W270-R servos that answers Protocol 2.0 like the real ones, with
//! fault injection for tests (see `docs/dynamixel.md`, "Emulator").
//!
//! - [`servo`]: one servo's control table semantics and motion.
//! - [`chain`]: the bus: packet parsing, answers, faults, the chain clock.
//! - [`port`]: serving a chain in-process ([`EmulatorPort`]) or on a pty ([`PtyServer`]).

pub mod chain;
pub mod port;
pub mod servo;

pub use chain::{ChainClock, ChainStats, Emission, EmulatedChain, InjectedFault, StatusFault};
#[cfg(unix)]
pub use port::PtyServer;
pub use port::{lock, EmulatorPort, SharedChain};
pub use servo::EmulatedServo;

/// A chain shared behind a mutex, and an in-process port onto it.
pub fn in_process(chain: EmulatedChain) -> (SharedChain, EmulatorPort) {
    let shared = std::sync::Arc::new(std::sync::Mutex::new(chain));
    (shared.clone(), EmulatorPort::new(shared))
}

#[cfg(test)]
mod tests;
