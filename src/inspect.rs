//! `serpens model`: look inside one configuration — the matrices of a mode, their ranks and
//! singular values, `V2`, `V3`, the poses and wheels, and optionally the joint input for a
//! commanded rate.

use std::path::Path;

use serde::Serialize;
use thiserror::Error;

use crate::control::joint_input::{JointInput, ModelState, Target};
use crate::control::ControlParams;
use crate::kinematics::rank::{
    gram_det_columns, gram_det_rows, Conditioning, RankError, Singularity,
};
use crate::kinematics::{head_pose_for_base, Chain, Geometry, Mode, ModelPhase, ModelRows};
use crate::math::MatX;
use crate::robot::{Robot, RobotError};

/// Where the robot is placed.
#[derive(Debug, Clone, PartialEq)]
pub enum Placement {
    /// `p_h = [x, y, z, R, P, Y]`.
    Head([f64; 6]),
    /// `x, y, yaw` of the first base link (wheel `n_h+1` on the ground).
    Base([f64; 3]),
}

/// A request for [`inspect`].
#[derive(Debug, Clone)]
pub struct Request {
    pub placement: Placement,
    /// `ψ~`, `n + n_h + 1` entries.
    pub psi: Vec<f64>,
    pub mode: String,
    pub phase: u32,
    /// `ẇ_d`: 6 entries (phase 1) or 9 (phase 2).
    pub pdot: Option<Vec<f64>>,
    pub params: ControlParams,
}

/// Bad input to `serpens model`.
#[derive(Debug, Error)]
pub enum InspectError {
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error("{0}")]
    BadArgument(String),
    #[error("the model matrices at this configuration: {0}")]
    Model(#[from] RankError),
}

/// One wheel in the report.
#[derive(Debug, Clone, Serialize)]
pub struct WheelReport {
    pub center: [f64; 3],
    pub axle: [f64; 3],
    pub grounded: bool,
}

/// The joint input for a commanded rate.
#[derive(Debug, Clone, Serialize)]
pub struct InputReport {
    pub u_c: Vec<f64>,
    pub u_ker: Vec<f64>,
    pub u: Vec<f64>,
    pub u_norm: f64,
    pub limited: bool,
    pub v1: f64,
    pub v: f64,
    pub eta: Vec<f64>,
}

/// Everything `serpens model` prints. The JSON keys are a contract for scripts and tests.
#[derive(Debug, Clone, Serialize)]
pub struct ModelReport {
    pub phase: u32,
    pub mode: String,
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    #[serde(rename = "B")]
    pub b: Vec<Vec<f64>>,
    pub rank_a: usize,
    pub rank_b: usize,
    pub singular_values_a: Vec<f64>,
    pub singular_values_b: Vec<f64>,
    /// `"I"`, `"II"` or null.
    pub near_singularity: Option<Singularity>,
    pub v2: f64,
    pub v3: f64,
    pub head_pose: [f64; 6],
    pub tail_pose: [f64; 3],
    pub wheels: Vec<WheelReport>,
    #[serde(flatten)]
    pub input: Option<InputReport>,
}

fn rows_of(m: &MatX) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

/// Builds the report; every input error is an [`InspectError`], never a panic.
pub fn inspect(robot: &Robot, req: &Request) -> Result<ModelReport, InspectError> {
    let g = Geometry::of(robot);
    let bad = |m: String| Err(InspectError::BadArgument(m));
    if req.psi.len() != g.model_dof() {
        return bad(format!(
            "--psi needs n + n_h + 1 = {} entries for robot {} (got {})",
            g.model_dof(),
            robot.name,
            req.psi.len()
        ));
    }
    if req.psi.iter().any(|p| !p.is_finite()) {
        return bad("--psi entries must be finite numbers".into());
    }
    let Some(phase) = ModelPhase::from_number(req.phase) else {
        return bad(format!("--phase must be 1 or 2 (got {})", req.phase));
    };
    let mode = Mode::parse_for(&req.mode, robot.n)
        .map_err(|e| InspectError::BadArgument(e.to_string()))?;
    mode.check(phase, robot.n_h, robot.n_c)
        .map_err(|e| InspectError::BadArgument(e.to_string()))?;
    let mut psi_full = vec![0.0; g.joint_count()];
    g.expand_model(&req.psi, &mut psi_full);
    let head_pose = match &req.placement {
        Placement::Head(p) => *p,
        Placement::Base([x, y, yaw]) => head_pose_for_base(&g, *x, *y, *yaw, &psi_full),
    };
    if head_pose.iter().any(|v| !v.is_finite()) {
        return bad("the pose must be finite numbers".into());
    }
    let chain = Chain::new(&g, &head_pose, &psi_full);
    let (a, b) = ModelRows::of(&chain).matrices(&mode, phase);
    let cond = Conditioning::of(&a, &b)?;
    let wheels = (1..=g.n)
        .map(|i| WheelReport {
            center: chain.wheel_center(i).to_array(),
            axle: chain.wheel_axle(i).to_array(),
            grounded: mode.is_grounded(i),
        })
        .collect();
    let input = match &req.pdot {
        None => None,
        Some(pdot) => {
            let want = if phase == ModelPhase::HeadPose { 6 } else { 9 };
            if pdot.len() != want {
                return bad(format!(
                    "--pdot needs {want} entries in phase {} (got {})",
                    req.phase,
                    pdot.len()
                ));
            }
            req.params
                .validate()
                .map_err(|e| InspectError::BadArgument(e.to_string()))?;
            let state = ModelState {
                head_pose,
                psi: req.psi.clone(),
            };
            let mut ji = JointInput::new(&g);
            ji.build(&state, &mode, phase);
            let w = crate::control::joint_input::controlled_variable(ji.chain(), phase);
            let out = ji.step(
                &state,
                &mode,
                phase,
                &Target {
                    w,
                    w_rate: pdot.clone(),
                },
                &req.params,
            );
            Some(InputReport {
                u_c: out.u_c.iter().copied().collect(),
                u_ker: out.u_ker.iter().copied().collect(),
                u: out.u.iter().copied().collect(),
                u_norm: out.u_norm,
                limited: out.limited,
                v1: out.terms.v1,
                v: out.terms.v,
                eta: out.eta.iter().copied().collect(),
            })
        }
    };
    Ok(ModelReport {
        phase: req.phase,
        mode: mode.to_string(),
        rank_a: cond.rank_a,
        rank_b: cond.rank_b,
        singular_values_a: cond.singular_values_a,
        singular_values_b: cond.singular_values_b,
        near_singularity: cond.near,
        v2: gram_det_columns(&a)?,
        v3: gram_det_rows(&b)?,
        a: rows_of(&a),
        b: rows_of(&b),
        head_pose,
        tail_pose: chain.tail_pose(),
        wheels,
        input,
    })
}

