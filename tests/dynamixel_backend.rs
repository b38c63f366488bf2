//! The Dynamixel backend against the in-process emulator: start-up, cycles, refusals, faults.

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
        assert_eq!(s.register("bus_watchdog"), Some(5));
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
    let goals: Vec<f64> = (0..r.joint_count()).map(|k| 0.01 * k as f64).collect();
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
    let faults = b.take_faults();
    assert_eq!(faults.len(), 1);
    match &faults[0] {
        BackendFault::Servo {
            id: 5,
            joint: 5,
            what,
        } => {
            assert!(what.contains("Sync Read"), "{what}");
            assert!(what.contains("last Goal Position sent"), "{what}");
        }
        other => panic!("{other:?}"),
    }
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
    match b.take_faults().as_slice() {
        [BackendFault::Servo {
            id: 6,
            joint: 6,
            what,
        }] => assert!(what.contains("CRC"), "{what}"),
        other => panic!("{other:?}"),
    }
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
    match b.take_faults().as_slice() {
        [BackendFault::Servo {
            id: 9,
            joint: 9,
            what,
        }] => {
            assert!(what.contains("overload error"), "{what}")
        }
        other => panic!("{other:?}"),
    }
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
    // The host dies: 0.2 s of silence with the watchdog at 0.1 s.
    lock(&chain).step(0.05);
    lock(&chain).step(0.15);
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
fn an_unplugged_adapter_is_a_bus_fault() {
    let r = robot("snake10_h3.yaml");
    let (chain, mut b) = setup(&r, EmulatedChain::for_robot(&r));
    b.enable().unwrap();
    lock(&chain).unplug();
    b.read_joints().unwrap_err();
    assert!(matches!(b.take_faults().as_slice(), [BackendFault::Bus(_)]));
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
    match b.take_faults().as_slice() {
        [BackendFault::Servo { id, what, .. }] if *id == last => {
            assert!(what.contains("no status packet"), "{what}")
        }
        other => panic!("{other:?}"),
    }
    // The late answer (8 bytes of Sync Read data) arrives now; the next exchange drops it.
    std::thread::sleep(std::time::Duration::from_millis(60));
    let info = b.bus_mut().ping(last).unwrap();
    assert_eq!(info.model, ct::XM540_W270_MODEL);
}
