//! The telemetry schema (version 1), documented in `docs/telemetry.md`.
//!
//! A telemetry file is JSON lines: one [`Header`] line, one [`TickRecord`] line per control cycle,
//! then (if the run ended normally or by an abort) one [`SummaryRecord`] line. Every line carries
//! a `"type"` tag. Readers must ignore fields they do not know; writers only add fields.

use serde::{Deserialize, Serialize};

/// Version of the schema written by this build.
pub const SCHEMA_VERSION: u32 = 1;

/// The robot's geometry, enough to redraw it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotInfo {
    pub name: String,
    pub n: usize,
    pub n_h: usize,
    pub link_length_m: f64,
    pub wheel_radius_m: f64,
    pub body_radius_m: f64,
    /// Limit of each joint k at index k−1 (rad).
    pub joint_limits_rad: Vec<f64>,
    /// Dead-zone threshold of each joint in `V1` (rad).
    pub joint_thresholds_rad: Vec<f64>,
}

/// A line segment of the world in top view (walls, jambs), with a height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentInfo {
    pub kind: String,
    pub a: [f64; 2],
    pub b: [f64; 2],
    pub height_m: f64,
}

/// The door, enough to redraw it at any angle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DoorInfo {
    /// Hinge position in the world (m).
    pub hinge: [f64; 2],
    /// Direction of the closed leaf from the hinge (unit, world).
    pub closed_direction: [f64; 2],
    /// Sign of the opening rotation about z (+1: counter-clockwise seen from above).
    pub opening_sign: f64,
    pub width_m: f64,
    pub height_m: f64,
    pub knob_height_m: f64,
    /// The rest of the door description the run used (the door library's `door()`); absent in
    /// telemetry written before they were recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub described: Option<DoorDescribed>,
}

/// The door description a run used, beyond what drawing the door needs (m, N).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DoorDescribed {
    /// `left` or `right`: the hinge's side seen from outside (`right`: the paper door's mirror).
    pub hinge_side: String,
    pub thickness_m: f64,
    /// Knob centre from the hinge, along the closed leaf.
    pub knob_from_hinge_m: f64,
    /// Knob centre off the leaf's outside face.
    pub knob_standoff_m: f64,
    /// Closing force at the knob of the closed door.
    pub closing_force_n: f64,
}

/// The world, for drawing.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WorldInfo {
    pub segments: Vec<SegmentInfo>,
    pub door: Option<DoorInfo>,
    /// The world's placement error `[dx (m), dy (m), yaw (rad)]` (the simulator's truth only),
    /// when it is not zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placement_error: Option<[f64; 3]>,
}

/// First line of a telemetry file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub schema_version: u32,
    pub mission: String,
    pub backend: String,
    pub robot: RobotInfo,
    pub world: WorldInfo,
    pub t_s: f64,
    pub w_v: [f64; 3],
    /// Phase names in mission order.
    pub phases: Vec<String>,
    /// The backend reports forces (`truth.forces` on every tick; the MCAP topic `/forces`).
    /// Written only when true, so a run without forces has no such key.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub forces: bool,
}

/// Poses of the head and tail.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Poses {
    /// `[x, y, z, R, P, Y]`.
    pub head: [f64; 6],
    /// `[x_t, y_t, Y_t]`.
    pub tail: [f64; 3],
}

/// What the controller was asked for this tick.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TargetRecord {
    pub head: Option<[f64; 6]>,
    pub tail: Option<[f64; 3]>,
    /// `s_h` of shape fitting (m).
    pub s_h_m: Option<f64>,
}

/// One candidate's score in a mode selection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoreRecord {
    pub mode: String,
    pub j: f64,
    pub excluded: bool,
    pub admissible_steps: usize,
}

/// A mode selection that ran this tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionRecord {
    pub chosen: String,
    pub scores: Vec<ScoreRecord>,
}

/// Ground truth of a simulated run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TruthRecord {
    pub poses: Poses,
    /// Positions of the head tip, every joint and the tail tip (2n+1 points, m).
    pub body: Vec<[f64; 3]>,
    /// True joint angles 1..2n−1 (rad), as the plant has them: the measured ones differ on the
    /// tilted first base link (the lift mapping) and by the servos' quantisation.
    #[serde(default)]
    pub joints_rad: Vec<f64>,
    pub grounded: Vec<bool>,
    pub door_angle_rad: Option<f64>,
    pub passed: bool,
    pub collisions: usize,
    pub slip_m_s: f64,
    /// The door leaf rests on the body (intended contact).
    #[serde(default)]
    pub door_contact: bool,
    /// The hook holds the knob.
    #[serde(default)]
    pub hook_engaged: bool,
    /// Collisions that began during the last control cycle.
    #[serde(default)]
    pub collision_onsets: Vec<CollisionNote>,
    /// Forces, from a rigid-body backend (`--backend physics`); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forces: Option<ForceRecord>,
}

