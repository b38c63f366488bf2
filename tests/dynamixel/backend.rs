//! The Dynamixel backend against the in-process emulator: start-up, cycles, refusals, faults
//! (a non-finite goal and a lost port: `tests/dynamixel/refusals.rs`).

use std::path::Path;

use serpens::backend::dynamixel::control_table::{self as ct, addr};
use serpens::backend::dynamixel::emulator::EmulatorPort;
use serpens::backend::dynamixel::emulator::{
    self, lock, EmulatedChain, InjectedFault, SharedChain, StatusFault,
};
use serpens::backend::dynamixel::transport::TransportOptions;
use serpens::backend::dynamixel::{DynamixelBackend, DynamixelOptions};
use serpens::backend::{lift, Backend, BackendError, Command, Fault as BackendFault};
use serpens::kinematics::mode::Mode;
use serpens::robot::Robot;

fn robot(file: &str) -> Robot {
    Robot::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("missions/robots")
            .join(file),
    )
    .unwrap()
}

fn options() -> DynamixelOptions {
    DynamixelOptions {
        // The in-process emulator answers at once; a small margin keeps timeouts short.
        transport: TransportOptions {
            margin_s: 0.003,
            ..TransportOptions::default()
        },
        ..DynamixelOptions::default()
    }
}

fn setup(robot: &Robot, chain: EmulatedChain) -> (SharedChain, DynamixelBackend<EmulatorPort>) {
    let (shared, port) = emulator::in_process(chain);
    let backend = DynamixelBackend::new(robot.clone(), port, options()).unwrap();
    (shared, backend)
}

fn all_grounded(n: usize) -> Mode {
    Mode::parse_for(&"G".repeat(n), n).unwrap()
}

/// The single fault the backend holds after a failed call: a servo fault of servo `id`, on joint
/// `id` (the test robots put joint k on id k). Returns what the fault says.
fn the_servo_fault(b: &mut DynamixelBackend<EmulatorPort>, id: u8) -> String {
    match b.take_faults().as_slice() {
        [BackendFault::Servo { id: i, joint, what }] if *i == id && *joint == usize::from(id) => {
            what.clone()
        }
        other => panic!("expected one fault of servo {id}: {other:?}"),
    }
}

#[test]
fn start_up_configures_every_servo() {
    let r = robot("paper_snake15.yaml");
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    let c = lock(&chain);
    for (k, &id) in r.servo_ids.iter().enumerate() {
        let s = c.servo(id).unwrap();
        assert_eq!(s.register("torque_enable"), Some(1), "id {id}");
        assert_eq!(s.register("operating_mode"), Some(3));
        assert_eq!(s.register("return_delay_time"), Some(0));
        // Default: five cycles of the paper's t_s = 0.1 s, 25 × 20 ms, armed last.
        assert_eq!(s.register("bus_watchdog"), Some(25));
        assert_eq!(
            s.read(addr::INDIRECT_ADDRESS_1, 20),
            Ok(b.read_block().mapping_bytes()),
            "id {id}"
        );
        let (lo, hi) = b.limits_ticks()[k];
        assert_eq!(s.register("min_position_limit"), Some(i64::from(lo)));
        assert_eq!(s.register("max_position_limit"), Some(i64::from(hi)));
    }
    // Yaw limit 100° = 1137.8 ticks each side of 2048.
    assert_eq!(b.limits_ticks()[0], (2048 - 1138, 2048 + 1138));
}

