//! Constraint rows `A_σ ṗ_h = B_σ ψ̇~` (Eq. 1, 3) and the two-point rows (Eq. 4–8).
//!
//! Every row is the time derivative of a velocity-level constraint `J_p ṗ_h + J_ψ ψ̇~ = 0`, with
//! `A = −J_p` and `B = J_ψ`, computed analytically from the geometric Jacobian (joint axis ×
//! lever arm, Euler-rate map for the head). Row order (conventions):
//! 1. for each grounded wheel i in increasing order: axle-centre velocity along the axle (m/s);
//! 2. vertical velocity of wheel `n_h+1`'s axle centre (m/s);
//! 3. world x and 4. world y component of the angular velocity of frame `2n_h+3` (rad/s).
//!
//! [`ModelRows`] computes the rows of *every* wheel once per configuration; a mode then only
//! selects rows ([`ModelRows::phase_matrices`]), so evaluating many modes at one posture costs one
//! forward kinematics.

use crate::kinematics::chain::{Chain, Geometry};
use crate::kinematics::mode::{Mode, ModelPhase};
use crate::math::{DVec3, MatX};

/// Floor of the tail-yaw denominator `x_x² + x_y²` (`x`: the x axis of frame 2n, a unit vector).
///
/// `Y_t` is undefined when the tail link points straight up or down (`x_x² + x_y² = 0`), and the
/// rate `Ẏ_t = (x_x ẋ_y − x_y ẋ_x)/(x_x² + x_y²)` and its derivative (`row_gradient.rs`, which
/// divides by the square of the denominator) grow without bound as it gets there. The floor
/// keeps both finite: it is reached only within 1e-6 rad of vertical, where the row's entries
/// are then of order `|x_x, x_y|/1e-12 ≤ 1e6` and the gradient's of order 1e12 (a tail that
/// steep is far outside the two-point phase, where the tail lies on the floor).
pub const TAIL_YAW_MIN_PLANAR_SQ: f64 = 1e-12;

/// `x_x² + x_y²` of the x axis `x` of frame 2n, floored at [`TAIL_YAW_MIN_PLANAR_SQ`].
pub fn tail_yaw_planar_sq(x: DVec3) -> f64 {
    (x.x * x.x + x.y * x.y).max(TAIL_YAW_MIN_PLANAR_SQ)
}

/// The rows of the model for all wheels at one configuration.
#[derive(Debug, Clone)]
pub struct ModelRows {
    /// `A` part of the no-side-slip row of every wheel pair (n × 6), wheel i at row i−1.
    pub lateral_a: MatX,
    /// `B` part of the no-side-slip row of every wheel pair (n × dof).
    pub lateral_b: MatX,
    /// `A` part of rows 2–4 (3 × 6).
    pub planar_a: MatX,
    /// `B` part of rows 2–4 (3 × dof).
    pub planar_b: MatX,
    /// `J~_t1` of Eq. (4) (3 × 6), rows `[ẋ_t, ẏ_t, Ẏ_t]`.
    pub tail_j1: MatX,
    /// `J~_t2` of Eq. (4) (3 × dof).
    pub tail_j2: MatX,
    scratch_joints: Vec<DVec3>,
    model_joints: Vec<usize>,
}

impl ModelRows {
    /// Allocates the rows for a geometry (all zero until [`ModelRows::compute`]).
    pub fn new(geometry: &Geometry) -> Self {
        let (n, dof) = (geometry.n, geometry.model_dof());
        ModelRows {
            lateral_a: MatX::zeros(n, 6),
            lateral_b: MatX::zeros(n, dof),
            planar_a: MatX::zeros(3, 6),
            planar_b: MatX::zeros(3, dof),
            tail_j1: MatX::zeros(3, 6),
            tail_j2: MatX::zeros(3, dof),
            scratch_joints: vec![DVec3::ZERO; geometry.joint_count()],
            model_joints: geometry.model_joints(),
        }
    }

