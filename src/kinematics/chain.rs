//! Forward kinematics of the chain (conventions: `docs/model.md`).
//!
//! Frame 1 is the head frame (origin at the head tip, x forward). Joint k sits `l` behind the
//! origin of frame k along `−x_k`; frame k+1 has its origin at joint k and orientation
//! `R_{k+1} = R_k · Rot(axis_k, ψ_k)` with axis z for odd (yaw) and y for even (pitch) joints.
//! Wheel pair i < n is coaxial with pitch joint 2i (centre = origin of frame 2i+1, axle = its y
//! axis); wheel pair n is `l` behind joint 2n−1 (the tail tip), axle = y of frame 2n.

use crate::math::{euler_zyx, rot_zyx, DMat3, DVec3};

/// The geometry the kinematics needs from a robot description (`Geometry::of`, in
/// `robot.rs`: the kinematics does not depend on the robot file).
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// `n`, wheel pairs.
    pub n: usize,
    /// `n_h`, head-part wheel pairs.
    pub n_h: usize,
    /// `l` (m).
    pub link_length_m: f64,
    /// `r` (m).
    pub wheel_radius_m: f64,
    /// Hook tip in the head frame (m).
    pub hook_offset_m: DVec3,
}

impl Geometry {
    /// `2n − 1`.
    pub fn joint_count(&self) -> usize {
        2 * self.n - 1
    }

    /// `n + n_h + 1`, the length of `ψ~`.
    pub fn model_dof(&self) -> usize {
        self.n + self.n_h + 1
    }

    /// Frame number (1-based) of the first base link, `2n_h + 3`.
    pub fn base_frame(&self) -> usize {
        2 * self.n_h + 3
    }

    /// Joint numbers (1-based) of the entries of `ψ~` (Eq. 2): `1..=2n_h+2`, then the base yaw
    /// joints `2n_h+3, 2n_h+5, …, 2n−1`.
    pub fn model_joints(&self) -> Vec<usize> {
        self.model_joint_iter().collect()
    }

    /// [`Geometry::model_joints`] without allocating.
    pub fn model_joint_iter(&self) -> impl Iterator<Item = usize> {
        let head = 1..=2 * self.n_h + 2;
        let base_yaw = (2 * self.n_h + 3..=2 * self.n - 1).step_by(2);
        head.chain(base_yaw)
    }

    /// Expands `ψ~` to all `2n − 1` joint angles, the base pitch joints at 0 (as the model holds them).
    pub fn expand_model(&self, psi_model: &[f64], psi_full: &mut [f64]) {
        psi_full.iter_mut().for_each(|p| *p = 0.0);
        for (j, k) in self.model_joint_iter().enumerate() {
            psi_full[k - 1] = psi_model[j];
        }
    }

    /// The `ψ~` part of a full joint vector.
    pub fn model_part(&self, psi_full: &[f64]) -> Vec<f64> {
        self.model_joints()
            .into_iter()
            .map(|k| psi_full[k - 1])
            .collect()
    }

    /// Frame (1-based) to which wheel pair `i`'s centre and axle are attached.
    pub fn wheel_frame(&self, wheel: usize) -> usize {
        if wheel < self.n {
            2 * wheel + 1
        } else {
            2 * self.n
        }
    }
}

/// Every frame of the chain at one configuration.
#[derive(Debug, Clone)]
pub struct Chain {
    geometry: Geometry,
    origins: Vec<DVec3>,
    rotations: Vec<DMat3>,
    head_pose: [f64; 6],
    /// [`Chain::euler_rate_axes`] of `head_pose`, computed once per update.
    rate_axes: [DVec3; 3],
}

