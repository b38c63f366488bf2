//! `serpens bench`: timings of the control core on the paper robot (median of repeated runs).
//!
//! Measured: (a) one control step with the mode fixed (model + input + evaluation), (b) one mode
//! selection over the 5-mode set of Table 3, (c) one selection over every admissible mode of
//! phase 1 and of phase 2. Run it in release mode; debug timings mean little.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::backend::sim::{SimBackend, SimParams, World};
use crate::backend::{Backend, BackendError, Command};
use crate::control::factor::Kernels;
use crate::control::joint_input::{controlled_variable, JointInput, ModelState, Target};
use crate::control::selection::{self, record_requests, ModeSelector, Selection, SelectionRequest};
use crate::control::ControlParams;
use crate::kinematics::mode::enumerate;
use crate::kinematics::Mode;
use crate::kinematics::{head_pose_for_base, Geometry, ModelPhase};
use crate::mission::launch::{run_in_sim, LaunchError, SimRun};
use crate::robot::Robot;
use crate::telemetry::record::Summary;

/// The figures `serpens bench --json` prints (keys are a contract).
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub control_step_us: f64,
    pub select_5_ms: f64,
    pub select_all_phase1_ms: f64,
    pub select_all_phase2_ms: f64,
    pub modes_phase1: usize,
    pub modes_phase2: usize,
    pub threads: usize,
    pub parallel: bool,
    pub repeats: usize,
    /// Simulated time over wall time for one simulated second of the robot in the world (see
    /// [`sim_realtime_factor`]); `None` when no world was given.
    pub sim_realtime_factor: Option<f64>,
    /// Mission time over wall time of a whole simulated run of the door mission, the median
    /// over [`BenchReport::door_run_realtime_factors`] (see [`door_run_realtime_factor`]);
    /// `None` when no mission was given.
    pub door_run_realtime_factor: Option<f64>,
    /// The same ratio for each timed run, in run order (empty when no mission was given).
    pub door_run_realtime_factors: Vec<f64>,
    /// The same selections with the reference kernels ([`ModeSelector::reference`]).
    pub select_all_phase1_reference_ms: f64,
    pub select_all_phase2_reference_ms: f64,
    /// The same selections with the fast Jacobi kernels alone ([`Kernels::Fast`]).
    pub select_all_phase1_jacobi_ms: f64,
    pub select_all_phase2_jacobi_ms: f64,
    /// Every selection of the door run replayed ([`door_run_selections`]); `None` when no
    /// mission was given.
    pub door_run_selections: Option<DoorRunSelections>,
}

/// The selections of one door run, replayed: their time and how the fast selection compares
/// with the reference one on them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DoorRunSelections {
    /// Selections the run made (with at least two candidates).
    pub count: usize,
    /// Wall time of replaying all of them over their count (ms per selection).
    pub mean_ms: f64,
    /// The slowest one (ms).
    pub max_ms: f64,
    pub agreement: Agreement,
    /// The same states and targets with every admissible mode of their phase as candidates
    /// instead of the mission's set: the selection over all modes along the door run.
    pub all_modes_phase1: Timing,
    pub all_modes_phase2: Timing,
}

/// Wall times of a list of selections.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Timing {
    /// Selections timed.
    pub count: usize,
    /// Candidates of each.
    pub modes: usize,
    /// Mean and longest wall time (ms).
    pub mean_ms: f64,
    pub max_ms: f64,
}

impl Timing {
    fn of(times: &[f64], modes: usize) -> Self {
        Timing {
            count: times.len(),
            modes,
            mean_ms: times.iter().sum::<f64>() / times.len().max(1) as f64,
            max_ms: times.iter().copied().fold(0.0, f64::max),
        }
    }
}

