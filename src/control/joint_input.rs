//! The joint input (Eq. 12–14) and the input constraint (Eq. 22).
//!
//! `u_σ = u_σ,c + u_σ,ker` with `u_σ,c = B_p⁺ A_p (ẇ_d + K_p (w_d − w))` and
//! `u_σ,ker = k_v (I − B_p⁺ B_p) η`; if `‖u_σ‖ > u_lim` the input is zero (Eq. 22). `B_p⁺` is
//! the SVD pseudo-inverse with the rank tolerance of [`crate::kinematics::rank`], from one SVD of
//! each matrix per step ([`Factored`]). Phase 1 controls
//! `w = p_h` (Eq. 3), phase 2 `w = [p_h; p~_t]` (Eq. 7).
//!
//! ## When an SVD does not converge
//! If the SVD of `A_p` or `B_p` has not converged within its sweep budget
//! ([`Factored::converged`]), the step falls back to what the input constraint does: the input is
//! zero, [`StepOutput::limited`] is set (so the selection excludes the candidate, Eq. 22) and
//! [`StepOutput::fault`] names the matrix. The other outputs are computed from the unconverged
//! factorisation and are reported as they are.

use crate::control::evaluation::{Evaluation, Evaluator, Terms};
use crate::control::factor::{Factored, Kernels};
use crate::control::params::ControlParams;
use crate::kinematics::{Chain, Geometry, Mode, ModelPhase, ModelRows};
use crate::math::{wrap_angle, MatX, VecX};

/// What the controller is asked to track at one instant, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// `w_d`: 6 entries (phase 1) or 9 (phase 2).
    pub w: Vec<f64>,
    /// `ẇ_d`, same length.
    pub w_rate: Vec<f64>,
}

impl Target {
    /// Hold still at `w`.
    pub fn hold(w: &[f64]) -> Self {
        Target {
            w: w.to_vec(),
            w_rate: vec![0.0; w.len()],
        }
    }
}

/// The posture the controller works on: estimated head pose and measured model joints `ψ~`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelState {
    pub head_pose: [f64; 6],
    /// `ψ~` (Eq. 2), `n + n_h + 1` entries.
    pub psi: Vec<f64>,
}

/// Which model matrix of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelMatrix {
    /// `A_p` (`A_σ` or `A~_σ`).
    A,
    /// `B_p` (`B_σ` or `B~_σ`).
    B,
}

impl std::fmt::Display for ModelMatrix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ModelMatrix::A => "A_p",
            ModelMatrix::B => "B_p",
        })
    }
}

/// A numerical failure of one control step (see the module docs for the fallback).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum StepFault {
    #[error("the SVD of {matrix} ({rows}x{cols}) did not converge in {sweeps} Jacobi sweeps")]
    SvdNotConverged {
        matrix: ModelMatrix,
        rows: usize,
        cols: usize,
        sweeps: usize,
    },
}

/// Everything one control step computes.
#[derive(Debug, Clone)]
pub struct StepOutput {
    /// `u_σ,c` (Eq. 13).
    pub u_c: VecX,
    /// `u_σ,ker` (Eq. 14).
    pub u_ker: VecX,
    /// `u_σ` after the input constraint (Eq. 22): zero if `limited`.
    pub u: VecX,
    /// `‖u_c + u_ker‖` before the constraint.
    pub u_norm: f64,
    /// The input constraint tripped, or the step failed numerically (`fault`): `u` is zero.
    pub limited: bool,
    /// The step's SVD did not converge; the input is zero (see the module docs).
    pub fault: Option<StepFault>,
    /// `V` and its terms at this posture and mode.
    pub terms: Terms,
    /// `η`.
    pub eta: VecX,
    /// The controlled variable `w` at this posture (6 or 9).
    pub w: Vec<f64>,
    /// The model's prediction of `ẇ` under `u`: `A_p⁺ B_p u` (6 or 9).
    pub w_rate: Vec<f64>,
}

