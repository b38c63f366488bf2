//! Tests of the model against the conventions' check value and against finite differences of
//! the forward kinematics.

use super::*;
use crate::kinematics::rank::{gram_det_columns, gram_det_rows, numerical_rank, pinv};
use crate::math::{DMat3, DVec3, MatX, VecX};
use crate::robot::tests::{paper_robot, second_robot};

pub(crate) fn check_value_posture() -> (Geometry, [f64; 6], Vec<f64>) {
    let g = Geometry::of(&paper_robot());
    let mut psi_m: Vec<f64> = vec![0.2, -0.5, 0.1, -0.3, -0.2, 0.6];
    psi_m.extend((0..12).map(|j| 0.7 * (0.8 * j as f64).sin()));
    let mut psi = vec![0.0; g.joint_count()];
    g.expand_model(&psi_m, &mut psi);
    let p = head_pose_for_base(&g, 0.0, 0.0, 0.0, &psi);
    (g, p, psi_m)
}

fn rel_close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn conventions_check_value_phase_1() {
    let (g, p, psi_m) = check_value_posture();
    let chain = Chain::from_model(&g, &p, &psi_m);
    let rows = ModelRows::of(&chain);
    let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
    let (a, b) = rows.matrices(&mode, ModelPhase::HeadPose);
    assert_eq!(a.shape(), (11, 6));
    assert_eq!(b.shape(), (11, 18));
    assert_eq!(numerical_rank(&a).unwrap(), 6);
    assert_eq!(numerical_rank(&b).unwrap(), 11);
    let v2 = gram_det_columns(&a).unwrap();
    let v3 = gram_det_rows(&b).unwrap();
    assert!(rel_close(v2, 20.007, 5e-5), "V2 = {v2}");
    assert!(rel_close(v3, 9.103e-12, 1e-4), "V3 = {v3}");
    let pdot = VecX::from_column_slice(&[0.02, 0.0, 0.01, 0.0, 0.0, 0.05]);
    let u = pinv(&b).unwrap() * (&a * pdot);
    assert!(rel_close(u.norm(), 0.21405, 5e-5), "|u| = {}", u.norm());
}

#[test]
fn conventions_check_value_phase_2() {
    let (g, p, psi_m) = check_value_posture();
    let chain = Chain::from_model(&g, &p, &psi_m);
    let rows = ModelRows::of(&chain);
    let mode: Mode = "LLGLLGGLGLGLGLL".parse().unwrap();
    let (a, b) = rows.matrices(&mode, ModelPhase::TwoPoint);
    assert_eq!(a.shape(), (12, 9));
    assert_eq!(b.shape(), (12, 18));
    assert_eq!(numerical_rank(&a).unwrap(), 9);
    assert_eq!(numerical_rank(&b).unwrap(), 12);
    let v2 = gram_det_columns(&a).unwrap();
    let v3 = gram_det_rows(&b).unwrap();
    assert!(rel_close(v2, 9.2141, 5e-5), "V2 = {v2}");
    assert!(rel_close(v3, 1.2164e-10, 5e-4), "V3 = {v3}");
    let wdot = VecX::from_column_slice(&[0.02, 0.0, 0.01, 0.0, 0.0, 0.05, 0.0, -0.03, 0.0]);
    let u = pinv(&b).unwrap() * (&a * wdot);
    assert!(rel_close(u.norm(), 0.85785, 5e-5), "|u| = {}", u.norm());
    let t = chain.tail_pose();
    assert!(
        (t[0] + 1.37265).abs() < 1e-5 && (t[1] + 1.32591).abs() < 1e-5,
        "{t:?}"
    );
    assert!((chain.tail_tip().z - 0.04).abs() < 1e-9);
    assert!((t[2] - 1.70399).abs() < 1e-5, "{t:?}");
}

/// Small deterministic generator for random postures (xorshift64*).
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * x
    }
}

fn random_posture(g: &Geometry, rng: &mut Rng) -> ([f64; 6], Vec<f64>) {
    let p = [
        rng.uniform(-1.0, 1.0),
        rng.uniform(-1.0, 1.0),
        rng.uniform(0.0, 0.3),
        rng.uniform(-0.5, 0.5),
        rng.uniform(-0.6, 0.6),
        rng.uniform(-3.0, 3.0),
    ];
    let psi = (0..g.model_dof()).map(|_| rng.uniform(-1.2, 1.2)).collect();
    (p, psi)
}

/// Angular velocity from `R(+h)`, `R(−h)`: `(R₊ − R₋) R₀ᵀ / 2h ≈ [ω]×`.
fn omega_fd(rp: DMat3, rm: DMat3, r0: DMat3, h: f64) -> DVec3 {
    let w = (rp - rm) * r0.transpose() * (1.0 / (2.0 * h));
    DVec3::new(
        w.y_axis.z - w.z_axis.y,
        w.z_axis.x - w.x_axis.z,
        w.x_axis.y - w.y_axis.x,
    ) * 0.5
}

