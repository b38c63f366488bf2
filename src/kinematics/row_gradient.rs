//! Weighted derivatives of the model matrices: `s_j = Σ W_A ∘ ∂A_p/∂ψ~_j + Σ W_B ∘ ∂B_p/∂ψ~_j`.
//!
//! Jacobi's formula turns `∂V2/∂ψ~_j` and `∂V3/∂ψ~_j` (Eq. 25, 26) into exactly this contraction,
//! with `W_A = 2 A·adj(AᵀA)` and `W_B = 2 adj(BBᵀ)·B` (see `control::evaluation`). Forming every
//! `∂A/∂ψ~_j` would cost one forward kinematics per joint and direction; the contraction does not
//! need them, because every row is linear in the Jacobian columns of [`Chain::point_jacobian`]
//! and [`Chain::angular_jacobian`], and joint `j` moves the chain distal to it rigidly:
//!
//! - a vector attached to a frame beyond joint `j` turns as `∂v/∂ψ_j = a_j × v`, a point as
//!   `∂p/∂ψ_j = a_j × (p − o_j)` (`a_j`, `o_j`: axis and position of joint `j`);
//! - a joint column `c_k = a_k × (p − o_k)` with `k > j` turns with the point, so the row entry
//!   `d·c_k` does not change when the row direction `d` is attached to the same frame (a lateral
//!   row's axle: a scalar triple product of three vectors turned together), and changes by
//!   `d·(a_j × c_k)` when `d` is a world axis (the vertical row, the tail position rows);
//! - columns with `k ≤ j` keep `a_k`, `o_k`: only `p` and an attached `d` move.
//!
//! With running sums over the joints, every row costs `O(2n)`, so the whole contraction costs
//! about as much as one forward kinematics instead of `2(n + n_h + 1)` of them. The tests compare
//! it with central differences of the matrices.

use crate::kinematics::chain::Chain;
use crate::kinematics::mode::{Mode, ModelPhase};
use crate::kinematics::rows::tail_yaw_planar_sq;
use crate::math::{DVec3, MatX};

/// The direction a row projects a Jacobian column on.
#[derive(Clone, Copy)]
enum Direction {
    /// Attached to the row's frame (a wheel axle): it turns with the point.
    Attached(DVec3),
    /// A world axis.
    World(DVec3),
}

/// What one row of `A_p`, `B_p` is, geometrically.
#[derive(Clone, Copy)]
enum RowKind {
    /// `d · v(p)`, the velocity of point `p` on frame `frame`.
    Point {
        frame: usize,
        p: DVec3,
        d: Direction,
    },
    /// `d · ω` of frame `frame`, `d` a world axis.
    Angular { frame: usize, d: DVec3 },
    /// `Ẏ_t`, the yaw rate of frame `2n` (the last row of Eq. 4).
    TailYaw,
}

/// Scratch buffers for [`RowGradient::compute`]; allocated once per geometry. Everything is
/// indexed by the entries of `ψ~` (the model joints, increasing): the base pitch joints have
/// weight 0 in every row and no entry in the output, so the sums skip them.
#[derive(Debug, Clone)]
pub struct RowGradient {
    /// The joint number (1-based) of every entry of `ψ~`.
    model_joints: Vec<usize>,
    /// Axis and position of every model joint at the chain of the current call.
    axes: Vec<DVec3>,
    origins: Vec<DVec3>,
    /// Weight of every model joint's column in the current row.
    weight: Vec<f64>,
    /// `∂(weighted row sum)/∂ψ~_j`, accumulated over rows.
    sum: Vec<f64>,
}

impl RowGradient {
    pub fn new(geometry: &crate::kinematics::Geometry) -> Self {
        let dof = geometry.model_dof();
        RowGradient {
            model_joints: geometry.model_joints(),
            axes: vec![DVec3::ZERO; dof],
            origins: vec![DVec3::ZERO; dof],
            weight: vec![0.0; dof],
            sum: vec![0.0; dof],
        }
    }