    /// Rows at a chain's configuration (allocates; see [`ModelRows::compute`] for the in-place form).
    pub fn of(chain: &Chain) -> Self {
        let mut rows = ModelRows::new(chain.geometry());
        rows.compute(chain);
        rows
    }

    /// Copies every row of `other` (rows of the same geometry) without allocating.
    pub fn copy_from(&mut self, other: &ModelRows) {
        self.lateral_a.copy_from(&other.lateral_a);
        self.lateral_b.copy_from(&other.lateral_b);
        self.planar_a.copy_from(&other.planar_a);
        self.planar_b.copy_from(&other.planar_b);
        self.tail_j1.copy_from(&other.tail_j1);
        self.tail_j2.copy_from(&other.tail_j2);
    }

    /// Fills every row from the chain, without allocating.
    pub fn compute(&mut self, chain: &Chain) {
        self.compute_rows(chain, |_| true, true);
    }

    /// Fills the rows [`ModelRows::phase_matrices`] reads for `mode` in `phase`: the lateral
    /// rows of its grounded wheels, the planar rows, and the tail rows in the two-point phase.
    /// The others keep the values of the last computation that filled them. Each row filled is
    /// the same, bit for bit, as [`ModelRows::compute`] gives.
    pub fn compute_for(&mut self, chain: &Chain, mode: &Mode, phase: ModelPhase) {
        self.compute_rows(
            chain,
            |wheel| mode.grounded().get(wheel - 1).copied().unwrap_or(false),
            phase == ModelPhase::TwoPoint,
        );
    }

    fn compute_rows(&mut self, chain: &Chain, lateral: impl Fn(usize) -> bool, tail: bool) {
        let g = chain.geometry();
        let mut head = [DVec3::ZERO; 6];
        let mut joints = std::mem::take(&mut self.scratch_joints);
        for wheel in (1..=g.n).filter(|&w| lateral(w)) {
            let frame = g.wheel_frame(wheel);
            let axle = chain.wheel_axle(wheel);
            let center = chain.wheel_center(wheel);
            chain.point_jacobian_of(frame, center, &mut head, &mut joints, &self.model_joints);
            self.put_row(Target::Lateral(wheel - 1), &head, &joints, |v| axle.dot(v));
        }
        let base_wheel = g.n_h + 1;
        chain.point_jacobian_of(
            g.wheel_frame(base_wheel),
            chain.wheel_center(base_wheel),
            &mut head,
            &mut joints,
            &self.model_joints,
        );
        self.put_row(Target::Planar(0), &head, &joints, |v| v.z);
        chain.angular_jacobian(g.base_frame(), &mut head, &mut joints);
        self.put_row(Target::Planar(1), &head, &joints, |v| v.x);
        self.put_row(Target::Planar(2), &head, &joints, |v| v.y);
        if tail {
            self.compute_tail_rows(chain, &mut head, &mut joints);
        }
        self.scratch_joints = joints;
    }

    /// Tail rows: ṗ~_t = J~_t1 ṗ_h + J~_t2 ψ̇~ (Eq. 4). These are forward maps, not constraints,
    /// so they are stored with their own sign (no A = −J_p flip).
    fn compute_tail_rows(&mut self, chain: &Chain, head: &mut [DVec3; 6], joints: &mut [DVec3]) {
        let tail_frame = 2 * chain.geometry().n;
        chain.point_jacobian_of(
            tail_frame,
            chain.tail_tip(),
            head,
            joints,
            &self.model_joints,
        );
        self.put_row(Target::Tail(0), head, joints, |v| v.x);
        self.put_row(Target::Tail(1), head, joints, |v| v.y);
        // Ẏ_t = (x_x ẋ_y − x_y ẋ_x) / (x_x² + x_y²) with ẋ = ω × x, x = x axis of frame 2n.
        let x = chain.rotation(tail_frame).x_axis;
        let planar_sq = tail_yaw_planar_sq(x);
        chain.angular_jacobian(tail_frame, head, joints);
        self.put_row(Target::Tail(2), head, joints, |w| {
            let xd = w.cross(x);
            (x.x * xd.y - x.y * xd.x) / planar_sq
        });
    }