impl Chain {
    /// Forward kinematics from the head pose `p_h = [x, y, z, R, P, Y]` and all `2n−1` joint
    /// angles `ψ`.
    pub fn new(geometry: &Geometry, head_pose: &[f64; 6], psi: &[f64]) -> Chain {
        let frames = 2 * geometry.n;
        let mut chain = Chain {
            geometry: geometry.clone(),
            origins: vec![DVec3::ZERO; frames],
            rotations: vec![DMat3::IDENTITY; frames],
            head_pose: *head_pose,
            rate_axes: [DVec3::X, DVec3::Y, DVec3::Z],
        };
        chain.update(head_pose, psi);
        chain
    }

    /// Forward kinematics from the model vector `ψ~` (base pitch joints at 0).
    pub fn from_model(geometry: &Geometry, head_pose: &[f64; 6], psi_model: &[f64]) -> Chain {
        let mut psi = vec![0.0; geometry.joint_count()];
        geometry.expand_model(psi_model, &mut psi);
        Chain::new(geometry, head_pose, &psi)
    }

    /// Copies the configuration of `other` (a chain of the same geometry) without allocating.
    pub fn copy_from(&mut self, other: &Chain) {
        self.origins.copy_from_slice(&other.origins);
        self.rotations.copy_from_slice(&other.rotations);
        self.head_pose = other.head_pose;
        self.rate_axes = other.rate_axes;
    }

    /// Recomputes every frame in place (no allocation).
    pub fn update(&mut self, head_pose: &[f64; 6], psi: &[f64]) {
        assert_eq!(psi.len(), self.geometry.joint_count(), "ψ has 2n−1 entries");
        self.head_pose = *head_pose;
        self.rate_axes = euler_rate_axes(head_pose[4], head_pose[5]);
        self.origins[0] = DVec3::new(head_pose[0], head_pose[1], head_pose[2]);
        self.rotations[0] = rot_zyx(head_pose[3], head_pose[4], head_pose[5]);
        self.update_frames(psi, 1, self.origins.len() - 1);
    }

    /// Recomputes frames `from + 1 ..= through + 1` (as numbered by [`Chain::origin`]; `from ≥ 1`)
    /// the way [`Chain::update`] does, from frame `from` and joints `from ..= through` of `ψ`.
    /// Frame k+1 depends only on frame k and joint k, so when only joints `from` and beyond have
    /// changed since the last update this gives those frames bit for bit as a full update would,
    /// for the cost of the frames recomputed; the frames beyond `through + 1` are then stale.
    pub fn update_frames(&mut self, psi: &[f64], from: usize, through: usize) {
        let l = self.geometry.link_length_m;
        for k in from.max(1)..=through.min(self.origins.len() - 1) {
            let r = self.rotations[k - 1];
            self.origins[k] = self.origins[k - 1] - l * r.x_axis;
            let angle = psi[k - 1];
            // A joint at exactly 0 (the model's base pitch joints always) turns nothing.
            self.rotations[k] = if angle == 0.0 {
                r
            } else if k % 2 == 1 {
                r * DMat3::from_rotation_z(angle)
            } else {
                r * DMat3::from_rotation_y(angle)
            };
        }
    }

    /// The geometry this chain was built with.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// Origin of frame `k` (1-based).
    pub fn origin(&self, frame: usize) -> DVec3 {
        self.origins[frame - 1]
    }

    /// Rotation of frame `k` (1-based) in the world.
    pub fn rotation(&self, frame: usize) -> DMat3 {
        self.rotations[frame - 1]
    }

    /// World axis of joint `k` (1-based): z of frame k for odd k, y for even k.
    pub fn joint_axis(&self, joint: usize) -> DVec3 {
        let r = self.rotations[joint - 1];
        if joint % 2 == 1 {
            r.z_axis
        } else {
            r.y_axis
        }
    }

    /// World position of joint `k` (the origin of frame k+1).
    pub fn joint_position(&self, joint: usize) -> DVec3 {
        self.origins[joint]
    }

    /// Centre of wheel pair `i` (1-based).
    pub fn wheel_center(&self, wheel: usize) -> DVec3 {
        if wheel < self.geometry.n {
            self.origins[2 * wheel]
        } else {
            self.tail_tip()
        }
    }