    /// Writes `s_j` for every entry `j` of `ψ~` into `out`, for the matrices of `mode` and
    /// `phase` at `chain` (row order of [`crate::kinematics::ModelRows::phase_matrices`]).
    /// `w_a` and `w_b` have the shapes of `A_p` and `B_p`. Does not allocate.
    pub fn compute(
        &mut self,
        chain: &Chain,
        mode: &Mode,
        phase: ModelPhase,
        w_a: &MatX,
        w_b: &MatX,
        out: &mut [f64],
    ) {
        let g = chain.geometry();
        for (m, &k) in self.model_joints.iter().enumerate() {
            self.axes[m] = chain.joint_axis(k);
            self.origins[m] = chain.joint_position(k);
        }
        self.sum.iter_mut().for_each(|s| *s = 0.0);
        let mut row = 0;
        for wheel in mode.grounded_wheels() {
            let kind = RowKind::Point {
                frame: g.wheel_frame(wheel),
                p: chain.wheel_center(wheel),
                d: Direction::Attached(chain.wheel_axle(wheel)),
            };
            self.add_row(chain, kind, w_a, w_b, row);
            row += 1;
        }
        let base_wheel = g.n_h + 1;
        let planar = [
            RowKind::Point {
                frame: g.wheel_frame(base_wheel),
                p: chain.wheel_center(base_wheel),
                d: Direction::World(DVec3::Z),
            },
            RowKind::Angular {
                frame: g.base_frame(),
                d: DVec3::X,
            },
            RowKind::Angular {
                frame: g.base_frame(),
                d: DVec3::Y,
            },
        ];
        for kind in planar {
            self.add_row(chain, kind, w_a, w_b, row);
            row += 1;
        }
        if phase == ModelPhase::TwoPoint {
            let tail = chain.tail_tip();
            let tail_rows = [
                RowKind::Point {
                    frame: 2 * g.n,
                    p: tail,
                    d: Direction::World(DVec3::X),
                },
                RowKind::Point {
                    frame: 2 * g.n,
                    p: tail,
                    d: Direction::World(DVec3::Y),
                },
                RowKind::TailYaw,
            ];
            for kind in tail_rows {
                self.add_row(chain, kind, w_a, w_b, row);
                row += 1;
            }
        }
        out.copy_from_slice(&self.sum);
    }

    /// How many model joints move a point of frame `frame` (those numbered below it).
    fn moving(&self, frame: usize) -> usize {
        self.model_joints.partition_point(|&k| k < frame)
    }

