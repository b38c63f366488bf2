//! A mission end to end on the Dynamixel backend: the emulated XM540-W270-R chain is served on a
//! pseudo-terminal in-process (as `serpens emulate` does), `run_on_dynamixel` opens that
//! pseudo-terminal and runs `tests/missions/dxl_head_arc.yaml` (a 3 s quarter of
//! `missions/head_circle.yaml`) on it, paced in real time, and the measured joint trajectory is
//! compared with the simulator's run of the same mission, tick by tick.
//!
//! The emulator's servos start at the mission's start posture (`EmulatedChain::for_robot_at`),
//! as the simulator's joints do; otherwise the first reading would be the centre position (all
//! joints 0) while the estimate starts from the start posture.
//!
//! ## Time
//! The chain's clock is the host's control cycles (`ChainClock::PerGoalWrite`): each cycle's
//! Sync Write of Goal Position moves the servos for one `t_s`, as the simulator advances its
//! servos by `t_s` after each command. On the wall clock the servos would instead move for
//! whatever time is left of the cycle after the host's computation, and on a loaded machine
//! (this test shares two cores with builds) that was measured to leave a servo 15-30 ticks
//! short of its goal at the next reading, or a cycle 250 ms late; the comparison would then test
//! the machine's load. The exchanges themselves still run on the wall clock, over the
//! pseudo-terminal, with the deadlines the backend sets for one (`PTY_MARGIN_S`).
//!
//! ## Tolerance
//! Both plants move a servo toward its goal at the XM540-W270-R's no-load speed (30 rev/min =
//! π rad/s) for `t_s` = 0.1 s between a command and the next reading, and report 4096-tick
//! readings. The input constraint keeps a cycle's goal increment below `u_lim·t_s = 0.2 rad`,
//! which either servo covers in 64 ms, so at the next reading both report the goal, quantised:
//! the simulator `round(g/Δ)·Δ`, the emulator the goal it was sent, already rounded to a tick
//! (`Δ = 2π/4096`). The two roundings agree but for a tie or the calibration's zero offset, so
//! we allow **1 tick** (1.5 mrad) per joint. The measured difference is printed.

use std::path::Path;

use serpens::backend::dynamixel::emulator::{ChainClock, EmulatedChain, PtyServer};
use serpens::backend::sim::World;
use serpens::mission::launch::{
    mission_start, run_in_sim, run_on_dynamixel, world_frames, LaunchError, RunOptions, SimRun,
};
use serpens::mission::Mission;
use serpens::robot::Robot;
use serpens::telemetry::{Summary, Telemetry};

const TICK_RAD: f64 = std::f64::consts::TAU / 4096.0;

/// Runs the mission at `path` on `chain` served over a pseudo-terminal, telemetry in `out`,
/// at most 10 s of mission time.
pub(crate) fn run_on_emulated_bus(
    path: &Path,
    chain: EmulatedChain,
    out: &Path,
) -> Result<(Mission, Summary), LaunchError> {
    let mut server = PtyServer::start(std::sync::Arc::new(std::sync::Mutex::new(chain))).unwrap();
    let run = run_on_dynamixel(
        path,
        &server.path,
        None,
        &RunOptions {
            out_dir: Some(out.to_path_buf()),
            time_limit_s: Some(10.0),
            ..Default::default()
        },
        &mut |_| {},
    );
    server.stop();
    run
}

fn out_dir(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("serpens-dxl-mission-{name}-{}", std::process::id()))
}

#[test]
fn head_arc_on_the_emulated_bus_matches_the_simulator() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/dxl_head_arc.yaml");
    let mission = Mission::load(&path).unwrap();
    let robot = Robot::load(&mission.robot_path).unwrap();
    let world = World::load(mission.world_path.as_ref().unwrap()).unwrap();
    let start = mission_start(&mission, &robot, &world, &world_frames(&world)).unwrap();
    let joints0 = start.joints_rad.clone().unwrap();

    // The emulated chain, at the start posture, on a pty.
    let chain = EmulatedChain::for_robot_at(&robot, &joints0);
    for (k, q) in joints0.iter().enumerate() {
        let ticks = chain.servo(robot.servo_ids[k]).unwrap().position_ticks();
        assert!(
            (ticks - (q / TICK_RAD + 2048.0)).abs() <= 0.5,
            "joint {}",
            k + 1
        );
    }
    let chain = chain.with_clock(ChainClock::PerGoalWrite {
        cycle_s: mission.params.t_s,
    });
    let dxl_out = out_dir("bus");
    let _ = std::fs::remove_dir_all(&dxl_out);
    let (_, dxl) =
        run_on_emulated_bus(&path, chain, &dxl_out).expect("mission runs on the emulated bus");
    let sim_out = out_dir("sim");
    let (_, sim) = run_in_sim(
        &path,
        &SimRun::from(RunOptions {
            out_dir: Some(sim_out.clone()),
            ..Default::default()
        }),
        &mut |_| {},
    )
    .expect("mission runs on the simulator");
    assert_eq!(sim.outcome, "passed", "{}", sim.reason);
    assert_eq!(dxl.outcome, "passed", "{}", dxl.reason);

    let a = Telemetry::read(&dxl_out.join("telemetry.jsonl")).unwrap();
    let b = Telemetry::read(&sim_out.join("telemetry.jsonl")).unwrap();
    assert_eq!(a.header.backend, "dynamixel");
    assert!(
        a.ticks.iter().all(|t| t.truth.is_none()),
        "no ground truth on the bus"
    );
    assert_eq!(
        a.ticks.len(),
        b.ticks.len(),
        "same number of control cycles"
    );

    let mut worst = (0.0_f64, 0.0, 0);
    let mut moved = 0.0_f64;
    let mut same_mode = 0;
    for (x, y) in a.ticks.iter().zip(&b.ticks) {
        assert!((x.t - y.t).abs() < 1e-9);
        same_mode += usize::from(x.mode == y.mode);
        for (k, (p, q)) in x.joints_measured.iter().zip(&y.joints_measured).enumerate() {
            let d = (p - q).abs();
            if d > worst.0 {
                worst = (d, x.t, k + 1);
            }
            moved = moved.max((q - joints0[k]).abs());
        }
    }
    eprintln!(
        "bus vs simulator over {} cycles: largest joint difference {:.2} ticks ({:.4} rad, \
         joint {} at {:.1} s); same mode in {same_mode} cycles; largest joint motion {moved:.3} rad",
        a.ticks.len(),
        worst.0 / TICK_RAD,
        worst.0,
        worst.2,
        worst.1
    );
    assert!(moved > 20.0 * TICK_RAD, "the joints moved ({moved} rad)");
    assert!(
        worst.0 <= TICK_RAD + 1e-12,
        "joint {} differs by {:.2} ticks at {:.1} s",
        worst.2,
        worst.0 / TICK_RAD,
        worst.1
    );
    let _ = std::fs::remove_dir_all(&dxl_out);
    let _ = std::fs::remove_dir_all(&sim_out);
}
