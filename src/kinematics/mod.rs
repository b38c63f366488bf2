//! The kinematic model of the wheeled snake robot (Sec. 2, 4, 4.2; Eq. 1–8).

pub mod mode;
