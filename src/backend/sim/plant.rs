//! The plant: head pose plus all `2n−1` actual joint angles, driven by the servos and the
//! wheels' velocity constraints, then settled on the ground.
//!
//! One internal step of length `h`:
//! 1. the servos move (`servo.rs`), giving the *actual* joint velocities `ψ̇` (constant over
//!    the step);
//! 2. the head-pose rates `ṗ_h` follow from the grounded wheels (the set found at the end of
//!    the previous step, from geometry alone): for each grounded wheel i with axle centre
//!    `c_i` and unit axle `a_i`, the no-side-slip row `a_i · ċ_i = 0` (the constraint of Eq. 1,
//!    written with the general Jacobians and the actual full ψ, not the model's ψ~) and the
//!    vertical row `ẑ · ċ_i = 0`, with `ċ_i = J_{h,i} ṗ_h + J_{ψ,i} ψ̇`. The rows are solved for
//!    `ṗ_h` by least squares, minimum norm when under-determined (see [`solve_min_norm`]);
//!    the largest residual of the lateral rows is the *slip* (m/s);
//! 3. `p_h` is integrated by the midpoint rule (RK2) with the grounded set held;
//! 4. the body is settled vertically (`ground.rs`), which changes only z, roll and pitch;
//! 5. the grounded set is re-derived: a wheel pair is grounded when its lower axle end (for a
//!    level axle: its axle centre) is within `ground_tolerance_m` of the wheel-radius height.
//!
//! Optional slip (`slip_ratio ρ > 0`): the wheels get a rolling resistance `ρ` times their
//! lateral one. The rows then are the lateral rows with weight 1 and rolling-direction rows
//! `d_i · ċ_i = 0` with weight `√ρ`, i.e. the least-squares solution minimises the dissipated
//! power of anisotropic viscous friction `Σ (a_i·ċ_i)² + ρ (d_i·ċ_i)²`. `ρ = 0` is the ideal
//! passive wheel of the paper (Sec. 4: "grounded wheels do not slip").

use nalgebra::{Matrix6, SymmetricEigen, Vector6};

use super::ground::{lowest_point_shift, support_plane, Correction};
use super::servo::ServoBank;
use crate::kinematics::{Chain, Geometry};
use crate::math::{euler_zyx, rot_zyx, DVec3};

/// Parameters of the plant (see [`super::SimParams`] for the documented defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantParams {
    pub step_s: f64,
    pub track_width_m: f64,
    pub ground_tolerance_m: f64,
    pub slip_ratio: f64,
}

/// Relative eigenvalue threshold of the normal equations in [`solve_min_norm`]: eigenvalues
/// below `1e-3·λ_max` (singular values below about `0.03·σ_max`) count as zero, so the body
/// does not move along directions that its grounded wheels barely constrain. Such directions
/// appear when the grounded axles are nearly parallel (e.g. a U-shaped body with the wheels of
/// its bend lifted, or transiently while a mode switches): the exact least-squares solution
/// then turns millimetres of pitch-joint motion into decimetres of rolling in one step, which
/// no real robot does (rolling resistance). With the earlier `1e-10` a mode switch on a U-shaped
/// body moved the head 16 cm in 10 ms.
pub const NORMAL_EQ_REL_TOL: f64 = 1e-3;

/// Minimum-norm least-squares solution of the stacked rows `rows[i]·x = rhs[i]`: through the
/// normal equations `N = Σ rᵢrᵢᵀ` (6×6, on the stack) and their symmetric eigen-decomposition,
/// `x = Σ_{λ_j > tol} (v_jᵀ g / λ_j) v_j` with `g = Σ rᵢ·rhsᵢ`. This equals `pinv(M)·rhs` for the
/// stacked matrix `M` (the pseudo-inverse of the paper's notation). Zero right-hand side gives
/// exactly zero.
pub fn solve_min_norm(n: &Matrix6<f64>, g: &Vector6<f64>) -> Vector6<f64> {
    if g.iter().all(|v| *v == 0.0) {
        return Vector6::zeros();
    }
    let eig = SymmetricEigen::new(*n);
    let max = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
    let tol = NORMAL_EQ_REL_TOL * max;
    let mut x = Vector6::zeros();
    for j in 0..6 {
        let lambda = eig.eigenvalues[j];
        if lambda > tol && lambda > 0.0 {
            let v = eig.eigenvectors.column(j);
            x += v * (v.dot(g) / lambda);
        }
    }
    x
}

