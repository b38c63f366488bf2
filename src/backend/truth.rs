//! What a simulator tells beyond the joints: its ground truth ([`SimTruth`]) with the records
//! and events it logs. Defined here, with the [`super::Backend`] trait that returns them, so that
//! the trait and the run layer name no simulator module; the simulator (`sim`) fills them in.

/// Ground truth that only a simulator has. The runtime passes it to tests and reports, never to
/// a mission's logic (missions see it only under `sim_truth`).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct SimTruth {
    /// True head pose `[x, y, z, R, P, Y]` (m, rad).
    pub head_pose: [f64; 6],
    /// True tail pose `[x_t, y_t, Y_t]` (m, rad).
    pub tail_pose: [f64; 3],
    /// True joint angles (rad), before quantisation.
    pub joints_rad: Vec<f64>,
    /// Grounded state of every wheel, head to tail, as the plant's geometry has it.
    pub grounded: Vec<bool>,
    /// Door opening angle (rad, 0 = closed), if the world has a door.
    pub door_angle_rad: Option<f64>,
    /// Has the robot passed (every link inside and the door closed again)?
    pub passed: bool,
    /// Number of collisions recorded so far.
    pub collisions: usize,
    /// The smallest top-view clearance between a link and a wall so far (m; negative means an
    /// overlap), if the world has walls.
    pub min_wall_clearance_m: Option<f64>,
    /// Largest no-slip residual of the last internal step (m/s).
    pub slip_m_s: f64,
    /// Largest no-slip residual over the internal steps of the last `advance` (m/s).
    pub max_slip_m_s: f64,
    /// Simulated time since the backend was built (s).
    pub time_s: f64,
    /// Axle-centre height of every wheel pair above the ground (m), head to tail.
    pub wheel_heights_m: Vec<f64>,
    /// Hook tip in the world (m).
    pub hook_tip_m: [f64; 3],
    /// Does the hook hold the knob?
    pub hook_engaged: bool,
    /// Is the door leaf resting on the robot's body (intended contact)?
    pub door_contact: bool,
    /// Every collision recorded so far (onsets only), in time order.
    pub collision_log: Vec<CollisionRecord>,
    /// Plant events (too few grounded wheels, ground penetration, lost knob), in time order.
    pub events: Vec<PlantEvent>,
    /// The first time the robot was found passed (s).
    pub passed_at_s: Option<f64>,
    /// Forces, where the backend computes them (the physics backend); `None` in the kinematic
    /// simulator, which has none.
    pub forces: Option<ForceTruth>,
}

/// Forces of a rigid-body simulation at the end of the last internal step.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct ForceTruth {
    /// Pull of the hook on the knob (N); 0 while free.
    pub hook_pull_n: f64,
    /// Contact force of the door leaf (and knob) on the body (N, normal, summed over links).
    pub door_push_n: f64,
    /// Floor's normal force on every wheel pair (N), head to tail, both wheels summed.
    pub wheel_normal_n: Vec<f64>,
    /// Side slip of every wheel pair (m/s): the largest speed of its two wheel centres along
    /// the axle, head to tail (0 for a pair off the floor).
    pub wheel_slip_m_s: Vec<f64>,
    /// Torque of every servo on its joint (N·m), joint k at index k−1.
    pub joint_torque_n_m: Vec<f64>,
}

/// What a link collided with.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Obstacle {
    /// A wall (or its end, a jamb), by name; the simulator records the door leaf as a wall
    /// (named `door leaf`).
    Wall(String),
    /// Another link of the robot (1-based link number).
    Link(usize),
}

/// One recorded collision onset.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CollisionRecord {
    /// Simulated time (s).
    pub time_s: f64,
    /// Link number (1-based, link k runs from frame k's origin to frame k+1's; link 2n ends at
    /// the tail tip).
    pub link: usize,
    pub with: Obstacle,
    /// Overlap depth at the onset (m, positive).
    pub depth_m: f64,
}

/// Something the plant noticed, logged in [`SimTruth::events`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlantEvent {
    /// Simulated time (s).
    pub time_s: f64,
    pub kind: PlantEventKind,
}

/// The kinds of [`PlantEvent`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantEventKind {
    /// Fewer than two wheels grounded: the body is not supported (also raised as a
    /// [`super::Fault::Plant`], at the onset).
    TooFewGrounded { grounded: usize },
    /// A frame origin, the tail tip or the hook tip went below the ground (onset; logged only).
    GroundPenetration { depth_m: f64 },
    /// The contact points were collinear in top view; settled by a vertical shift only.
    NoSupportPlane,
    /// The hook engaged the knob.
    HookEngaged,
    /// The hook lost the knob.
    KnobLost { reason: KnobLoss },
    /// The door leaf overlaps the body and no clear angle exists.
    LeafBlocked,
    /// The robot passed the door (first time).
    Passed,
    /// The rigid-body simulation blew up (physics backend only; also a
    /// [`crate::backend::Fault::Plant`]).
    Unstable,
    /// The true ground contact (the settled support) of the base wheels differed from the
    /// commanded `mode` for longer than a mode switch's transient (logged when that is clear;
    /// `since_s`: when it began). `lifted`: wheels (1-based, from the head) the mode grounds that are off the
    /// floor, the body tipped; `down`: wheels the mode lifts that touch it. For the diagnosis
    /// only: the model assumes the mode's contact, so the estimate drifts.
    ContactDiffers {
        since_s: f64,
        mode: String,
        settled: String,
        lifted: Vec<usize>,
        down: Vec<usize>,
    },
}

impl SimTruth {
    /// What the truth says about a run that the robot could not know, one sentence each: the
    /// first time the ground contact differed from the commanded mode. Empty if nothing.
    pub fn diagnosis(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut differ = self.events.iter().filter_map(|e| match &e.kind {
            PlantEventKind::ContactDiffers {
                since_s,
                mode,
                settled,
                lifted,
                down,
            } => Some((*since_s, mode, settled, lifted, down)),
            _ => None,
        });
        if let Some((t, mode, settled, lifted, down)) = differ.next() {
            let wheels = |w: &[usize]| {
                let list: Vec<String> = w.iter().map(usize::to_string).collect();
                if w.len() == 1 {
                    format!("wheel {}", list[0])
                } else {
                    format!("wheels {}", list.join(", "))
                }
            };
            let mut msg = format!(
                "true ground contact differed from the commanded mode from t = {t:.2} s: mode \
                 {mode}, settled on {settled}"
            );
            if !lifted.is_empty() {
                msg.push_str(&format!(
                    "; {} off the ground: the robot tips with its head part raised",
                    wheels(lifted)
                ));
            }
            if !down.is_empty() {
                msg.push_str(&format!("; {} the mode lifts on the ground", wheels(down)));
            }
            let more = differ.count();
            if more > 0 {
                msg.push_str(&format!(" ({more} more time(s) later)"));
            }
            msg.push_str("; the model assumes the mode's contact, so the estimate drifts");
            out.push(msg);
        }
        out
    }
}

/// Why the hook lost the knob.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum KnobLoss {
    TooFast,
    OffArc,
    Separated,
    /// The hook pulled harder than its pull-off force (physics backend only).
    PulledOff,
}