#[test]
fn cycles_move_the_servos_to_the_goals_through_the_calibration() {
    let mut r = robot("snake10_h3.yaml");
    r.directions[0] = -1;
    r.zero_offsets_rad[1] = 0.2;
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    let n = r.joint_count();
    let mut goals = vec![0.0; n];
    goals[0] = 0.5;
    goals[1] = -0.3;
    let mode = all_grounded(r.n);
    for _ in 0..20 {
        b.read_joints().unwrap();
        b.command(Command {
            goals_rad: &goals,
            mode: &mode,
        })
        .unwrap();
        b.advance(0.05).unwrap();
        lock(&chain).step(0.05);
    }
    let reading = b.read_joints().unwrap();
    assert!(
        (reading.positions_rad[0] - 0.5).abs() < 2e-3,
        "{}",
        reading.positions_rad[0]
    );
    assert!(
        (reading.positions_rad[1] + 0.3).abs() < 2e-3,
        "{}",
        reading.positions_rad[1]
    );
    let c = lock(&chain);
    // Joint 1 reversed: servo angle −0.5 rad; joint 2 offset: servo angle −0.1 rad.
    assert_eq!(
        c.servo(1).unwrap().register("goal_position"),
        Some(i64::from(ct::rad_to_ticks(-0.5)))
    );
    assert_eq!(
        c.servo(2).unwrap().register("goal_position"),
        Some(i64::from(ct::rad_to_ticks(-0.1)))
    );
    assert_eq!(reading.velocities_rad_s.as_ref().map(Vec::len), Some(n));
}

#[test]
fn lifted_wheels_override_the_base_pitch_goals() {
    let r = robot("paper_snake15.yaml");
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    // An s2 mode that lifts wheel n_h+2: the base pitch goals are replaced and the first-link
    // tilt is added to joint 2n_h+2, exactly as the simulator does (one shared mapping).
    let (_, modes) = r.mode_set("s2").unwrap();
    let mode = modes[0].clone();
    assert!(!mode.is_grounded(r.n_h + 2));
    // Small goals, so that with the lift's changes every step stays within the per-cycle bound.
    let goals: Vec<f64> = (0..r.joint_count()).map(|k| 0.003 * k as f64).collect();
    b.command(Command {
        goals_rad: &goals,
        mode: &mode,
    })
    .unwrap();
    let mut expected = goals.clone();
    lift::apply(&r, &mode, &mut expected);
    assert!(
        expected
            .iter()
            .zip(&goals)
            .filter(|(a, b)| (*a - *b).abs() > 1e-3)
            .count()
            >= 4
    );
    let c = lock(&chain);
    for (k0, angle) in expected.iter().enumerate() {
        let joint = k0 + 1;
        let id = r.servo_ids[k0];
        assert_eq!(
            c.servo(id).unwrap().register("goal_position"),
            Some(i64::from(b.joint_to_ticks(joint, *angle))),
            "joint {joint}"
        );
    }
}

#[test]
fn refuses_a_missing_servo_and_names_it() {
    let r = robot("snake10_h3.yaml");
    let mut chain = EmulatedChain::for_robot(&r);
    chain.remove(7);
    let (shared, mut b) = setup(&r, chain);
    let err = b.enable().unwrap_err().to_string();
    assert!(
        err.contains("servo id 7 (joint 7) does not answer"),
        "{err}"
    );
    // Nothing was written to the others.
    assert_eq!(
        lock(&shared).servo(1).unwrap().register("torque_enable"),
        Some(0)
    );
}

#[test]
fn refuses_a_servo_of_the_wrong_model() {
    let r = robot("snake10_h3.yaml");
    let mut chain = EmulatedChain::for_robot(&r);
    chain.servo_mut(4).unwrap().set_model_number(1030);
    let (_, mut b) = setup(&r, chain);
    let err = b.enable().unwrap_err().to_string();
    assert!(
        err.contains("servo id 4 (joint 4) is model number 1030"),
        "{err}"
    );
}

#[test]
fn eeprom_write_with_torque_on_is_an_access_error() {
    let r = robot("snake10_h3.yaml");
    let (_, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    let err = b
        .bus_mut()
        .write(3, addr::RETURN_DELAY_TIME, &[10])
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "servo 3, Write: servo reports Access Error (0x07)"
    );
}