/// Times each request on `selector` (ms).
fn time_each<'a>(
    requests: impl IntoIterator<Item = &'a SelectionRequest>,
    selector: &mut ModeSelector,
    params: &ControlParams,
) -> Vec<f64> {
    requests
        .into_iter()
        .map(|request| {
            let t = Instant::now();
            std::hint::black_box(request.select(selector, params));
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_median(repeats: usize, mut f: impl FnMut()) -> f64 {
    f(); // warm-up
    median(
        (0..repeats)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

/// The check-value posture of the conventions: a typical raised-head posture.
pub fn bench_posture(g: &Geometry) -> ModelState {
    let mut psi: Vec<f64> = vec![0.2, -0.5, 0.1, -0.3, -0.2, 0.6];
    psi.extend((0..g.model_dof() - 6).map(|j| 0.7 * (0.8 * j as f64).sin()));
    let mut full = vec![0.0; g.joint_count()];
    g.expand_model(&psi, &mut full);
    ModelState {
        head_pose: head_pose_for_base(g, 0.0, 0.0, 0.0, &full),
        psi,
    }
}

/// The selection over every admissible mode of `phase` at the conventions' check posture
/// ([`bench_posture`]): phase 1 tracks a head moving at `[0.02, 0, 0.01, 0, 0, 0.05]`, phase 2
/// holds `[p_h; p~_t]`. The workload of `serpens bench` and `benches/selection.rs`.
pub fn all_modes_at_check_posture(robot: &Robot, phase: ModelPhase) -> SelectionRequest {
    let g = Geometry::of(robot);
    let start = bench_posture(&g);
    let candidates = enumerate(g.n, g.n_h, robot.n_c, phase);
    let mut ji = JointInput::new(&g);
    ji.build(&start, &Mode::all_grounded(g.n), phase);
    let w = controlled_variable(ji.chain(), phase);
    let target = match phase {
        ModelPhase::HeadPose => Target {
            w,
            w_rate: vec![0.02, 0.0, 0.01, 0.0, 0.0, 0.05],
        },
        ModelPhase::TwoPoint => Target::hold(&w),
    };
    SelectionRequest {
        candidates,
        start,
        phase,
        targets: vec![target],
    }
}

/// Table 3's phase-1 set `s1` of `robot` (else its first five admissible modes) at the check
/// posture, with the target of [`all_modes_at_check_posture`].
pub fn five_modes_at_check_posture(robot: &Robot) -> SelectionRequest {
    let mut request = all_modes_at_check_posture(robot, ModelPhase::HeadPose);
    request.candidates = robot
        .mode_set("s1")
        .map(|(_, m)| m.to_vec())
        .unwrap_or_else(|| request.candidates.iter().take(5).cloned().collect());
    request
}

/// Every selection a simulated run of `mission` makes (no telemetry files), in order, with the
/// run's outcome: the workload of the door-run selection figures. `opts` as for
/// [`run_in_sim`] (another world, a time limit that ends the run early, …).
pub fn mission_selections(
    mission: &Path,
    opts: &SimRun,
) -> Result<(Vec<SelectionRequest>, String), LaunchError> {
    let (run, requests) = record_requests(|| run_in_sim(mission, opts, &mut |_| {}));
    let (_, summary) = run?;
    Ok((requests, summary.outcome))
}

/// How the fast selection compares with the reference one ([`ModeSelector::reference`]) over a
/// list of selections.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Agreement {
    /// Selections compared.
    pub selections: usize,
    /// Selections whose chosen mode differs.
    pub chosen_differently: usize,
    /// The largest `|J_fast − J_ref| / max(|J_ref|, 1e-300)` over every candidate of every
    /// selection (both finite), and the number of candidates whose exclusion or admissible
    /// steps differ.
    pub max_relative_j_difference: f64,
    pub exclusions_differing: usize,
    /// The largest `|J_fast − J_ref|` of a selection over `|J|` of the reference's chosen
    /// candidate: the differences on the scale the choice is made at (a candidate whose own `J`
    /// is near 0 inflates the relative difference above without coming near the choice).
    pub max_j_difference_of_chosen: f64,
    /// The smallest `(J_1 − J_2)/|J_1|` of the reference selections, `J_1` the chosen candidate's
    /// and `J_2` the next best of those the exclusion rule ranks (`selection::ranked`): how
    /// close a choice came to a tie. `None` if no selection had two ranked candidates.
    pub min_relative_margin: Option<f64>,
}

impl Agreement {
    /// Adds the comparisons of `other` to these (the totals over several runs).
    pub fn add(&mut self, other: &Agreement) {
        self.selections += other.selections;
        self.chosen_differently += other.chosen_differently;
        self.exclusions_differing += other.exclusions_differing;
        self.max_relative_j_difference = self
            .max_relative_j_difference
            .max(other.max_relative_j_difference);
        self.max_j_difference_of_chosen = self
            .max_j_difference_of_chosen
            .max(other.max_j_difference_of_chosen);
        self.min_relative_margin = min_option(self.min_relative_margin, other.min_relative_margin);
    }
}

fn min_option(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    a.into_iter().chain(b).reduce(f64::min)
}

/// Runs every request with the selector the controller uses and the reference selector and
/// compares them.
pub fn agreement(
    geometry: &Geometry,
    requests: &[SelectionRequest],
    params: &ControlParams,
) -> Agreement {
    agreement_of(ModeSelector::new(geometry), geometry, requests, params)
}

/// [`agreement`] for the selector `fast` (e.g. [`ModeSelector::with_kernels`]).
pub fn agreement_of(
    mut fast: ModeSelector,
    geometry: &Geometry,
    requests: &[SelectionRequest],
    params: &ControlParams,
) -> Agreement {
    let mut reference = ModeSelector::reference(geometry);
    let mut out = Agreement::default();
    for request in requests {
        if let (Some(a), Some(b)) = (
            request.select(&mut fast, params),
            request.select(&mut reference, params),
        ) {
            compare_into(&a, &b, &mut out);
        }
    }
    out
}

/// Adds one comparison of a fast selection `a` with its reference `b` to `out`.
pub fn compare_into(a: &Selection, b: &Selection, out: &mut Agreement) {
    out.selections += 1;
    out.chosen_differently += usize::from(a.mode != b.mode);
    let chosen = b.scores[b.index].j.abs().max(1e-300);
    for (x, y) in a.scores.iter().zip(&b.scores) {
        if x.excluded != y.excluded || x.admissible_steps != y.admissible_steps {
            out.exclusions_differing += 1;
        } else if x.j.is_finite() && y.j.is_finite() {
            let d = (x.j - y.j).abs();
            out.max_relative_j_difference =
                out.max_relative_j_difference.max(d / y.j.abs().max(1e-300));
            out.max_j_difference_of_chosen = out.max_j_difference_of_chosen.max(d / chosen);
        }
    }
    let mut ranked: Vec<f64> = selection::ranked(&b.scores)
        .into_iter()
        .map(|i| selection::rank_key(&b.scores[i]))
        .collect();
    ranked.sort_by(|p, q| q.total_cmp(p));
    if let [first, second, ..] = ranked[..] {
        let margin = (first - second) / first.abs().max(1e-300);
        out.min_relative_margin = min_option(out.min_relative_margin, Some(margin));
    }
}

/// Runs the benchmark. `repeats` timings per figure (the selections over all modes use fewer).
pub fn run(robot: &Robot, params: &ControlParams, repeats: usize) -> BenchReport {
    let g = Geometry::of(robot);
    let five = five_modes_at_check_posture(robot);
    let all1 = all_modes_at_check_posture(robot, ModelPhase::HeadPose);
    let all2 = all_modes_at_check_posture(robot, ModelPhase::TwoPoint);
    let mut ji = JointInput::new(&g);
    let control_step = time_median(repeats.max(1) * 10, || {
        std::hint::black_box(ji.step(
            &five.start,
            &five.candidates[0],
            ModelPhase::HeadPose,
            &five.targets[0],
            params,
        ));
    });
    let mut selector = ModeSelector::new(&g);
    let mut reference = ModeSelector::reference(&g);
    let mut jacobi = ModeSelector::with_kernels(&g, Kernels::Fast);
    let select_5 = time_median(repeats.max(1), || {
        std::hint::black_box(five.select(&mut selector, params));
    });
    let few = (repeats / 4).max(1);
    let time_all = |request: &SelectionRequest, selector: &mut ModeSelector| {
        time_median(few, || {
            std::hint::black_box(request.select(selector, params));
        }) * 1e3
    };
    BenchReport {
        control_step_us: control_step * 1e6,
        select_5_ms: select_5 * 1e3,
        select_all_phase1_ms: time_all(&all1, &mut selector),
        select_all_phase2_ms: time_all(&all2, &mut selector),
        select_all_phase1_reference_ms: time_all(&all1, &mut reference),
        select_all_phase2_reference_ms: time_all(&all2, &mut reference),
        select_all_phase1_jacobi_ms: time_all(&all1, &mut jacobi),
        select_all_phase2_jacobi_ms: time_all(&all2, &mut jacobi),
        modes_phase1: all1.candidates.len(),
        modes_phase2: all2.candidates.len(),
        threads: if params.parallel {
            rayon::current_num_threads()
        } else {
            1
        },
        parallel: params.parallel,
        repeats,
        sim_realtime_factor: None,
        door_run_realtime_factor: None,
        door_run_realtime_factors: Vec::new(),
        door_run_selections: None,
    }
}

/// Replays the selections of a simulated run (`requests`, e.g. from [`door_run_realtime_factor`]
/// or [`mission_selections`]) with the fast selector, timing each, then compares them with the
/// reference selector ([`agreement`]); then times the same states over every admissible mode of
/// their phase.
pub fn door_run_selections(
    robot: &Robot,
    requests: &[SelectionRequest],
    params: &ControlParams,
) -> DoorRunSelections {
    let g = Geometry::of(robot);
    let mut selector = ModeSelector::new(&g);
    let own = Timing::of(&time_each(requests, &mut selector, params), 0);
    let mut over_all_modes = |phase: ModelPhase| {
        let candidates = enumerate(g.n, g.n_h, robot.n_c, phase);
        let widened: Vec<SelectionRequest> = requests
            .iter()
            .filter(|r| r.phase == phase)
            .map(|r| SelectionRequest {
                candidates: candidates.clone(),
                ..r.clone()
            })
            .collect();
        Timing::of(
            &time_each(&widened, &mut selector, params),
            candidates.len(),
        )
    };
    DoorRunSelections {
        count: own.count,
        mean_ms: own.mean_ms,
        max_ms: own.max_ms,
        agreement: agreement(&g, requests, params),
        all_modes_phase1: over_all_modes(ModelPhase::HeadPose),
        all_modes_phase2: over_all_modes(ModelPhase::TwoPoint),
    }
}

/// The real-time factor of the simulator (`benches/simulator.rs` times the same loop): one
/// simulated second of `robot` in `world`, a serpenoid wave of the yaw joints commanded every
/// 0.1 s (10 cycles of read, command, advance), internal step as [`SimParams::default`];
/// 1 s over the median wall time of `repeats` runs.
pub fn sim_realtime_factor(robot: &Robot, world: &World, repeats: usize) -> Result<f64, String> {
    let start = SimBackend::new(robot, Some(world.clone()), None, SimParams::default())
        .map_err(|e| e.to_string())?;
    let mode = robot
        .mode_set("s1")
        .and_then(|(_, m)| m.first().cloned())
        .unwrap_or_else(|| Mode::all_grounded(robot.n));
    let mut failure = None;
    let seconds = time_median(repeats.max(1), || {
        let mut sim = start.clone();
        if let Err(e) = simulated_second(&mut sim, robot, &mode) {
            failure = Some(e.to_string());
            return;
        }
        std::hint::black_box(&sim);
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(1.0 / seconds),
    }
}

/// One simulated second on `backend`: a serpenoid wave of `robot`'s yaw joints (pitch joints
/// 0) commanded in `mode` every 0.1 s, 10 cycles of read, command, advance. The workload of
/// [`sim_realtime_factor`] and of `benches/simulator.rs`.
pub fn simulated_second(
    backend: &mut dyn Backend,
    robot: &Robot,
    mode: &Mode,
) -> Result<(), BackendError> {
    let l = robot.link_length_m;
    let omega = 2.0 * std::f64::consts::TAU / 2.955;
    for cycle in 1..=10 {
        let s_h = 0.01 * f64::from(cycle);
        let goals: Vec<f64> = (1..=robot.joint_count())
            .map(|i| {
                if i % 2 == 1 {
                    (omega * l).sin() * (omega * (s_h - i as f64 * l)).sin()
                } else {
                    0.0
                }
            })
            .collect();
        backend.read_joints()?;
        backend.command(Command {
            goals_rad: &goals,
            mode,
        })?;
        backend.advance(0.1)?;
    }
    Ok(())
}

/// Whole simulated runs of a mission, timed ([`door_run_realtime_factor`]).
#[derive(Debug, Clone)]
pub struct TimedRun {
    /// Mission time over the wall time of the run, the median over the runs.
    pub realtime_factor: f64,
    /// Mission time over the wall time of each run, in run order.
    pub realtime_factors: Vec<f64>,
    /// The run's outcome (every run's: the runs are deterministic).
    pub outcome: String,
    /// Every selection the first run made, in order ([`record_requests`]): the workload of
    /// [`door_run_selections`].
    pub selections: Vec<SelectionRequest>,
}

/// Why [`door_run_realtime_factor`] has no figure.
#[derive(Debug, thiserror::Error)]
pub enum TimedRunError {
    #[error(transparent)]
    Launch(#[from] LaunchError),
    /// A repeated run ended with another summary than the first.
    #[error(
        "{mission}: run {run} ended {} ({}, {} s), the first {} ({}, {} s): the simulated run is \
         not deterministic",
        later.outcome, later.reason, later.duration_s, first.outcome, first.reason, first.duration_s
    )]
    Nondeterministic {
        mission: String,
        run: usize,
        first: Box<Summary>,
        later: Box<Summary>,
    },
}

/// Times `runs` (at least one) whole simulated runs of a mission (no telemetry files) and keeps
/// the selections of the first. A run whose summary differs from the first's is an error: the
/// simulation is deterministic, so a difference is a fault of the code, not noise.
pub fn door_run_realtime_factor(mission: &Path, runs: usize) -> Result<TimedRun, TimedRunError> {
    let mut factors = Vec::new();
    let mut first: Option<(Summary, Vec<SelectionRequest>)> = None;
    for index in 0..runs.max(1) {
        let t = Instant::now();
        let (run, selections) =
            record_requests(|| run_in_sim(mission, &SimRun::default(), &mut |_| {}));
        let wall_s = t.elapsed().as_secs_f64();
        let (_, summary) = run?;
        factors.push(summary.duration_s / wall_s);
        match &first {
            None => first = Some((summary, selections)),
            Some((s, _)) if *s != summary => {
                return Err(TimedRunError::Nondeterministic {
                    mission: mission.display().to_string(),
                    run: index + 1,
                    first: Box::new(s.clone()),
                    later: Box::new(summary),
                })
            }
            Some(_) => {}
        }
    }
    let (summary, selections) = first.expect("at least one run");
    Ok(TimedRun {
        realtime_factor: median(factors.clone()),
        realtime_factors: factors,
        outcome: summary.outcome,
        selections,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::launch::RunOptions;

    fn root() -> &'static Path {
        Path::new(env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn the_json_report_keeps_its_keys_and_adds_the_simulator_figures() {
        let r = BenchReport {
            control_step_us: 1.0,
            select_5_ms: 1.0,
            select_all_phase1_ms: 1.0,
            select_all_phase2_ms: 1.0,
            modes_phase1: 1,
            modes_phase2: 1,
            threads: 1,
            parallel: false,
            repeats: 1,
            sim_realtime_factor: Some(1.0),
            door_run_realtime_factor: None,
            door_run_realtime_factors: Vec::new(),
            select_all_phase1_reference_ms: 1.0,
            select_all_phase2_reference_ms: 1.0,
            select_all_phase1_jacobi_ms: 1.0,
            select_all_phase2_jacobi_ms: 1.0,
            door_run_selections: None,
        };
        let v = serde_json::to_value(&r).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        for k in [
            "control_step_us",
            "select_5_ms",
            "select_all_phase1_ms",
            "select_all_phase2_ms",
            "modes_phase1",
            "modes_phase2",
            "threads",
            "sim_realtime_factor",
            "door_run_realtime_factor",
            "door_run_realtime_factors",
        ] {
            assert!(keys.contains(&k), "{k} missing from {keys:?}");
        }
        assert!(v["door_run_realtime_factor"].is_null());
    }

    #[test]
    fn the_fast_selection_chooses_as_the_reference_one_on_recorded_runs() {
        // Every selection of the door run's first 5 s (phase 1 over Table 3's s1) and of a short
        // phase 2 over all 894 modes (tests/missions/dxl_tail_all.yaml on the simulator, 1.5 s),
        // replayed with the fast and the reference selector: the same chosen mode every time,
        // the same exclusions, every J within 1e-10 relative. `serpens bench` counts the same
        // over the whole door run (`door_run_selections`).
        let robot = Robot::load(&root().join("missions/robots/paper_snake15.yaml")).unwrap();
        let g = Geometry::of(&robot);
        let params = ControlParams::default();
        for (mission, limit_s, min_selections, min_candidates) in [
            ("missions/door_pass.yaml", 5.0, 4, 5),
            ("tests/missions/dxl_tail_all.yaml", 1.5, 1, 894),
        ] {
            let opts = SimRun::from(RunOptions {
                time_limit_s: Some(limit_s),
                ..RunOptions::default()
            });
            let (requests, _) = mission_selections(&root().join(mission), &opts).unwrap();
            let largest = requests.iter().map(|r| r.candidates.len()).max();
            assert!(
                requests.len() >= min_selections,
                "{mission}: {}",
                requests.len()
            );
            assert!(largest >= Some(min_candidates), "{mission}: {largest:?}");
            // The selector the controller uses (the Gram factorisation where it is well
            // conditioned): every J within 1e-9 of the chosen J (a wrong factor shows as
            // differences of order one), and no choice within a hundred times that of a tie.
            let a = agreement(&g, &requests, &params);
            eprintln!("{mission}: {a:?}");
            assert_eq!(a.selections, requests.len(), "{mission}");
            assert_eq!(a.chosen_differently, 0, "{mission}: {a:?}");
            assert_eq!(a.exclusions_differing, 0, "{mission}: {a:?}");
            assert!(a.max_j_difference_of_chosen <= 1e-9, "{mission}: {a:?}");
            let margin = a.min_relative_margin.expect("two ranked candidates");
            assert!(
                margin > 100.0 * a.max_j_difference_of_chosen,
                "{mission}: {a:?}"
            );
            // The fast Jacobi kernels alone differ from the reference only by rounding.
            let jacobi = ModeSelector::with_kernels(&g, Kernels::Fast);
            let a = agreement_of(jacobi, &g, &requests, &params);
            assert_eq!(a.chosen_differently, 0, "{mission}: {a:?}");
            assert_eq!(a.exclusions_differing, 0, "{mission}: {a:?}");
            assert!(a.max_relative_j_difference <= 1e-10, "{mission}: {a:?}");
        }
    }

    #[test]
    fn the_door_run_states_are_timed_over_every_mode_of_their_phase() {
        let robot = Robot::load(&root().join("missions/robots/paper_snake15.yaml")).unwrap();
        let opts = SimRun::from(RunOptions {
            time_limit_s: Some(1.5),
            ..RunOptions::default()
        });
        let mission = root().join("missions/door_pass.yaml");
        let (requests, _) = mission_selections(&mission, &opts).unwrap();
        let phase1 = requests
            .iter()
            .filter(|r| r.phase == ModelPhase::HeadPose)
            .count();
        assert!(phase1 >= 1, "{} selections", requests.len());
        let d = door_run_selections(&robot, &requests, &ControlParams::default());
        assert_eq!(d.count, requests.len());
        assert_eq!(d.all_modes_phase1.count, phase1);
        assert_eq!(d.all_modes_phase1.modes, 2015);
        assert_eq!(d.all_modes_phase2.count, requests.len() - phase1);
        assert_eq!(d.all_modes_phase2.modes, 894);
        assert!(d.all_modes_phase1.mean_ms > 0.0);
        assert!(d.all_modes_phase1.max_ms >= d.all_modes_phase1.mean_ms);
    }

    #[test]
    fn agreements_add_their_counts_and_keep_the_largest_difference() {
        let mut total = Agreement {
            selections: 3,
            chosen_differently: 1,
            max_relative_j_difference: 2e-10,
            exclusions_differing: 0,
            max_j_difference_of_chosen: 1e-12,
            min_relative_margin: None,
        };
        total.add(&Agreement {
            selections: 5,
            chosen_differently: 0,
            max_relative_j_difference: 1e-10,
            exclusions_differing: 2,
            max_j_difference_of_chosen: 3e-12,
            min_relative_margin: Some(0.2),
        });
        total.add(&Agreement {
            min_relative_margin: Some(0.1),
            ..Agreement::default()
        });
        assert_eq!(
            total,
            Agreement {
                selections: 8,
                chosen_differently: 1,
                max_relative_j_difference: 2e-10,
                exclusions_differing: 2,
                max_j_difference_of_chosen: 3e-12,
                min_relative_margin: Some(0.1),
            }
        );
    }

    #[test]
    fn the_simulator_and_whole_run_factors_are_measured() {
        let robot = Robot::load(&root().join("missions/robots/paper_snake15.yaml")).unwrap();
        let world = World::load(&root().join("missions/worlds/paper_door.yaml")).unwrap();
        let f = sim_realtime_factor(&robot, &world, 1).unwrap();
        assert!(f.is_finite() && f > 0.0, "{f}");
        let run =
            door_run_realtime_factor(&root().join("missions/tail_transport.yaml"), 3).unwrap();
        assert_eq!(run.realtime_factors.len(), 3);
        assert!(run
            .realtime_factors
            .iter()
            .all(|f| f.is_finite() && *f > 0.0));
        let mut sorted = run.realtime_factors.clone();
        sorted.sort_by(f64::total_cmp);
        assert_eq!(run.realtime_factor, sorted[1], "the median of three");
        assert_eq!(run.outcome, "passed");
    }
}