    /// Axle direction (unit) of wheel pair `i`.
    pub fn wheel_axle(&self, wheel: usize) -> DVec3 {
        self.rotation(self.geometry.wheel_frame(wheel)).y_axis
    }

    /// The head tip (origin of frame 1).
    pub fn head_tip(&self) -> DVec3 {
        self.origins[0]
    }

    /// The hook tip, fixed in the head frame.
    pub fn hook_tip(&self) -> DVec3 {
        self.origins[0] + self.rotations[0] * self.geometry.hook_offset_m
    }

    /// The tail tip, `l` behind the last joint along `−x_{2n}` (centre of wheel n).
    pub fn tail_tip(&self) -> DVec3 {
        let last = self.origins.len() - 1;
        self.origins[last] - self.geometry.link_length_m * self.rotations[last].x_axis
    }

    /// The head pose `p_h` the chain was built from.
    pub fn head_pose(&self) -> [f64; 6] {
        self.head_pose
    }

    /// Points of the body, head to tail: the head tip, every joint, the tail tip (m).
    pub fn body_points(&self) -> Vec<[f64; 3]> {
        let mut pts = vec![self.head_tip().to_array()];
        pts.extend((1..=self.geometry().joint_count()).map(|k| self.joint_position(k).to_array()));
        pts.push(self.tail_tip().to_array());
        pts
    }

    /// `p~_t = [x_t, y_t, Y_t]`, `Y_t = atan2` of frame 2n's x axis in the world.
    pub fn tail_pose(&self) -> [f64; 3] {
        let t = self.tail_tip();
        let x = self.rotations[self.rotations.len() - 1].x_axis;
        [t.x, t.y, x.y.atan2(x.x)]
    }

    /// Axes of the Euler-rate map for `R = Rz(Y) Ry(P) Rx(R)`: `ω = e_R Ṙ + e_P Ṗ + e_Y Ẏ`.
    pub fn euler_rate_axes(&self) -> [DVec3; 3] {
        self.rate_axes
    }

    /// Jacobian of the world velocity of point `p` (world coordinates) rigidly attached to frame
    /// `m`: `v = Σ head[c]·ṗ_h[c] + Σ joints[k−1]·ψ̇_k`. Joints `k ≥ m` do not move the point and
    /// get zero columns. `joints` must hold `2n − 1` entries.
    pub fn point_jacobian(
        &self,
        frame: usize,
        p: DVec3,
        head: &mut [DVec3; 6],
        joints: &mut [DVec3],
    ) {
        self.point_head_columns(p, head);
        for (k0, col) in joints.iter_mut().enumerate() {
            *col = self.point_joint_column(frame, p, k0 + 1);
        }
    }

    /// [`Chain::point_jacobian`] with only the columns of the joints in `only` (1-based) written;
    /// the other entries of `joints` are left as they are.
    pub fn point_jacobian_of(
        &self,
        frame: usize,
        p: DVec3,
        head: &mut [DVec3; 6],
        joints: &mut [DVec3],
        only: &[usize],
    ) {
        self.point_head_columns(p, head);
        for &k in only {
            joints[k - 1] = self.point_joint_column(frame, p, k);
        }
    }

    fn point_head_columns(&self, p: DVec3, head: &mut [DVec3; 6]) {
        let lever = p - self.origins[0];
        let axes = self.euler_rate_axes();
        head[0] = DVec3::X;
        head[1] = DVec3::Y;
        head[2] = DVec3::Z;
        for c in 0..3 {
            head[3 + c] = axes[c].cross(lever);
        }
    }

    fn point_joint_column(&self, frame: usize, p: DVec3, k: usize) -> DVec3 {
        if k < frame {
            self.joint_axis(k).cross(p - self.joint_position(k))
        } else {
            DVec3::ZERO
        }
    }