#[test]
fn a_vanished_servo_is_a_typed_fault_and_the_backend_holds() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    let goals = vec![0.1; r.joint_count()];
    let mode = all_grounded(r.n);
    b.command(Command {
        goals_rad: &goals,
        mode: &mode,
    })
    .unwrap();
    lock(&chain).inject(InjectedFault::Vanish { id: 5, at_s: 0.0 });
    let err = b.read_joints().unwrap_err();
    let what = the_servo_fault(&mut b, 5);
    assert!(what.contains("Sync Read"), "{what}");
    assert!(what.contains("last Goal Position sent"), "{what}");
    assert!(matches!(err, BackendError::Fault(_)));
    // Holding: no new goals reach the servos, torque stays on.
    let before = lock(&chain).servo(1).unwrap().register("goal_position");
    let goals = vec![0.4; r.joint_count()];
    assert!(b
        .command(Command {
            goals_rad: &goals,
            mode: &mode
        })
        .is_err());
    let c = lock(&chain);
    assert_eq!(c.servo(1).unwrap().register("goal_position"), before);
    assert_eq!(c.servo(1).unwrap().register("torque_enable"), Some(1));
}

#[test]
fn one_corrupted_or_dropped_status_is_retried_but_repeated_crc_errors_are_a_fault() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    lock(&chain).inject(InjectedFault::Status {
        id: 2,
        fault: StatusFault::Corrupt,
        count: Some(1),
    });
    lock(&chain).inject(InjectedFault::Status {
        id: 3,
        fault: StatusFault::Drop,
        count: Some(1),
    });
    lock(&chain).inject(InjectedFault::Status {
        id: 4,
        fault: StatusFault::Truncate,
        count: Some(1),
    });
    b.read_joints().unwrap();
    assert!(b.take_faults().is_empty());
    lock(&chain).inject(InjectedFault::Status {
        id: 6,
        fault: StatusFault::Corrupt,
        count: None,
    });
    b.read_joints().unwrap_err();
    let what = the_servo_fault(&mut b, 6);
    assert!(what.contains("CRC"), "{what}");
}

#[test]
fn a_late_status_within_the_deadline_is_accepted() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    lock(&chain).inject(InjectedFault::Status {
        id: 2,
        fault: StatusFault::Delay { by_s: 0.0005 },
        count: Some(1),
    });
    b.read_joints().unwrap();
}

#[test]
fn hardware_error_turns_that_servo_off_and_is_reported_with_its_bits() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    b.read_joints().unwrap();
    lock(&chain).inject(InjectedFault::HardwareError {
        id: 9,
        at_s: 0.5,
        bits: 0x20,
    });
    lock(&chain).step(0.4);
    b.read_joints().unwrap();
    lock(&chain).step(0.2);
    b.read_joints().unwrap_err();
    let what = the_servo_fault(&mut b, 9);
    assert!(what.contains("overload error"), "{what}");
    let c = lock(&chain);
    assert_eq!(c.servo(9).unwrap().register("torque_enable"), Some(0));
    assert_eq!(c.servo(8).unwrap().register("torque_enable"), Some(1));
}

#[test]
fn the_bus_watchdog_stops_the_servos_when_the_host_goes_silent() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    let goals = vec![1.0; r.joint_count()];
    let mode = all_grounded(r.n);
    b.command(Command {
        goals_rad: &goals,
        mode: &mode,
    })
    .unwrap();
    // The host dies: 0.6 s of silence with the watchdog at 0.5 s.
    lock(&chain).step(0.3);
    lock(&chain).step(0.3);
    let c = lock(&chain);
    let s = c.servo(1).unwrap();
    assert_eq!(s.register("bus_watchdog"), Some(-1));
    assert_eq!(s.register("goal_position"), s.register("present_position"));
    assert_ne!(
        s.register("present_position"),
        Some(i64::from(b.joint_to_ticks(1, 1.0)))
    );
}

