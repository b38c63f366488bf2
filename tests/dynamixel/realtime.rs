//! The control loop never waits for a mode selection: `tests/missions/dxl_tail_all.yaml` (a
//! short phase 2 whose selections run over every admissible mode, 894 of them) runs on the
//! emulated XM540-W270-R chain over a pseudo-terminal, paced in real time at `t_s` = 0.1 s, and
//! no cycle misses its 100 ms deadline, although each selection takes longer than a cycle (over
//! a second in this test profile on a shared machine): it runs on its own threads and is taken
//! at the first cycle after it has finished (`control::controller`).
//!
//! The emulator's servos move per Sync Write of Goal Position (`ChainClock::PerGoalWrite`), as
//! in `mission.rs`, so the mission's motion does not depend on the machine's load; the cycles
//! and their deadlines run on the wall clock.

use std::path::Path;

use serpens::backend::dynamixel::emulator::{ChainClock, EmulatedChain};
use serpens::backend::sim::World;
use serpens::mission::launch::{mission_start, world_frames};
use serpens::mission::Mission;
use serpens::robot::Robot;
use serpens::telemetry::Telemetry;

#[test]
fn selections_over_every_phase_2_mode_miss_no_deadline_on_the_emulated_bus() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/dxl_tail_all.yaml");
    let mission = Mission::load(&path).unwrap();
    let robot = Robot::load(&mission.robot_path).unwrap();
    let world = World::load(mission.world_path.as_ref().unwrap()).unwrap();
    let start = mission_start(&mission, &robot, &world, &world_frames(&world)).unwrap();
    let chain = EmulatedChain::for_robot_at(&robot, &start.joints_for(&robot).unwrap()).with_clock(
        ChainClock::PerGoalWrite {
            cycle_s: mission.params.t_s,
        },
    );
    let out = std::env::temp_dir().join(format!("serpens-dxl-realtime-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (_, summary) = crate::mission::run_on_emulated_bus(&path, chain, &out)
        .expect("mission runs on the emulated bus");
    assert_eq!(summary.outcome, "passed", "{}", summary.reason);
    let t = Telemetry::read(&out.join("telemetry.jsonl")).unwrap();
    let missed: Vec<f64> = t
        .ticks
        .iter()
        .filter(|k| k.missed_deadline)
        .map(|k| k.t)
        .collect();
    let selections: Vec<(f64, usize)> = t
        .ticks
        .iter()
        .filter_map(|k| k.selection.as_ref().map(|s| (k.t, s.scores.len())))
        .collect();
    let max_ms = summary
        .max_compute_ms
        .expect("the wall clock measures each cycle");
    eprintln!(
        "{} cycles, longest {max_ms:.1} ms, missed {:?}; selections (t, candidates) {selections:?}",
        t.ticks.len(),
        missed
    );
    assert!(
        t.ticks
            .iter()
            .filter(|k| !k.controller.is_empty())
            .all(|k| k.compute_ms.is_some()),
        "every control cycle's compute time is recorded"
    );
    assert!(
        selections.len() >= 2 && selections.iter().all(|&(_, n)| n == 894),
        "selections over every phase-2 mode ran: {selections:?}"
    );
    assert_eq!(summary.missed_deadlines, 0, "missed at {missed:?}");
    assert!(missed.is_empty());
    assert!(max_ms < 100.0, "{max_ms} ms");
    let _ = std::fs::remove_dir_all(&out);
}