impl StepOutput {
    /// An output of the right sizes for `dof` joints and `w_len` controlled variables, all zero.
    pub fn zeros(dof: usize, w_len: usize) -> Self {
        StepOutput {
            u_c: VecX::zeros(dof),
            u_ker: VecX::zeros(dof),
            u: VecX::zeros(dof),
            u_norm: 0.0,
            limited: false,
            fault: None,
            terms: Terms::default(),
            eta: VecX::zeros(dof),
            w: vec![0.0; w_len],
            w_rate: vec![0.0; w_len],
        }
    }
}

/// Reusable buffers for one control step of one mode. After the first step of each matrix
/// shape, [`JointInput::step_into`] does not allocate.
#[derive(Debug, Clone)]
pub struct JointInput {
    geometry: Geometry,
    chain: Chain,
    rows: ModelRows,
    evaluator: Evaluator,
    psi_full: Vec<f64>,
    /// Buffers per matrix shape (slot `2·rows + phase`), so that switching between modes with
    /// different numbers of grounded wheels does not reallocate.
    shaped: Vec<Shaped>,
    /// The slot of the last build.
    current: usize,
    /// Start each SVD from the previous one's rotation ([`JointInput::set_warm_start`]).
    warm_start: bool,
    /// The SVDs of `A_p` and `B_p` (one each per build).
    fa: Factored,
    fb: Factored,
    /// `ẇ_d + K_p (w_d − w)`, and `A_p⁺ B_p u`.
    reference: VecX,
    w_rate: VecX,
    /// With [`JointInput::share_start`]: the chain and every row at the state the last cold
    /// build started from.
    start: Option<Start>,
}

/// The forward kinematics and every row at one state, which each cold build from that state
/// copies instead of computing: the candidates of a selection all start from one state.
#[derive(Debug, Clone)]
struct Start {
    state: ModelState,
    chain: Chain,
    rows: ModelRows,
}

/// The buffers whose size depends on the rows of `A_p`, `B_p`.
#[derive(Debug, Clone)]
struct Shaped {
    a: MatX,
    b: MatX,
    /// `A_p (ẇ_d + K_p (w_d − w))`.
    a_reference: VecX,
    /// `B_p u`.
    b_u: VecX,
    /// Jacobi's weights of `η` (`control::evaluation`).
    w_a: MatX,
    w_b: MatX,
}

impl Default for Shaped {
    fn default() -> Self {
        Shaped {
            a: MatX::zeros(0, 0),
            b: MatX::zeros(0, 0),
            a_reference: VecX::zeros(0),
            b_u: VecX::zeros(0),
            w_a: MatX::zeros(0, 0),
            w_b: MatX::zeros(0, 0),
        }
    }
}

/// The controlled variable `w` of a phase from a chain: `p_h`, or `[p_h; p~_t]`.
pub fn controlled_variable(chain: &Chain, phase: ModelPhase) -> Vec<f64> {
    let mut w = Vec::with_capacity(9);
    controlled_variable_into(chain, phase, &mut w);
    w
}

/// [`controlled_variable`] into a buffer.
pub fn controlled_variable_into(chain: &Chain, phase: ModelPhase, w: &mut Vec<f64>) {
    w.clear();
    w.extend_from_slice(&chain.head_pose());
    if phase == ModelPhase::TwoPoint {
        w.extend_from_slice(&chain.tail_pose());
    }
}

/// Entry `i` of the tracking error `w_d − w`, the angle entries wrapped to `(−π, π]`.
fn tracking_error_at(i: usize, w_d: f64, w: f64) -> f64 {
    if matches!(i, 3..=5 | 8) {
        wrap_angle(w_d - w)
    } else {
        w_d - w
    }
}

/// Tracking error `w_d − w` with the angle entries wrapped to `(−π, π]`.
pub fn tracking_error(w_d: &[f64], w: &[f64]) -> Vec<f64> {
    w_d.iter()
        .zip(w)
        .enumerate()
        .map(|(i, (d, x))| tracking_error_at(i, *d, *x))
        .collect()
}

/// Resizes a vector buffer if its length is wrong (so steady use does not allocate).
fn fit(v: &mut VecX, len: usize) {
    if v.len() != len {
        *v = VecX::zeros(len);
    }
}