#[test]
fn stop_holds_the_present_posture() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    let goals = vec![1.0; r.joint_count()];
    let mode = all_grounded(r.n);
    b.command(Command {
        goals_rad: &goals,
        mode: &mode,
    })
    .unwrap();
    lock(&chain).step(0.1);
    b.stop().unwrap();
    lock(&chain).step(1.0);
    let c = lock(&chain);
    let s = c.servo(1).unwrap();
    assert_eq!(s.register("torque_enable"), Some(1));
    assert_eq!(s.register("goal_position"), s.register("present_position"));
    assert!(b.read_joints().is_err());
}

#[test]
fn a_status_later_than_the_deadline_is_a_fault_and_does_not_confuse_the_next_exchange() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    // The last servo of the Sync Read (a late servo also delays the ones after it, as on a bus).
    let last = *r.servo_ids.last().unwrap();
    lock(&chain).inject(InjectedFault::Status {
        id: last,
        fault: StatusFault::Delay { by_s: 0.05 },
        count: Some(1),
    });
    b.read_joints().unwrap_err();
    let what = the_servo_fault(&mut b, last);
    assert!(what.contains("no status packet"), "{what}");
    // The late answer (8 bytes of Sync Read data) arrives now; the next exchange drops it.
    std::thread::sleep(std::time::Duration::from_millis(60));
    let info = b.bus_mut().ping(last).unwrap();
    assert_eq!(info.model, ct::XM540_W270_MODEL);
}

/// A backend whose host clock is the chain's clock, so that the host's silences and the servos'
/// watchdogs are measured on the same (stepped) time.
fn setup_timed(
    robot: &Robot,
    options: DynamixelOptions,
) -> (SharedChain, DynamixelBackend<EmulatorPort>) {
    let (shared, port) = emulator::in_process(EmulatedChain::for_robot(robot));
    let mut backend = DynamixelBackend::new(robot.clone(), port, options).unwrap();
    let clock = shared.clone();
    backend.set_clock(move || lock(&clock).time_s());
    (shared, backend)
}

/// One control cycle at the chain's present time, then `dt_s` passes.
fn cycle(
    b: &mut DynamixelBackend<EmulatorPort>,
    chain: &SharedChain,
    goals: &[f64],
    mode: &Mode,
    dt_s: f64,
) -> Result<(), BackendError> {
    b.read_joints()?;
    b.command(Command {
        goals_rad: goals,
        mode,
    })?;
    lock(chain).step(dt_s);
    Ok(())
}

#[test]
fn a_host_silent_past_the_watchdog_is_a_watchdog_fault_naming_the_servos() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup_timed(&r, options());
    b.enable().unwrap();
    let mode = all_grounded(r.n);
    let goals = vec![0.3; r.joint_count()];
    for _ in 0..5 {
        cycle(&mut b, &chain, &goals, &mode, 0.1).unwrap();
    }
    // The backend stalls for 0.6 s (watchdog 0.5 s); something else keeps every servo but 3
    // and 5 alive, so only those two expire.
    for _ in 0..6 {
        for id in r.servo_ids.iter().filter(|&&id| id != 3 && id != 5) {
            b.bus_mut().ping(*id).unwrap();
        }
        lock(&chain).step(0.1);
    }
    let err = b.read_joints().unwrap_err();
    let faults = b.take_faults();
    match faults.as_slice() {
        [BackendFault::Watchdog {
            ids,
            joints,
            watchdog_s,
            host_silence_s: Some(silence_s),
        }] => {
            assert_eq!(
                (ids.as_slice(), joints.as_slice()),
                (&[3, 5][..], &[3, 5][..])
            );
            assert!((watchdog_s - 0.5).abs() < 1e-12, "{watchdog_s}");
            // 0.1 s after the last command, then the 0.6 s stall.
            assert!((silence_s - 0.7).abs() < 1e-9, "{silence_s}");
        }
        other => panic!("{other:?}"),
    }
    let text = err.to_string();
    assert!(text.contains("servo 3, 5 (joint 3, 5)"), "{text}");
    assert!(
        text.contains("0.50 s") && text.contains("0.700 s"),
        "{text}"
    );
    // Holding: no new goals are sent, every call reports the fault.
    let before = lock(&chain).servo(1).unwrap().register("goal_position");
    let far = vec![-0.5; r.joint_count()];
    assert!(b
        .command(Command {
            goals_rad: &far,
            mode: &mode
        })
        .is_err());
    assert_eq!(
        lock(&chain).servo(1).unwrap().register("goal_position"),
        before
    );
    assert!(matches!(
        b.read_joints(),
        Err(BackendError::Fault(BackendFault::Watchdog { .. }))
    ));
}

