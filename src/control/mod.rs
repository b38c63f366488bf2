//! The controller (Sec. 4.1, 5; Eq. 9–30), the native core that every mission phase calls once
//! per control cycle.
//!
//! - [`params`]: every tuning knob, with the paper's values as defaults.
//! - [`evaluation`]: `V = w_v·[V1, V2, V3]` and `η = ∂V/∂ψ~` (Eq. 15, 23–30).
//! - [`factor`]: one SVD per model matrix (one-sided Jacobi, into reusable buffers).
//! - [`gram`]: the same quantities from a Cholesky factorisation of a well-conditioned Gram matrix.
//! - [`joint_input`]: `u = u_c + u_ker` and the input constraint (Eq. 12–14, 22).
//! - [`selection`]: mode selection by closed-loop prediction (Eq. 18–21).
//! - [`controller`]: selection every `t_σ` plus the joint input every `t_s`.
//! - [`shape`]: shape fitting to a backbone curve (Eq. 9–11).
//! - [`estimator`]: the head pose estimate through the model (Sec. 6).

pub mod controller;
pub mod estimator;
pub mod evaluation;
pub mod factor;
pub mod gram;
pub mod joint_input;
pub mod params;
pub mod selection;
pub mod shape;

pub use controller::{Controller, SelectionStart, SelectionWait, Tick, TickOutcome};
pub use estimator::{EstimateSource, Estimator};
pub use joint_input::{JointInput, ModelState, StepOutput, Target};
pub use params::{ControlParams, EtaMethod};
pub use selection::{ModeSelector, Selection};
pub use shape::{Curve, Profile};