impl JointInput {
    pub fn new(geometry: &Geometry) -> Self {
        JointInput {
            geometry: geometry.clone(),
            chain: Chain::from_model(geometry, &[0.0; 6], &vec![0.0; geometry.model_dof()]),
            rows: ModelRows::new(geometry),
            evaluator: Evaluator::new(geometry),
            psi_full: vec![0.0; geometry.joint_count()],
            shaped: vec![Shaped::default()],
            current: 0,
            warm_start: false,
            fa: Factored::new(),
            fb: Factored::new(),
            reference: VecX::zeros(0),
            w_rate: VecX::zeros(0),
            start: None,
        }
    }

    /// Keeps the chain and every row of the state of each cold build (the warm start off), and
    /// copies them when the next cold build starts from the same state: bit for bit what
    /// computing them gives, at the cost of a copy. Off by default.
    pub fn share_start(&mut self) {
        self.start = Some(Start {
            state: ModelState {
                head_pose: [f64::NAN; 6],
                psi: Vec::new(),
            },
            chain: self.chain.clone(),
            rows: self.rows.clone(),
        });
    }

    /// Builds the model of `mode` at `state`: after this, [`JointInput::matrices`] are `A_p, B_p`,
    /// and their SVDs are computed.
    pub fn build(&mut self, state: &ModelState, mode: &Mode, phase: ModelPhase) {
        self.build_matrices(state, mode, phase);
        let m = &self.shaped[self.current];
        if self.warm_start {
            self.fa.refactor(&m.a);
            self.fb.refactor(&m.b);
        } else {
            self.fa.factor(&m.a);
            self.fb.factor(&m.b);
        }
    }

    /// The chain, the rows and `A_p`, `B_p` of `mode` at `state`, without their SVDs.
    fn build_matrices(&mut self, state: &ModelState, mode: &Mode, phase: ModelPhase) {
        match &mut self.start {
            Some(start) if !self.warm_start => {
                if start.state != *state {
                    start.state.head_pose = state.head_pose;
                    start.state.psi.clear();
                    start.state.psi.extend_from_slice(&state.psi);
                    self.geometry.expand_model(&state.psi, &mut self.psi_full);
                    start.chain.update(&state.head_pose, &self.psi_full);
                    start.rows.compute(&start.chain);
                }
                self.chain.copy_from(&start.chain);
                self.rows.copy_from(&start.rows);
            }
            _ => {
                self.geometry.expand_model(&state.psi, &mut self.psi_full);
                self.chain.update(&state.head_pose, &self.psi_full);
                self.rows.compute_for(&self.chain, mode, phase);
            }
        }
        let rows = self.rows.phase_shape(mode, phase).0 .0;
        self.current = 2 * rows + usize::from(phase == ModelPhase::TwoPoint);
        if self.shaped.len() <= self.current {
            self.shaped.resize_with(self.current + 1, Shaped::default);
        }
        let m = &mut self.shaped[self.current];
        self.rows.phase_matrices(mode, phase, &mut m.a, &mut m.b);
    }

    /// [`JointInput::build`] for [`JointInput::terms`] only: the singular values of `A_p` and
    /// `B_p` without their short-side vectors ([`Factored::factor_values`], the same bits of
    /// `V`). A control step after it builds again; the next warm start is a cold one.
    pub fn build_values(&mut self, state: &ModelState, mode: &Mode, phase: ModelPhase) {
        self.build_matrices(state, mode, phase);
        let m = &self.shaped[self.current];
        self.fa.factor_values(&m.a, self.warm_start);
        self.fb.factor_values(&m.b, self.warm_start);
    }

    /// The kernels of both SVDs ([`Kernels`]; [`Kernels::Reference`] by default).
    pub fn set_kernels(&mut self, kernels: Kernels) {
        self.fa.set_kernels(kernels);
        self.fb.set_kernels(kernels);
    }

    /// Sets the sweep budget of both SVDs ([`Factored::set_max_sweeps`]).
    pub fn set_max_sweeps(&mut self, sweeps: usize) {
        self.fa.set_max_sweeps(sweeps);
        self.fb.set_max_sweeps(sweeps);
    }