/// What happened in one step that the backend reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepReport {
    /// The support plane could not be found (points collinear in top view); fallback used.
    pub no_support_plane: bool,
}

/// The plant state and its scratch buffers.
#[derive(Debug, Clone)]
pub struct Plant {
    geometry: Geometry,
    params: PlantParams,
    head_pose: [f64; 6],
    servos: ServoBank,
    chain: Chain,
    grounded: Vec<bool>,
    slip_m_s: f64,
    time_s: f64,
    // Scratch.
    scratch: Chain,
    head_cols: [DVec3; 6],
    joint_cols: Vec<DVec3>,
    psi0: Vec<f64>,
    psi_mid: Vec<f64>,
    points: Vec<DVec3>,
}

impl Plant {
    /// A plant at head pose `head_pose` with the servos' actual angles, settled on the ground.
    pub fn new(
        geometry: &Geometry,
        head_pose: [f64; 6],
        servos: ServoBank,
        params: PlantParams,
    ) -> Plant {
        let chain = Chain::new(geometry, &head_pose, servos.actual());
        let mut plant = Plant {
            geometry: geometry.clone(),
            params,
            head_pose,
            scratch: chain.clone(),
            chain,
            grounded: vec![false; geometry.n],
            slip_m_s: 0.0,
            time_s: 0.0,
            head_cols: [DVec3::ZERO; 6],
            joint_cols: vec![DVec3::ZERO; geometry.joint_count()],
            psi0: servos.actual().to_vec(),
            psi_mid: servos.actual().to_vec(),
            points: Vec::with_capacity(2 * geometry.n),
            servos,
        };
        plant.settle();
        plant.update_grounded();
        plant
    }

    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }
    pub fn chain(&self) -> &Chain {
        &self.chain
    }
    pub fn head_pose(&self) -> [f64; 6] {
        self.head_pose
    }
    pub fn grounded(&self) -> &[bool] {
        &self.grounded
    }
    pub fn slip_m_s(&self) -> f64 {
        self.slip_m_s
    }
    pub fn time_s(&self) -> f64 {
        self.time_s
    }
    pub fn servos(&self) -> &ServoBank {
        &self.servos
    }
    pub fn servos_mut(&mut self) -> &mut ServoBank {
        &mut self.servos
    }
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// One internal step of `params.step_s` (see the module docs).
    pub fn step(&mut self) -> StepReport {
        let h = self.params.step_s;
        self.psi0.copy_from_slice(self.servos.actual());
        self.servos.step(h);
        let psidot: Vec<f64> = self.servos.velocities().to_vec();
        let moving = psidot.iter().any(|v| *v != 0.0);
        if moving {
            let p0 = self.head_pose;
            let psi0 = std::mem::take(&mut self.psi0);
            let (k1, _) = self.rates(&p0, &psi0, &psidot);
            let mut p_mid = p0;
            for c in 0..6 {
                p_mid[c] += 0.5 * h * k1[c];
            }
            let mut psi_mid = std::mem::take(&mut self.psi_mid);
            for ((m, q), v) in psi_mid.iter_mut().zip(&psi0).zip(&psidot) {
                *m = q + 0.5 * h * v;
            }
            let (k2, slip) = self.rates(&p_mid, &psi_mid, &psidot);
            self.psi0 = psi0;
            self.psi_mid = psi_mid;
            for c in 0..6 {
                self.head_pose[c] = p0[c] + h * k2[c];
            }
            self.slip_m_s = slip;
        } else {
            self.slip_m_s = 0.0;
        }
        self.time_s += h;
        self.chain.update(&self.head_pose, self.servos.actual());
        let report = if moving {
            self.settle()
        } else {
            StepReport::default()
        };
        self.update_grounded();
        report
    }

    /// Head-pose rates from the grounded wheels' rows at `(p, ψ)` for joint rates `ψ̇`, and the
    /// largest lateral residual (m/s).
    fn rates(&mut self, p: &[f64; 6], psi: &[f64], psidot: &[f64]) -> ([f64; 6], f64) {
        self.scratch.update(p, psi);
        let mut n = Matrix6::<f64>::zeros();
        let mut g = Vector6::<f64>::zeros();
        let w_roll = self.params.slip_ratio.max(0.0).sqrt();
        let mut lateral: Vec<(Vector6<f64>, f64)> = Vec::with_capacity(self.geometry.n);
        for i in 1..=self.geometry.n {
            if !self.grounded[i - 1] {
                continue;
            }
            let c = self.scratch.wheel_center(i);
            let axle = self.scratch.wheel_axle(i);
            let frame = self.geometry.wheel_frame(i);
            self.scratch
                .point_jacobian(frame, c, &mut self.head_cols, &mut self.joint_cols);
            let roll_dir = DVec3::Z.cross(axle).normalize_or_zero();
            let dirs = [
                (axle, 1.0, true),
                (DVec3::Z, 1.0, false),
                (roll_dir, w_roll, false),
            ];
            for (d, w, is_lateral) in dirs {
                if w == 0.0 {
                    continue;
                }
                let row = Vector6::from_fn(|c, _| w * d.dot(self.head_cols[c]));
                let rhs = -w
                    * self
                        .joint_cols
                        .iter()
                        .zip(psidot)
                        .map(|(col, v)| d.dot(*col) * v)
                        .sum::<f64>();
                n += row * row.transpose();
                g += row * rhs;
                if is_lateral {
                    lateral.push((row, rhs));
                }
            }
        }
        let x = solve_min_norm(&n, &g);
        let slip = lateral
            .iter()
            .map(|(row, rhs)| (row.dot(&x) - rhs).abs())
            .fold(0.0, f64::max);
        ([x[0], x[1], x[2], x[3], x[4], x[5]], slip)
    }

    /// Settles the body on the ground (see `ground.rs`) and updates the chain.
    fn settle(&mut self) -> StepReport {
        let half = 0.5 * self.params.track_width_m;
        self.points.clear();
        for i in 1..=self.geometry.n {
            let c = self.chain.wheel_center(i);
            let a = self.chain.wheel_axle(i);
            self.points.push(c + half * a);
            self.points.push(c - half * a);
        }
        let r = self.geometry.wheel_radius_m;
        let mut report = StepReport::default();
        let correction = match support_plane(&self.points) {
            Some(plane) => Correction::for_plane(&plane, r),
            None => {
                report.no_support_plane = true;
                let dz = lowest_point_shift(&self.points, r);
                (dz.abs() >= super::ground::CORRECTION_EPS).then_some(Correction {
                    pivot: DVec3::ZERO,
                    rot: crate::math::DMat3::IDENTITY,
                    dz_m: dz,
                    tilt_rad: 0.0,
                })
            }
        };
        if let Some(c) = correction {
            let p = self.head_pose;
            let origin = c.apply(DVec3::new(p[0], p[1], p[2]));
            let rot = c.rot * rot_zyx(p[3], p[4], p[5]);
            let (roll, pitch, yaw) = euler_zyx(&rot);
            // Keep yaw continuous (no ±π wrap jumps in the state).
            let yaw = p[5] + crate::math::wrap_angle(yaw - p[5]);
            self.head_pose = [origin.x, origin.y, origin.z, roll, pitch, yaw];
            self.chain.update(&self.head_pose, self.servos.actual());
        }
        report
    }

    /// A wheel pair is grounded when the lower of its two axle ends (its contact points, see
    /// `ground.rs`) is within `ground_tolerance_m` of the wheel-radius height. For a level
    /// axle this is the axle centre's height; a pair whose axle is rolled (the body twists when
    /// a base pitch joint bends next to a yaw bend) and that rests on one wheel counts as
    /// grounded too, since that wheel still keeps the pair from sliding sideways.
    fn update_grounded(&mut self) {
        let r = self.geometry.wheel_radius_m;
        let tol = self.params.ground_tolerance_m;
        let half = 0.5 * self.params.track_width_m;
        for i in 1..=self.geometry.n {
            let c = self.chain.wheel_center(i).z;
            let a = self.chain.wheel_axle(i).z;
            let low = c - half * a.abs();
            self.grounded[i - 1] = (low - r).abs() <= tol;
        }
    }

    /// Axle-centre heights of all wheels (m).
    pub fn wheel_heights_m(&self) -> Vec<f64> {
        (1..=self.geometry.n)
            .map(|i| self.chain.wheel_center(i).z)
            .collect()
    }

    /// The lowest point of the chain's frame origins, the tail tip and the hook tip (m): below
    /// zero means a part of the body is under the ground.
    pub fn lowest_body_point_m(&self) -> f64 {
        let frames = 2 * self.geometry.n;
        (1..=frames)
            .map(|k| self.chain.origin(k).z)
            .chain([self.chain.tail_tip().z, self.chain.hook_tip().z])
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::head_pose_for_base;
    use crate::robot::tests::paper_robot;

    pub(crate) fn plant_at(psi: &[f64]) -> Plant {
        let robot = paper_robot();
        let g = Geometry::of(&robot);
        let p = head_pose_for_base(&g, 0.0, 0.0, 0.3, psi);
        let limits = (1..=g.joint_count())
            .map(|k| robot.joint_limit_rad(k))
            .collect();
        let servos = ServoBank::new(psi, limits, std::f64::consts::PI, 0.0, 0.0, 0);
        let params = PlantParams {
            step_s: 0.01,
            track_width_m: 0.1,
            ground_tolerance_m: 1e-3,
            slip_ratio: 0.0,
        };
        Plant::new(&g, p, servos, params)
    }

    #[test]
    fn still_joints_do_not_move_the_robot_exactly() {
        let psi: Vec<f64> = (0..29)
            .map(|k| {
                if k % 2 == 0 {
                    0.4 * (0.7 * k as f64).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let mut plant = plant_at(&psi);
        assert!(plant.grounded().iter().all(|g| *g));
        let before = plant.head_pose();
        for _ in 0..50 {
            plant.step();
        }
        assert_eq!(plant.head_pose(), before);
        assert_eq!(plant.slip_m_s(), 0.0);
    }

    #[test]
    fn min_norm_solution_of_underdetermined_rows() {
        // One row x0 + x1 = 2: the minimum-norm solution is (1, 1, 0, ...).
        let r = Vector6::new(1.0, 1.0, 0.0, 0.0, 0.0, 0.0);
        let x = solve_min_norm(&(r * r.transpose()), &(r * 2.0));
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12);
        assert!(x.iter().skip(2).all(|v| v.abs() < 1e-12));
    }

    #[test]
    fn moving_joints_keep_the_body_on_the_ground() {
        let mut plant = plant_at(&[0.0; 29]);
        for k in (1..=29).step_by(2) {
            plant.servos_mut().set_goal(k - 1, 0.3);
        }
        for _ in 0..30 {
            plant.step();
        }
        for z in plant.wheel_heights_m() {
            assert!((z - 0.04).abs() < 1e-9, "{z}");
        }
        assert!(plant.grounded().iter().all(|g| *g));
    }
}