/// Forces of a rigid-body backend at the end of the control cycle.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ForceRecord {
    /// Pull of the hook on the knob (N).
    pub hook_pull_n: f64,
    /// Contact force of the door leaf on the body (N).
    pub door_push_n: f64,
    /// Floor's normal force on every wheel pair (N), head to tail.
    pub wheel_normal_n: Vec<f64>,
    /// Side slip of every wheel pair (m/s), head to tail.
    pub wheel_slip_m_s: Vec<f64>,
    /// Servo torque of every joint (N·m), joint k at index k−1.
    pub joint_torque_n_m: Vec<f64>,
}

/// One collision onset: when, which link, with what, how deep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionNote {
    pub time_s: f64,
    /// Link number (1 = head link … 2n = tail link).
    pub link: usize,
    /// `wall <name>` or `link <k>` (self-collision).
    pub with: String,
    pub depth_m: f64,
}

/// One control cycle.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TickRecord {
    pub t: f64,
    pub phase: String,
    pub phase_t: f64,
    pub controller: String,
    /// The wheel mode commanded this tick (`G`/`L`, head to tail).
    pub mode: String,
    pub target: TargetRecord,
    pub estimate: Poses,
    /// Estimated body points (head tip, joints, tail tip).
    pub estimate_body: Vec<[f64; 3]>,
    pub joints_commanded: Vec<f64>,
    pub joints_measured: Vec<f64>,
    /// The servo goals the backend sent this tick (rad): the commanded joints after the lift
    /// mapping and the per-cycle step bound (`backend::step_limit`); empty where the backend
    /// does not tell.
    #[serde(default)]
    pub servo_goals_rad: Vec<f64>,
    pub u_c: Vec<f64>,
    pub u_ker: Vec<f64>,
    pub u: Vec<f64>,
    pub u_norm: f64,
    pub limited: bool,
    /// `[V1, V2, V3]`, unweighted.
    pub v: [f64; 3],
    /// `[w1 V1, w2 V2, w3 V3]`.
    pub v_weighted: [f64; 3],
    pub selection: Option<SelectionRecord>,
    /// On the wall clock: the cycle's compute time, from its start to its command (ms). Absent
    /// on simulated time, which has no deadlines.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compute_ms: Option<f64>,
    /// On the wall clock: the cycle's command went out after its due time (`(k+1)·t_s` after
    /// the start for cycle `k`). Absent when false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub missed_deadline: bool,
    /// `engaged`, `free` or `unknown`.
    pub hook: String,
    pub truth: Option<TruthRecord>,
    /// Things that happened this tick (phase changes, script messages, faults).
    pub events: Vec<String>,
}

/// One phase in the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseSummary {
    pub name: String,
    pub start_s: f64,
    pub end_s: f64,
    /// How the phase was left: the transition taken, `abort: …`, or `running`.
    pub exit: String,
}

/// The end of a run; the JSON of `serpens run --summary-json` (keys are a contract).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `passed`, `failed` or `aborted`.
    pub outcome: String,
    pub reason: String,
    pub duration_s: f64,
    pub phases: Vec<PhaseSummary>,
    pub collisions: usize,
    /// Largest `|ψ_k| / limit_k` over the run.
    pub max_joint_ratio: f64,
    /// Smallest `V₂`, `V₃` of a model-based phase (`head_pose`, `two_point`); 0 when none ran
    /// (then `v_evaluated` is false).
    pub min_v2: f64,
    pub min_v3: f64,
    /// Did a model-based phase run, so that `min_v2`/`min_v3` were measured? (Files written
    /// before this key read as true.)
    #[serde(default = "evaluated_by_default")]
    pub v_evaluated: bool,
    /// What explains the run, one sentence each: first, in simulation, what the truth shows
    /// that the robot could not sense (e.g. the true ground contact differed from the commanded
    /// mode); then, for a run that did not pass, what the run measured (when the input limit
    /// first acted, where V2 and V3 were smallest, a joint at its limit). Absent when empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub diagnosis: Vec<String>,
    pub mode_switches: usize,
    pub door_max_angle_rad: Option<f64>,
    pub limit_trips: usize,
    /// Largest distance between estimated and true head position (m), in simulation.
    pub max_estimate_error_m: Option<f64>,
    /// In simulation: did the robot pass (every link inside, the door closed again) by the
    /// simulator's truth at the end of the run? `None` on hardware.
    #[serde(default)]
    pub sim_passed: Option<bool>,
    /// In simulation: the smallest top-view clearance between a link and a wall over the run
    /// (m; negative: the deepest overlap). The margin behind "no collision".
    #[serde(default)]
    pub min_wall_clearance_m: Option<f64>,
    /// Control cycles whose command went out after their due time, on the wall clock (0 on
    /// simulated time, which has no deadlines).
    #[serde(default)]
    pub missed_deadlines: usize,
    /// The longest compute time of a cycle (ms), on the wall clock; `None` on simulated time.
    #[serde(default)]
    pub max_compute_ms: Option<f64>,
}

fn evaluated_by_default() -> bool {
    true
}

/// Any line of a telemetry file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Line {
    Header(Header),
    Tick(Box<TickRecord>),
    Summary(Summary),
}