    /// Jacobian of the world angular velocity of frame `m`, in the same layout as
    /// [`Chain::point_jacobian`].
    pub fn angular_jacobian(&self, frame: usize, head: &mut [DVec3; 6], joints: &mut [DVec3]) {
        let axes = self.euler_rate_axes();
        head[0] = DVec3::ZERO;
        head[1] = DVec3::ZERO;
        head[2] = DVec3::ZERO;
        head[3..].copy_from_slice(&axes);
        for (k0, col) in joints.iter_mut().enumerate() {
            let k = k0 + 1;
            *col = if k < frame {
                self.joint_axis(k)
            } else {
                DVec3::ZERO
            };
        }
    }
}

/// Axes of the Euler-rate map at head pitch `P` and yaw `Y` ([`Chain::euler_rate_axes`]).
fn euler_rate_axes(pitch: f64, yaw: f64) -> [DVec3; 3] {
    let rz = DMat3::from_rotation_z(yaw);
    let e_roll = rz * (DMat3::from_rotation_y(pitch) * DVec3::X);
    let e_pitch = rz * DVec3::Y;
    [e_roll, e_pitch, DVec3::Z]
}

/// The head pose that puts the first base link (frame `2n_h+3`) level with yaw `base_yaw_rad`
/// and the centre of wheel `n_h+1` at `(x, y, r)`, for joint angles `ψ` — the inverse placement
/// by which users place the robot by its base.
pub fn head_pose_for_base(
    geometry: &Geometry,
    base_x_m: f64,
    base_y_m: f64,
    base_yaw_rad: f64,
    psi: &[f64],
) -> [f64; 6] {
    let at_origin = Chain::new(geometry, &[0.0; 6], psi);
    let b = geometry.base_frame();
    let r_target = DMat3::from_rotation_z(base_yaw_rad);
    let r_head = r_target * at_origin.rotation(b).transpose();
    let c_target = DVec3::new(base_x_m, base_y_m, geometry.wheel_radius_m);
    let o_head = c_target - r_head * at_origin.origin(b);
    let (roll, pitch, yaw) = euler_zyx(&r_head);
    [o_head.x, o_head.y, o_head.z, roll, pitch, yaw]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::tests::paper_robot;

    #[test]
    fn straight_level_chain_lies_along_minus_x() {
        let g = Geometry::of(&paper_robot());
        let chain = Chain::new(&g, &[0.0, 0.0, 0.04, 0.0, 0.0, 0.0], &vec![0.0; 29]);
        let tail = chain.tail_tip();
        assert!((tail.x + 30.0 * 0.0985).abs() < 1e-12);
        assert!((chain.wheel_center(3).x + 6.0 * 0.0985).abs() < 1e-12);
        assert!((chain.wheel_axle(5) - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn check_value_head_pose_from_base() {
        let g = Geometry::of(&paper_robot());
        let mut psi_m: Vec<f64> = vec![0.2, -0.5, 0.1, -0.3, -0.2, 0.6];
        psi_m.extend((0..12).map(|j| 0.7 * (0.8 * j as f64).sin()));
        let mut psi = vec![0.0; 29];
        g.expand_model(&psi_m, &mut psi);
        let p = head_pose_for_base(&g, 0.0, 0.0, 0.0, &psi);
        let expected = [0.53949, 0.03786, 0.17021, -0.12311, 0.17840, -0.14974];
        for (a, b) in p.iter().zip(expected) {
            assert!((a - b).abs() < 1e-5, "{p:?}");
        }
        let chain = Chain::new(&g, &p, &psi);
        let c = chain.wheel_center(3);
        assert!(c.distance(DVec3::new(0.0, 0.0, 0.04)) < 1e-12);
        assert!((chain.rotation(7) - DMat3::IDENTITY)
            .to_cols_array()
            .iter()
            .all(|v| v.abs() < 1e-12));
    }
}