    /// The SVD failure of the last [`JointInput::build`], if any (`A_p` checked first).
    pub fn fault(&self) -> Option<StepFault> {
        let (a, b) = self.matrices();
        [(ModelMatrix::A, &self.fa, a), (ModelMatrix::B, &self.fb, b)]
            .into_iter()
            .find(|(_, f, _)| !f.converged())
            .map(|(matrix, f, m)| StepFault::SvdNotConverged {
                matrix,
                rows: m.nrows(),
                cols: m.ncols(),
                sweeps: f.sweeps,
            })
    }

    /// While on, each build starts its SVDs from the previous build's rotations
    /// ([`Factored::refactor`]): for the steps of one prediction, whose postures differ little,
    /// this halves the cost. Results then depend on the previous build at rounding level, so the
    /// prediction switches it off for its first step (every candidate starts cold, whichever
    /// worker evaluates it). Off by default.
    pub fn set_warm_start(&mut self, on: bool) {
        self.warm_start = on;
    }

    /// `A_p` and `B_p` of the last [`JointInput::build`].
    pub fn matrices(&self) -> (&MatX, &MatX) {
        let m = &self.shaped[self.current];
        (&m.a, &m.b)
    }

    /// The chain of the last [`JointInput::build`].
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// `V` and `η` for the model of the last build.
    pub fn evaluate(
        &mut self,
        state: &ModelState,
        mode: &Mode,
        phase: ModelPhase,
        params: &ControlParams,
    ) -> Evaluation {
        let terms = self.terms(state, params);
        let mut eta = VecX::zeros(self.geometry.model_dof());
        self.eta_into(state, mode, phase, params, &mut eta);
        Evaluation { terms, eta }
    }

    /// `η` for the model of the last build, into `eta`.
    fn eta_into(
        &mut self,
        state: &ModelState,
        mode: &Mode,
        phase: ModelPhase,
        params: &ControlParams,
        eta: &mut VecX,
    ) {
        let m = &mut self.shaped[self.current];
        self.evaluator.eta_into(
            &self.chain,
            &state.psi,
            mode,
            phase,
            (&self.fa, &self.fb),
            (&mut m.w_a, &mut m.w_b),
            params,
            eta,
        );
    }

    /// The terms of `V` only (no gradient) for the model of the last build.
    pub fn terms(&mut self, state: &ModelState, params: &ControlParams) -> Terms {
        self.evaluator.terms(&state.psi, &self.fa, &self.fb, params)
    }

    /// One control step, Eq. (12)–(14) and (22) (allocating form of [`JointInput::step_into`]).
    pub fn step(
        &mut self,
        state: &ModelState,
        mode: &Mode,
        phase: ModelPhase,
        target: &Target,
        params: &ControlParams,
    ) -> StepOutput {
        let w_len = if phase == ModelPhase::TwoPoint { 9 } else { 6 };
        let mut out = StepOutput::zeros(self.geometry.model_dof(), w_len);
        self.step_into(state, mode, phase, target, params, &mut out);
        out
    }