#[test]
fn a_cadence_just_inside_the_watchdog_raises_no_fault() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup_timed(&r, options());
    b.enable().unwrap();
    let mode = all_grounded(r.n);
    for k in 0..40 {
        let goals = vec![0.01 * f64::from(k); r.joint_count()];
        // 0.45 s between cycles, the 0.5 s watchdog never expires.
        let dt_s = if k % 10 == 9 { 0.45 } else { 0.1 };
        cycle(&mut b, &chain, &goals, &mode, dt_s).unwrap();
    }
    b.read_joints().unwrap();
    assert!(b.take_faults().is_empty());
    let c = lock(&chain);
    assert!(r
        .servo_ids
        .iter()
        .all(|&id| c.servo(id).unwrap().register("bus_watchdog") == Some(25)));
}

#[test]
fn the_indirect_block_reads_what_direct_reads_of_velocity_and_position_return() {
    let mut r = robot("snake10_h3.yaml");
    r.directions[2] = -1;
    r.zero_offsets_rad[4] = 0.3;
    let (chain, mut b) = setup_timed(&r, options());
    b.enable().unwrap();
    let mode = all_grounded(r.n);
    let goals: Vec<f64> = (0..r.joint_count()).map(|k| 0.5 - 0.1 * k as f64).collect();
    for _ in 0..2 {
        // Mid-motion: every servo moving at the no-load speed, velocities non-zero.
        cycle(&mut b, &chain, &goals, &mode, 0.05).unwrap();
    }
    let reading = b.read_joints().unwrap();
    let direct = b
        .bus_mut()
        .sync_read(addr::PRESENT_VELOCITY, 8, &r.servo_ids);
    let velocities = reading.velocities_rad_s.unwrap();
    let mut moving = 0;
    for (k, d) in direct.into_iter().enumerate() {
        let d = d.unwrap();
        let v = i32::from_le_bytes([d[0], d[1], d[2], d[3]]);
        let p = i32::from_le_bytes([d[4], d[5], d[6], d[7]]);
        assert_eq!(
            reading.positions_rad[k],
            b.ticks_to_joint(k + 1, p),
            "joint {}",
            k + 1
        );
        let v_rad_s = ct::velocity_raw_to_rad_s(v) * f64::from(r.directions[k]);
        assert_eq!(velocities[k], v_rad_s, "joint {}", k + 1);
        moving += usize::from(v != 0);
    }
    // Base pitch joints hold the lift mapping's goals; most others are on their way.
    assert!(moving >= r.joint_count() / 2, "{moving} moving");
}

#[test]
fn a_servo_reset_mid_run_is_a_fault_not_a_reading_of_zero() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup_timed(&r, options());
    b.enable().unwrap();
    b.read_joints().unwrap();
    // Servo 4 browns out: torque off, indirect mapping back to the factory's, block reads 0s.
    lock(&chain).servo_mut(4).unwrap().reboot();
    b.read_joints().unwrap_err();
    let what = the_servo_fault(&mut b, 4);
    assert!(what.contains("was reset"), "{what}");
}