/// Central differences of every row with respect to one coordinate (`col < 6`: head pose,
/// otherwise `ψ~` entry `col − 6`). Returns the lateral velocity of each wheel, row-2 to row-4
/// quantities and the tail rates, in the rows' layout with the forward (`J`) sign.
fn fd_rows(g: &Geometry, p: &[f64; 6], psi: &[f64], col: usize) -> (Vec<f64>, [f64; 3], [f64; 3]) {
    let h = 1e-6;
    let (mut pp, mut pm, mut sp, mut sm) = (*p, *p, psi.to_vec(), psi.to_vec());
    if col < 6 {
        pp[col] += h;
        pm[col] -= h;
    } else {
        sp[col - 6] += h;
        sm[col - 6] -= h;
    }
    let c0 = Chain::from_model(g, p, psi);
    let cp = Chain::from_model(g, &pp, &sp);
    let cm = Chain::from_model(g, &pm, &sm);
    let lateral = (1..=g.n)
        .map(|i| {
            c0.wheel_axle(i)
                .dot((cp.wheel_center(i) - cm.wheel_center(i)) / (2.0 * h))
        })
        .collect();
    let b = g.base_frame();
    let vz = (cp.wheel_center(g.n_h + 1).z - cm.wheel_center(g.n_h + 1).z) / (2.0 * h);
    let w = omega_fd(cp.rotation(b), cm.rotation(b), c0.rotation(b), h);
    let (tp, tm) = (cp.tail_pose(), cm.tail_pose());
    let tail = [
        (tp[0] - tm[0]) / (2.0 * h),
        (tp[1] - tm[1]) / (2.0 * h),
        crate::math::wrap_angle(tp[2] - tm[2]) / (2.0 * h),
    ];
    (lateral, [vz, w.x, w.y], tail)
}