    /// Adds the derivative of `Σ_c w_a[row, c]·A[row, c] + Σ_j w_b[row, j]·B[row, j]` to
    /// `self.sum`. `A` entries are `−f(head column)` (constraint rows and `−J~_t1` alike), `B`
    /// entries `f(joint column)`; the identity block of `A~` is constant.
    fn add_row(&mut self, chain: &Chain, kind: RowKind, w_a: &MatX, w_b: &MatX, row: usize) {
        for (m, w) in self.weight.iter_mut().enumerate() {
            *w = w_b[(row, m)];
        }
        // Head weights: linear (world x, y, z) and the Euler-rate axes combined.
        let head_linear = -DVec3::new(w_a[(row, 0)], w_a[(row, 1)], w_a[(row, 2)]);
        let rate_axes = chain.euler_rate_axes();
        let head_angular = -(w_a[(row, 3)] * rate_axes[0]
            + w_a[(row, 4)] * rate_axes[1]
            + w_a[(row, 5)] * rate_axes[2]);
        let head_tip = chain.head_tip();
        let frame = match kind {
            RowKind::Point { frame, .. } | RowKind::Angular { frame, .. } => frame,
            RowKind::TailYaw => 2 * chain.geometry().n,
        };
        let moving = self.moving(frame);
        let joints = self.axes[..moving]
            .iter()
            .zip(&self.origins[..moving])
            .zip(&self.weight[..moving])
            .zip(&mut self.sum[..moving]);
        match kind {
            RowKind::Point { p, d, .. } => {
                let (d_vec, attached) = match d {
                    Direction::Attached(v) => (v, true),
                    Direction::World(v) => (v, false),
                };
                // Σ_{k<frame} g_k c_k, then minus the prefix: the columns beyond j, which a
                // world direction sees turn.
                let mut beyond = DVec3::ZERO;
                if !attached {
                    for ((a, o), w) in self.axes[..moving]
                        .iter()
                        .zip(&self.origins[..moving])
                        .zip(&self.weight[..moving])
                    {
                        beyond += *w * a.cross(p - *o);
                    }
                }
                // spin = ω_h + Σ_{k≤j} g_k a_k turns p and d alike; shift = v_h + ω_h × (p − p_h)
                // + Σ_{k≤j} g_k c_k is what an attached direction's turn a_j × d meets (a world
                // direction does not turn).
                let mut spin = head_angular;
                let mut shift = if attached {
                    head_linear + head_angular.cross(p - head_tip)
                } else {
                    DVec3::ZERO
                };
                for (((a_j, o_j), weight), out) in joints {
                    let c = a_j.cross(p - *o_j);
                    spin += *weight * *a_j;
                    let mut s = d_vec.dot(spin.cross(c));
                    if attached {
                        shift += *weight * c;
                        s += a_j.cross(d_vec).dot(shift);
                    } else {
                        beyond -= *weight * c;
                        s += d_vec.dot(a_j.cross(beyond));
                    }
                    *out += s;
                }
            }
            RowKind::Angular { d, .. } => {
                // Σ_{k<frame} g_k a_k, then minus the prefix.
                let mut beyond = DVec3::ZERO;
                for (a, w) in self.axes[..moving].iter().zip(&self.weight[..moving]) {
                    beyond += *w * *a;
                }
                for (((a_j, _), weight), out) in joints {
                    beyond -= *weight * *a_j;
                    *out += d.dot(a_j.cross(beyond));
                }
            }
            RowKind::TailYaw => {
                // Ẏ_t = c(x)·ω with c(x) = e_z − x_z (x_x, x_y, 0)/(x_x² + x_y²), x the x axis of
                // frame 2n (the form of `ModelRows::compute` expanded).
                let x = chain.rotation(frame).x_axis;
                let q = DVec3::new(x.x, x.y, 0.0);
                let q_sq = tail_yaw_planar_sq(x);
                let c = DVec3::Z - x.z / q_sq * q;
                let mut omega = head_angular;
                for (a, w) in self.axes[..moving].iter().zip(&self.weight[..moving]) {
                    omega += *w * *a;
                }
                let mut beyond = omega - head_angular;
                for (((a_j, _), weight), out) in joints {
                    beyond -= *weight * *a_j;
                    let dx = a_j.cross(x);
                    let dq = DVec3::new(dx.x, dx.y, 0.0);
                    let dc = -(dx.z / q_sq) * q - (x.z / q_sq) * dq
                        + (2.0 * x.z * q.dot(dq) / (q_sq * q_sq)) * q;
                    *out += dc.dot(omega) + c.dot(a_j.cross(beyond));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tests::check_value_posture;
    use crate::kinematics::ModelRows;

    /// Random-looking but fixed weights of a given shape.
    fn weights(rows: usize, cols: usize, seed: f64) -> MatX {
        MatX::from_fn(rows, cols, |r, c| {
            (seed + 1.3 * r as f64 + 0.7 * c as f64 * (r as f64 + 0.5)).sin()
        })
    }

    #[test]
    fn matches_central_differences_of_the_matrices() {
        let (g, p, mut psi) = check_value_posture();
        psi[0] = 0.9;
        psi[3] = -0.6;
        for (mode, phase) in [
            ("LLGGGLGGLLGGLLG", ModelPhase::HeadPose),
            ("GGGGGGGGGGGGGGG", ModelPhase::HeadPose),
            ("LLGLLGGLGLGLGLL", ModelPhase::TwoPoint),
            ("LLGGLGLGLGLGLGG", ModelPhase::TwoPoint),
        ] {
            let mode: Mode = mode.parse().unwrap();
            let chain = Chain::from_model(&g, &p, &psi);
            let (a, b) = ModelRows::of(&chain).matrices(&mode, phase);
            let w_a = weights(a.nrows(), a.ncols(), 0.3);
            let w_b = weights(b.nrows(), b.ncols(), 1.1);
            let mut analytic = vec![0.0; psi.len()];
            RowGradient::new(&g).compute(&chain, &mode, phase, &w_a, &w_b, &mut analytic);
            let h = 1e-6;
            for j in 0..psi.len() {
                let at = |delta: f64| {
                    let mut q = psi.clone();
                    q[j] += delta;
                    let (a, b) =
                        ModelRows::of(&Chain::from_model(&g, &p, &q)).matrices(&mode, phase);
                    w_a.component_mul(&a).sum() + w_b.component_mul(&b).sum()
                };
                let fd = (at(h) - at(-h)) / (2.0 * h);
                assert!(
                    (analytic[j] - fd).abs() < 1e-7 * (1.0 + fd.abs()),
                    "{mode} {phase:?} ψ~[{j}]: analytic {} vs central difference {fd}",
                    analytic[j]
                );
            }
        }
    }
}