    /// One control step, Eq. (12)–(14) and (22), into `out`: builds the model of `mode` at
    /// `state`, then `u_c = B_p⁺ A_p (ẇ_d + K_p (w_d − w))`, `u_ker = k_v (I − B_p⁺B_p) η` and the
    /// input constraint. Does not allocate once the buffers fit the mode's matrices.
    pub fn step_into(
        &mut self,
        state: &ModelState,
        mode: &Mode,
        phase: ModelPhase,
        target: &Target,
        params: &ControlParams,
        out: &mut StepOutput,
    ) {
        self.build(state, mode, phase);
        out.fault = self.fault();
        let dof = self.geometry.model_dof();
        controlled_variable_into(&self.chain, phase, &mut out.w);
        let w_len = out.w.len();
        fit(&mut self.reference, w_len);
        for i in 0..w_len {
            let w_d = target.w.get(i).copied().unwrap_or(out.w[i]);
            let rate = target.w_rate.get(i).copied().unwrap_or(0.0);
            self.reference[i] = rate + params.k_p_at(i) * tracking_error_at(i, w_d, out.w[i]);
        }
        for v in [&mut out.u_c, &mut out.u_ker, &mut out.u, &mut out.eta] {
            fit(v, dof);
        }
        out.terms = self.terms(state, params);
        let m = &mut self.shaped[self.current];
        fit(&mut m.a_reference, m.a.nrows());
        m.a.mul_to(&self.reference, &mut m.a_reference);
        self.fb.pinv_mul(&m.a_reference, &mut out.u_c);
        self.eta_into(state, mode, phase, params, &mut out.eta);
        let m = &mut self.shaped[self.current];
        self.fb.kernel_projection(&out.eta, &mut out.u_ker);
        out.u_ker.scale_mut(params.k_v);
        out.u.copy_from(&out.u_c);
        out.u += &out.u_ker;
        out.u_norm = out.u.norm();
        // A NaN norm (a degenerate model) counts as excessive too, and so does a failed SVD.
        out.limited = out.fault.is_some() || out.u_norm.is_nan() || out.u_norm > params.u_lim;
        if out.limited {
            out.u.fill(0.0);
        }
        fit(&mut m.b_u, m.b.nrows());
        m.b.mul_to(&out.u, &mut m.b_u);
        fit(&mut self.w_rate, w_len);
        self.fa.pinv_mul(&m.b_u, &mut self.w_rate);
        out.w_rate.clear();
        out.w_rate.extend(self.w_rate.iter());
    }
}