fn check_rows_against_fd(g: &Geometry, seed: u64) {
    let mut rng = Rng::new(seed);
    for _ in 0..5 {
        let (p, psi) = random_posture(g, &mut rng);
        let rows = ModelRows::of(&Chain::from_model(g, &p, &psi));
        for col in 0..6 + g.model_dof() {
            let (lat, planar, tail) = fd_rows(g, &p, &psi, col);
            // Analytic forward Jacobian entries: −A for head columns, B for joint columns.
            let pick = |a: &MatX, b: &MatX, r: usize, forward_sign_a: f64| {
                if col < 6 {
                    forward_sign_a * a[(r, col)]
                } else {
                    b[(r, col - 6)]
                }
            };
            for (i, fd) in lat.iter().enumerate() {
                let an = pick(&rows.lateral_a, &rows.lateral_b, i, -1.0);
                assert!(
                    (an - fd).abs() < 1e-6,
                    "wheel {} col {col}: {an} vs {fd}",
                    i + 1
                );
            }
            for (r, fd) in planar.iter().enumerate() {
                let an = pick(&rows.planar_a, &rows.planar_b, r, -1.0);
                assert!(
                    (an - fd).abs() < 1e-6,
                    "planar row {r} col {col}: {an} vs {fd}"
                );
            }
            for (r, fd) in tail.iter().enumerate() {
                let an = pick(&rows.tail_j1, &rows.tail_j2, r, 1.0);
                assert!(
                    (an - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                    "tail row {r} col {col}: {an} vs {fd}"
                );
            }
        }
    }
}

#[test]
fn rows_match_finite_differences_paper_robot() {
    check_rows_against_fd(&Geometry::of(&paper_robot()), 1);
}

#[test]
fn rows_match_finite_differences_second_robot() {
    check_rows_against_fd(&Geometry::of(&second_robot()), 2);
}

#[test]
fn null_space_of_b_keeps_grounded_wheels_from_side_slip() {
    // A joint velocity in the null space of B_σ, with the head still, leaves every grounded
    // wheel's lateral velocity zero to first order (measured on the forward kinematics).
    let (g, p, psi) = check_value_posture();
    let chain = Chain::from_model(&g, &p, &psi);
    let rows = ModelRows::of(&chain);
    let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
    let (_, b) = rows.matrices(&mode, ModelPhase::HeadPose);
    let mut rng = Rng::new(7);
    let eta = VecX::from_iterator(
        g.model_dof(),
        (0..g.model_dof()).map(|_| rng.uniform(-1.0, 1.0)),
    );
    let proj = MatX::identity(g.model_dof(), g.model_dof()) - pinv(&b).unwrap() * &b;
    let dpsi = proj * eta;
    assert!(dpsi.norm() > 0.1, "the null space is not empty");
    let h = 1e-6;
    let shifted: Vec<f64> = psi
        .iter()
        .zip(dpsi.iter())
        .map(|(a, d)| a + h * d)
        .collect();
    let moved = Chain::from_model(&g, &p, &shifted);
    for wheel in mode.grounded_wheels() {
        let v = (moved.wheel_center(wheel) - chain.wheel_center(wheel)) / h;
        let lateral = chain.wheel_axle(wheel).dot(v);
        assert!(
            lateral.abs() < 1e-5,
            "wheel {wheel} slips sideways at {lateral} m/s"
        );
    }
    // …but a lifted base wheel generally does move sideways.
    let lifted = (g.n_h + 2..=g.n).find(|&w| !mode.is_grounded(w)).unwrap();
    let v = (moved.wheel_center(lifted) - chain.wheel_center(lifted)) / h;
    assert!(chain.wheel_axle(lifted).dot(v).abs() > 1e-4);
}

#[test]
fn head_pose_for_base_places_second_robot() {
    let g = Geometry::of(&second_robot());
    let mut rng = Rng::new(3);
    let (_, psi_m) = random_posture(&g, &mut rng);
    let mut psi = vec![0.0; g.joint_count()];
    g.expand_model(&psi_m, &mut psi);
    let p = head_pose_for_base(&g, 0.3, -0.2, 1.1, &psi);
    let chain = Chain::new(&g, &p, &psi);
    assert!(
        chain
            .wheel_center(g.n_h + 1)
            .distance(DVec3::new(0.3, -0.2, g.wheel_radius_m))
            < 1e-12
    );
    let rb = chain.rotation(g.base_frame());
    assert!((rb - DMat3::from_rotation_z(1.1))
        .to_cols_array()
        .iter()
        .all(|v| v.abs() < 1e-12));
}

#[test]
fn tail_yaw_rows_stay_bounded_with_the_tail_link_vertical() {
    // Pitch joint 2n−2 at π/2 turns frame 2n's x axis straight down: Y_t is undefined there,
    // and x_x² + x_y² ≈ 4e-33 would scale the yaw row by 1e32 without the floor.
    let g = Geometry::of(&paper_robot());
    let mut psi = vec![0.0; g.joint_count()];
    psi[2 * g.n - 3] = std::f64::consts::FRAC_PI_2;
    let chain = Chain::new(&g, &[0.0, 0.0, 0.3, 0.0, 0.0, 0.0], &psi);
    let x = chain.rotation(2 * g.n).x_axis;
    assert!(x.x.hypot(x.y) < 1e-15, "{x:?}");
    let rows = ModelRows::of(&chain);
    let (j1, j2) = (rows.tail_j1.row(2), rows.tail_j2.row(2));
    let largest = j1
        .iter()
        .chain(j2.iter())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(
        largest.is_finite() && largest <= 1e6,
        "yaw row entry {largest:e}"
    );
    // The gradient of the yaw row (it divides by the square of the denominator).
    let mode: Mode = "LLGLLGGLGLGLGLL".parse().unwrap();
    let ((ra, ca), (rb, cb)) = rows.phase_shape(&mode, ModelPhase::TwoPoint);
    let w_a = MatX::zeros(ra, ca);
    let w_b = MatX::from_fn(rb, cb, |r, _| if r == rb - 1 { 1.0 } else { 0.0 });
    let mut out = vec![0.0; g.model_dof()];
    RowGradient::new(&g).compute(&chain, &mode, ModelPhase::TwoPoint, &w_a, &w_b, &mut out);
    let largest = out.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(
        largest.is_finite() && largest <= 1e14,
        "gradient entry {largest:e}"
    );
    // A planar part of 1e-160: its square underflows, and a floor of that order would give an
    // infinite 1/q_sq².
    use crate::kinematics::rows::{tail_yaw_planar_sq, TAIL_YAW_MIN_PLANAR_SQ};
    for x in [DVec3::Z, DVec3::new(1e-160, 0.0, 1.0)] {
        let q_sq = tail_yaw_planar_sq(x);
        assert_eq!(q_sq, TAIL_YAW_MIN_PLANAR_SQ);
        assert!((1.0 / (q_sq * q_sq)).is_finite());
    }
}

#[test]
fn a_partial_frame_update_matches_a_full_update_bit_for_bit() {
    let (g, p, psi_m) = check_value_posture();
    let mut psi = vec![0.0; g.joint_count()];
    g.expand_model(&psi_m, &mut psi);
    let last = 2 * g.n - 1;
    for joint in [1, 2, 7, 2 * g.n_h + 4, g.joint_count()] {
        let mut partial = Chain::new(&g, &p, &psi);
        let mut moved = psi.clone();
        moved[joint - 1] += 0.3;
        partial.update_frames(&moved, joint, last);
        let full = Chain::new(&g, &p, &moved);
        for frame in 1..=2 * g.n {
            assert_eq!(partial.origin(frame), full.origin(frame), "joint {joint}");
            assert_eq!(
                partial.rotation(frame),
                full.rotation(frame),
                "joint {joint}"
            );
        }
        assert_eq!(partial.tail_tip(), full.tail_tip());
        // From one joint too far on, the moved joint's own frame is stale.
        let mut late = Chain::new(&g, &p, &psi);
        late.update_frames(&moved, joint + 1, last);
        assert_ne!(
            late.rotation(joint + 1),
            full.rotation(joint + 1),
            "joint {joint}"
        );
    }
}
