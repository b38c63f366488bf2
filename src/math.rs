//! Scalar and vector aliases shared by the whole crate.
//!
//! Frames and small 3D geometry use glam's `f64` types; matrices whose size depends on the robot
//! (constraint rows, pseudo-inverses) use nalgebra's dynamic matrices.

pub use glam::{DMat3, DQuat, DVec3};

/// Dynamic matrix of `f64` (row-major semantics as in nalgebra: `m[(row, col)]`).
pub type MatX = nalgebra::DMatrix<f64>;
/// Dynamic column vector of `f64`.
pub type VecX = nalgebra::DVector<f64>;

/// Rotation about the world-fixed Z-Y-X Euler angles of the conventions:
/// `R = Rz(yaw) * Ry(pitch) * Rx(roll)`.
pub fn rot_zyx(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> DMat3 {
    DMat3::from_rotation_z(yaw_rad)
        * DMat3::from_rotation_y(pitch_rad)
        * DMat3::from_rotation_x(roll_rad)
}

/// Z-Y-X Euler angles `(roll, pitch, yaw)` of a rotation matrix (inverse of [`rot_zyx`]).
/// At pitch = ±π/2 the decomposition is not unique; roll is then reported as 0.
pub fn euler_zyx(r: &DMat3) -> (f64, f64, f64) {
    // Column-major glam: r.x_axis is the first column.
    let r20 = r.x_axis.z;
    let pitch = (-r20).clamp(-1.0, 1.0).asin();
    if r20.abs() < 1.0 - 1e-12 {
        let roll = r.y_axis.z.atan2(r.z_axis.z);
        let yaw = r.x_axis.y.atan2(r.x_axis.x);
        (roll, pitch, yaw)
    } else {
        let yaw = (-r.y_axis.x).atan2(r.y_axis.y);
        (0.0, pitch, yaw)
    }
}

/// Wraps an angle to `(-π, π]`.
pub fn wrap_angle(a_rad: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut a = a_rad % two_pi;
    if a <= -std::f64::consts::PI {
        a += two_pi;
    } else if a > std::f64::consts::PI {
        a -= two_pi;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trip() {
        for &(r, p, y) in &[(0.1, -0.4, 2.0), (-1.2, 0.3, -3.0), (0.0, 0.0, 0.0)] {
            let m = rot_zyx(r, p, y);
            let (r2, p2, y2) = euler_zyx(&m);
            assert!((r - r2).abs() < 1e-12 && (p - p2).abs() < 1e-12 && (y - y2).abs() < 1e-12);
        }
    }

    #[test]
    fn wrap_stays_in_range() {
        assert!((wrap_angle(3.5) - (3.5 - std::f64::consts::TAU)).abs() < 1e-12);
        assert!((wrap_angle(-3.5) - (-3.5 + std::f64::consts::TAU)).abs() < 1e-12);
        assert_eq!(wrap_angle(0.25), 0.25);
    }
}