#[test]
fn opt_in_recovery_clears_the_watchdog_and_resyncs_the_goals() {
    let mut r = robot("snake10_h3.yaml");
    // Goals a whole radian away in one command (the servos must be on their way when they
    // expire): a speed limit that lets the step bound pass them.
    r.yaw_speed_rad_s = 20.0;
    r.pitch_speed_rad_s = 20.0;
    let (chain, mut b) = setup_timed(
        &r,
        DynamixelOptions {
            recover_watchdog: true,
            ..options()
        },
    );
    b.enable().unwrap();
    let mode = all_grounded(r.n);
    let goals = vec![1.0; r.joint_count()];
    cycle(&mut b, &chain, &goals, &mode, 0.1).unwrap();
    let commanded: Vec<Option<i64>> = {
        let c = lock(&chain);
        r.servo_ids
            .iter()
            .map(|&id| c.servo(id).unwrap().register("goal_position"))
            .collect()
    };
    lock(&chain).step(0.6); // stall: every servo expires on its way to its goal
    {
        let c = lock(&chain);
        assert!(r
            .servo_ids
            .iter()
            .all(|&id| c.servo(id).unwrap().register("bus_watchdog") == Some(-1)));
    }
    let reading = b.read_joints().unwrap();
    assert!(b.take_faults().is_empty());
    assert_eq!(b.watchdog_recoveries(), r.servo_ids.len() as u64);
    {
        let c = lock(&chain);
        for (k, &id) in r.servo_ids.iter().enumerate() {
            let s = c.servo(id).unwrap();
            assert_eq!(s.register("bus_watchdog"), Some(25), "id {id}");
            assert_eq!(s.register("goal_position"), s.register("present_position"));
            assert_eq!(
                Some(i64::from(b.joint_to_ticks(k + 1, reading.positions_rad[k]))),
                s.register("present_position")
            );
        }
        // Servos with far goals (1.0 rad is 0.6 s away at no-load speed) stopped short.
        let short = r
            .servo_ids
            .iter()
            .zip(&commanded)
            .filter(|(&id, goal)| c.servo(id).unwrap().register("present_position") != **goal)
            .count();
        assert!(short >= r.joint_count() / 2, "{short} stopped short");
    }
    // Goals are accepted again: the servos reach what was commanded before the stall.
    for _ in 0..10 {
        cycle(&mut b, &chain, &goals, &mode, 0.1).unwrap();
    }
    b.read_joints().unwrap();
    assert!(b.take_faults().is_empty());
    let c = lock(&chain);
    for (&id, goal) in r.servo_ids.iter().zip(&commanded) {
        assert_eq!(
            c.servo(id).unwrap().register("present_position"),
            *goal,
            "id {id}"
        );
    }
}

/// Captured `tracing` output of `f`.
fn logs_of(f: impl FnOnce()) -> String {
    #[derive(Clone)]
    struct Capture(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);
    impl std::io::Write for Capture {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let capture = Capture(Default::default());
    let writer = capture.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_writer(move || writer.clone())
        .with_ansi(false)
        .finish();
    tracing::subscriber::with_default(subscriber, f);
    let bytes = capture.0.lock().unwrap().clone();
    String::from_utf8_lossy(&bytes).into_owned()
}

#[test]
fn goals_further_apart_than_the_watchdog_are_warned_about() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup_timed(&r, options());
    b.enable().unwrap();
    let mode = all_grounded(r.n);
    let goals = vec![0.2; r.joint_count()];
    let command = |b: &mut DynamixelBackend<EmulatorPort>| {
        b.command(Command {
            goals_rad: &goals,
            mode: &mode,
        })
        .unwrap()
    };
    let regular = logs_of(|| {
        for _ in 0..5 {
            cycle(&mut b, &chain, &goals, &mode, 0.1).unwrap();
        }
    });
    assert!(!regular.contains("WARN"), "{regular}");
    // Reads every 0.3 s keep the servos' watchdogs alive, but goals come 0.6 s apart.
    let slow = logs_of(|| {
        command(&mut b);
        lock(&chain).step(0.3);
        b.read_joints().unwrap();
        lock(&chain).step(0.3);
        b.read_joints().unwrap();
        command(&mut b);
    });
    assert!(slow.contains("WARN"), "{slow}");
    assert!(slow.contains("0.600 s between two goal commands"), "{slow}");
    assert!(b.take_faults().is_empty());
}