/// Integrates a model state over `dt_s` under input `u` through the model's own prediction
/// `ṗ_h = (A_p⁺ B_p u)[0..6]` — the closed loop the paper uses both to predict (Sec. 5.2) and to
/// estimate the head pose (Sec. 6).
pub fn integrate(state: &mut ModelState, output: &StepOutput, dt_s: f64) {
    for (p, u) in state.psi.iter_mut().zip(output.u.iter()) {
        *p += u * dt_s;
    }
    for (p, r) in state.head_pose.iter_mut().zip(&output.w_rate) {
        *p += r * dt_s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tests::check_value_posture;

    #[test]
    fn check_value_input_norm() {
        let (g, p, psi) = check_value_posture();
        let mut ji = JointInput::new(&g);
        let params = ControlParams {
            k_v: 0.0,
            ..Default::default()
        };
        let state = ModelState { head_pose: p, psi };
        let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        let target = Target {
            w: p.to_vec(),
            w_rate: vec![0.02, 0.0, 0.01, 0.0, 0.0, 0.05],
        };
        let out = ji.step(&state, &mode, ModelPhase::HeadPose, &target, &params);
        assert!((out.u_c.norm() - 0.21405).abs() < 1e-5);
        assert!(!out.limited);
        assert_eq!(out.fault, None);
        // The head moving at ṗ_d while the joints move at u keeps the wheel constraints of the
        // mode, measured on the forward kinematics by central differences (not through the
        // rows): no grounded wheel slips sideways, wheel n_h+1 stays on the floor and the first
        // base link stays level.
        let h = 1e-5;
        let moved = |sign: f64| {
            let mut head = p;
            for (x, r) in head.iter_mut().zip(&target.w_rate) {
                *x += sign * h * r;
            }
            let psi: Vec<f64> = (0..state.psi.len())
                .map(|j| state.psi[j] + sign * h * out.u[j])
                .collect();
            Chain::from_model(&g, &head, &psi)
        };
        let (here, ahead, behind) = (moved(0.0), moved(1.0), moved(-1.0));
        let velocity =
            |wheel: usize| (ahead.wheel_center(wheel) - behind.wheel_center(wheel)) * (0.5 / h);
        for wheel in mode.grounded_wheels() {
            let lateral = here.wheel_axle(wheel).dot(velocity(wheel));
            assert!(
                lateral.abs() < 1e-8,
                "wheel {wheel} slips at {lateral:e} m/s"
            );
        }
        assert!(velocity(g.n_h + 1).z.abs() < 1e-8);
        let base = g.base_frame();
        let spin = (ahead.rotation(base) - behind.rotation(base))
            * here.rotation(base).transpose()
            * (0.5 / h);
        // ω× = Ṙ Rᵀ: ω_x = (ω×)[2][1], ω_y = (ω×)[0][2] (glam: column-major, col(c)[r]).
        let (omega_x, omega_y) = (spin.col(1)[2], spin.col(2)[0]);
        assert!(
            omega_x.abs() < 1e-8 && omega_y.abs() < 1e-8,
            "{omega_x:e} {omega_y:e}"
        );
        // And the step's prediction of ẇ is that head rate.
        for (a, b) in out.w_rate.iter().zip(&target.w_rate) {
            assert!((a - b).abs() < 1e-9);
        }
    }

    #[test]
    fn an_svd_that_does_not_converge_stops_the_input() {
        let (g, p, psi) = check_value_posture();
        let mut ji = JointInput::new(&g);
        let params = ControlParams::default();
        let state = ModelState { head_pose: p, psi };
        let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        let target = Target {
            w: p.to_vec(),
            w_rate: vec![0.02, 0.0, 0.01, 0.0, 0.0, 0.05],
        };
        let normal = ji.step(&state, &mode, ModelPhase::HeadPose, &target, &params);
        assert_eq!(normal.fault, None);
        assert!(!normal.limited && normal.u.norm() > 0.1);
        ji.set_max_sweeps(1);
        let out = ji.step(&state, &mode, ModelPhase::HeadPose, &target, &params);
        assert_eq!(
            out.fault,
            Some(StepFault::SvdNotConverged {
                matrix: ModelMatrix::A,
                rows: 11,
                cols: 6,
                sweeps: 1
            })
        );
        assert!(out.limited);
        assert_eq!(out.u.norm(), 0.0);
        // The budget restored, the same step is the normal one again.
        ji.set_max_sweeps(crate::control::factor::MAX_SWEEPS);
        let again = ji.step(&state, &mode, ModelPhase::HeadPose, &target, &params);
        assert_eq!(again.fault, None);
        assert_eq!(again.u, normal.u);
    }

    #[test]
    fn input_limit_zeroes_the_input() {
        let (g, p, psi) = check_value_posture();
        let mut ji = JointInput::new(&g);
        let params = ControlParams {
            k_v: 0.0,
            u_lim: 0.1,
            ..Default::default()
        };
        let state = ModelState { head_pose: p, psi };
        let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        let target = Target {
            w: p.to_vec(),
            w_rate: vec![0.02, 0.0, 0.01, 0.0, 0.0, 0.05],
        };
        let out = ji.step(&state, &mode, ModelPhase::HeadPose, &target, &params);
        assert!(out.limited);
        assert!((out.u_norm - 0.21405).abs() < 1e-5);
        assert_eq!(out.u.norm(), 0.0);
        assert!(out.w_rate.iter().all(|r| r.abs() < 1e-15));
    }

    #[test]
    fn closed_loop_through_the_plant_converges_with_kp() {
        // Eq. (17): with K_p > 0 on a fixed mode, w → w_d. The loop is closed through the
        // simulator's plant, not the model: the joints move at u, the plant moves the head by
        // what its grounded wheels allow (its own rows from the forward kinematics, RK2, then
        // settling on the floor), and the controller sees the plant's head pose. The mode is the
        // plant's grounded set (base pitch joints at 0: every base wheel on the floor).
        use crate::backend::sim::plant::{Plant, PlantParams};
        use crate::backend::sim::servo::ServoBank;
        let (g, p, psi) = check_value_posture();
        let mut full = vec![0.0; g.joint_count()];
        g.expand_model(&psi, &mut full);
        let servos = ServoBank::new(&full, vec![3.0; g.joint_count()], 10.0, 0.0, 0.0, 0);
        let plant_params = PlantParams {
            step_s: 0.01,
            track_width_m: 0.1,
            ground_tolerance_m: 0.002,
            slip_ratio: 0.0,
        };
        let mut plant = Plant::new(&g, p, servos, plant_params);
        let mode = Mode::from_grounded(plant.grounded().to_vec());
        assert_eq!(mode.to_string(), "LLGGGGGGGGGGGGG");
        let params = ControlParams {
            k_p: vec![1.0],
            k_v: 0.0,
            ..Default::default()
        };
        let mut goal = plant.head_pose();
        goal[0] += 0.03;
        goal[2] += 0.02;
        goal[5] += 0.1;
        let target = Target::hold(&goal);
        let mut ji = JointInput::new(&g);
        let substeps = (params.t_s / plant_params.step_s).round() as usize;
        let error = |plant: &Plant| {
            tracking_error(&goal, &plant.head_pose())
                .iter()
                .map(|e| e * e)
                .sum::<f64>()
                .sqrt()
        };
        let first = error(&plant);
        let mut max_slip = 0.0_f64;
        for _ in 0..80 {
            let state = ModelState {
                head_pose: plant.head_pose(),
                psi: g.model_part(plant.servos().actual()),
            };
            let out = ji.step(&state, &mode, ModelPhase::HeadPose, &target, &params);
            assert!(!out.limited);
            let mut rate = vec![0.0; g.joint_count()];
            g.expand_model(out.u.as_slice(), &mut rate);
            for _ in 0..substeps {
                for (j, r) in rate.iter().enumerate() {
                    let q = plant.servos().actual()[j];
                    plant.servos_mut().set_goal(j, q + r * plant_params.step_s);
                }
                plant.step();
                max_slip = max_slip.max(plant.slip_m_s());
            }
            assert_eq!(plant.grounded(), mode.grounded());
        }
        let err = error(&plant);
        assert!(err < 1e-3 * first, "error {first} → {err}");
        // The input is held over t_s while the wheels' rows change with the posture: the
        // grounded wheels slip a little (below 1 mm/s here), not at the speed of the motion.
        assert!(max_slip < 2e-3, "lateral slip up to {max_slip} m/s");
    }

    #[test]
    fn kernel_step_does_not_decrease_v() {
        // Eq. (16): with u_c = 0, a small step along u_ker does not decrease V.
        let (g, p, mut psi) = check_value_posture();
        psi[1] = -1.5; // pitch joint 2 beyond its threshold: V1 < 0 and its gradient acts
        let params = ControlParams::default();
        for (mode, phase, w_len) in [
            ("LLGGGLGGLLGGLLG", ModelPhase::HeadPose, 6),
            ("LLGLLGGLGLGLGLL", ModelPhase::TwoPoint, 9),
        ] {
            let mode: Mode = mode.parse().unwrap();
            let mut ji = JointInput::new(&g);
            let state = ModelState {
                head_pose: p,
                psi: psi.clone(),
            };
            ji.build(&state, &mode, phase);
            let w = controlled_variable(ji.chain(), phase);
            assert_eq!(w.len(), w_len);
            let out = ji.step(&state, &mode, phase, &Target::hold(&w), &params);
            assert!(out.u_c.norm() < 1e-12);
            assert!(out.u_ker.norm() > 1e-6);
            let v0 = out.terms.v;
            let dt = 1e-4;
            let mut moved = state.clone();
            integrate(&mut moved, &out, dt);
            ji.build(&moved, &mode, phase);
            let v1 = ji.terms(&moved, &params).v;
            assert!(v1 >= v0, "{mode}: V went from {v0} to {v1}");
        }
    }

    #[test]
    fn joint_limit_avoidance_raises_v1() {
        let (g, p, mut psi) = check_value_posture();
        psi[0] = 1.35; // yaw joint 1 beyond 10π/27
        let params = ControlParams::default();
        let mode: Mode = "LLGGGLGGLLGGLLG".parse().unwrap();
        let mut ji = JointInput::new(&g);
        let mut state = ModelState { head_pose: p, psi };
        ji.build(&state, &mode, ModelPhase::HeadPose);
        let hold = Target::hold(&controlled_variable(ji.chain(), ModelPhase::HeadPose));
        let first = ji
            .step(&state, &mode, ModelPhase::HeadPose, &hold, &params)
            .terms
            .v1;
        assert!(first < 0.0);
        let mut last = first;
        for _ in 0..40 {
            let out = ji.step(&state, &mode, ModelPhase::HeadPose, &hold, &params);
            assert!(out.terms.v1 >= last - 1e-12, "V1 decreased");
            last = out.terms.v1;
            integrate(&mut state, &out, params.t_s);
        }
        assert!(last > 0.5 * first, "V1 went from {first} to {last}");
    }
}