/// Loads parameters from a YAML file (`--params FILE`).
pub fn load_params(path: &Path) -> Result<ControlParams, InspectError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InspectError::BadArgument(format!("{}: cannot read: {e}", path.display())))?;
    let params: ControlParams = serde_yaml::from_str(&text).map_err(|e| {
        let (l, c, message) = crate::robot::yaml_error_parts(&e);
        InspectError::BadArgument(format!("{}:{l}:{c}: {message}", path.display()))
    })?;
    params
        .validate()
        .map_err(|e| InspectError::BadArgument(format!("{}: {e}", path.display())))?;
    Ok(params)
}

impl ModelReport {
    /// The human-readable form.
    pub fn render(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let fmt_row = |r: &[f64]| {
            r.iter()
                .map(|v| format!("{v:>9.4}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let (an, bn) = if self.phase == 1 {
            ("A_σ", "B_σ")
        } else {
            ("A~_σ", "B~_σ")
        };
        let _ = writeln!(s, "phase {}  mode {}", self.phase, self.mode);
        let _ = writeln!(s, "head pose  [{}]", fmt_row(&self.head_pose));
        let _ = writeln!(s, "tail pose  [{}]", fmt_row(&self.tail_pose));
        let _ = writeln!(
            s,
            "{an} ({}×{}), rank {}:",
            self.a.len(),
            self.a.first().map_or(0, Vec::len),
            self.rank_a
        );
        for r in &self.a {
            let _ = writeln!(s, "  {}", fmt_row(r));
        }
        let _ = writeln!(
            s,
            "{bn} ({}×{}), rank {}:",
            self.b.len(),
            self.b.first().map_or(0, Vec::len),
            self.rank_b
        );
        for r in &self.b {
            let _ = writeln!(s, "  {}", fmt_row(r));
        }
        let sv = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.4e}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let _ = writeln!(
            s,
            "singular values of {an}: {}",
            sv(&self.singular_values_a)
        );
        let _ = writeln!(
            s,
            "singular values of {bn}: {}",
            sv(&self.singular_values_b)
        );
        let near = match self.near_singularity {
            None => "no".to_string(),
            Some(Singularity::I) => "yes: I (A loses column rank)".to_string(),
            Some(Singularity::II) => "yes: II (B loses row rank)".to_string(),
        };
        let _ = writeln!(s, "near a singular configuration: {near}");
        let _ = writeln!(
            s,
            "V2 = det(AᵀA) = {:.6e}   V3 = det(BBᵀ) = {:.6e}",
            self.v2, self.v3
        );
        let _ = writeln!(s, "wheels (centre | axle | state):");
        for (i, w) in self.wheels.iter().enumerate() {
            let _ = writeln!(
                s,
                "  {:>2}  [{}] [{}] {}",
                i + 1,
                fmt_row(&w.center),
                fmt_row(&w.axle),
                if w.grounded { "G" } else { "L" }
            );
        }
        if let Some(inp) = &self.input {
            let _ = writeln!(s, "u_c   [{}]", fmt_row(&inp.u_c));
            let _ = writeln!(s, "u_ker [{}]", fmt_row(&inp.u_ker));
            let _ = writeln!(
                s,
                "u     [{}]  |u_c+u_ker| = {:.6}{}",
                fmt_row(&inp.u),
                inp.u_norm,
                if inp.limited {
                    "  (input limit tripped: u = 0)"
                } else {
                    ""
                }
            );
            let _ = writeln!(s, "V1 = {:.6e}   V = {:.6e}", inp.v1, inp.v);
            let _ = writeln!(s, "eta   [{}]", fmt_row(&inp.eta));
        }
        s
    }
}