    /// Writes one row. Constraint rows: `A` entries are `−f(head column)` and `B` entries
    /// `f(joint column)` over the model joints. Tail rows (`J~_t1`, `J~_t2`) keep the sign of `f`.
    fn put_row(
        &mut self,
        target: Target,
        head: &[DVec3; 6],
        joints: &[DVec3],
        f: impl Fn(DVec3) -> f64,
    ) {
        let (a, b, row) = match target {
            Target::Lateral(r) => (&mut self.lateral_a, &mut self.lateral_b, r),
            Target::Planar(r) => (&mut self.planar_a, &mut self.planar_b, r),
            Target::Tail(r) => (&mut self.tail_j1, &mut self.tail_j2, r),
        };
        let sign_a = if matches!(target, Target::Tail(_)) {
            1.0
        } else {
            -1.0
        };
        for (c, v) in head.iter().enumerate() {
            a[(row, c)] = sign_a * f(*v);
        }
        for (j, &k) in self.model_joints.iter().enumerate() {
            b[(row, j)] = f(joints[k - 1]);
        }
    }

    /// Shape of `(A_p, B_p)` for a mode and phase: `(n_σ+3) × 6` and `(n_σ+3) × dof` in phase 1,
    /// `(n_σ+6) × 9` and `(n_σ+6) × dof` in phase 2.
    pub fn phase_shape(&self, mode: &Mode, phase: ModelPhase) -> ((usize, usize), (usize, usize)) {
        let dof = self.lateral_b.ncols();
        match phase {
            ModelPhase::HeadPose => ((mode.n_sigma() + 3, 6), (mode.n_sigma() + 3, dof)),
            ModelPhase::TwoPoint => ((mode.n_sigma() + 6, 9), (mode.n_sigma() + 6, dof)),
        }
    }

    /// `A_σ, B_σ` (Eq. 3) in phase 1, `A~_σ, B~_σ` (Eq. 8) in phase 2, written into `a` and `b`.
    /// They are resized only if their shape is wrong, so a caller that keeps one pair per mode
    /// does not allocate.
    pub fn phase_matrices(&self, mode: &Mode, phase: ModelPhase, a: &mut MatX, b: &mut MatX) {
        let (sa, sb) = self.phase_shape(mode, phase);
        if a.shape() != sa {
            *a = MatX::zeros(sa.0, sa.1);
        }
        if b.shape() != sb {
            *b = MatX::zeros(sb.0, sb.1);
        }
        a.fill(0.0);
        let mut row = 0;
        for wheel in mode.grounded_wheels() {
            a.view_mut((row, 0), (1, 6))
                .copy_from(&self.lateral_a.row(wheel - 1));
            b.row_mut(row).copy_from(&self.lateral_b.row(wheel - 1));
            row += 1;
        }
        a.view_mut((row, 0), (3, 6)).copy_from(&self.planar_a);
        b.view_mut((row, 0), (3, b.ncols()))
            .copy_from(&self.planar_b);
        row += 3;
        if phase == ModelPhase::TwoPoint {
            // A~ = [[A, 0], [−J~_t1, I_3]], B~ = [B; J~_t2] (Eq. 8).
            for i in 0..3 {
                for c in 0..6 {
                    a[(row + i, c)] = -self.tail_j1[(i, c)];
                }
                a[(row + i, 6 + i)] = 1.0;
            }
            b.view_mut((row, 0), (3, b.ncols()))
                .copy_from(&self.tail_j2);
        }
    }

    /// Allocating form of [`ModelRows::phase_matrices`].
    pub fn matrices(&self, mode: &Mode, phase: ModelPhase) -> (MatX, MatX) {
        let (mut a, mut b) = (MatX::zeros(0, 0), MatX::zeros(0, 0));
        self.phase_matrices(mode, phase, &mut a, &mut b);
        (a, b)
    }
}

#[derive(Clone, Copy)]
enum Target {
    Lateral(usize),
    Planar(usize),
    Tail(usize),
}
