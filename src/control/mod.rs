//! The controller (Sec. 4.1, 5; Eq. 9–30).

pub mod evaluation;
pub mod joint_input;
pub mod params;

pub use params::ControlParams;
