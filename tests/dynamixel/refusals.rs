//! What the Dynamixel backend refuses, and how it reports a lost port: a non-finite goal is a
//! fault of that joint's servo and nothing is sent; a lost port is one `Fault::Bus` with one
//! wording whichever call notices it, on the in-process emulator and on a closed
//! pseudo-terminal (a real tty hung up under the backend).

use std::path::Path;

use serpens::backend::dynamixel::emulator::{self, lock, EmulatedChain, EmulatorPort, SharedChain};
use serpens::backend::dynamixel::transport::{Port, TransportOptions};
use serpens::backend::dynamixel::{DynamixelBackend, DynamixelOptions};
use serpens::backend::{Backend, BackendError, Command, Fault};
use serpens::kinematics::mode::Mode;
use serpens::robot::Robot;

/// The one wording of a lost port, as every fault of one begins.
const LOST: &str = "port lost (adapter unplugged or port closed) during ";

fn robot() -> Robot {
    Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/snake10_h3.yaml"))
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

fn setup(robot: &Robot) -> (SharedChain, DynamixelBackend<EmulatorPort>) {
    let (shared, port) = emulator::in_process(EmulatedChain::for_robot(robot));
    let backend = DynamixelBackend::new(robot.clone(), port, options()).unwrap();
    (shared, backend)
}

fn all_grounded(n: usize) -> Mode {
    Mode::parse_for(&"G".repeat(n), n).unwrap()
}

fn command<P: Port>(
    b: &mut DynamixelBackend<P>,
    goals: &[f64],
    mode: &Mode,
) -> Result<(), BackendError> {
    b.command(Command {
        goals_rad: goals,
        mode,
    })
}

/// "servos 1, 2, …, n" for every servo of the robot.
fn all_servos(r: &Robot) -> String {
    let ids: Vec<String> = r.servo_ids.iter().map(u8::to_string).collect();
    format!("for servos {}: ", ids.join(", "))
}

/// The single fault the backend holds: a bus fault, its text.
fn the_bus_fault<P: Port>(b: &mut DynamixelBackend<P>) -> String {
    match b.take_faults().as_slice() {
        [Fault::Bus(what)] => what.clone(),
        other => panic!("expected one bus fault: {other:?}"),
    }
}

#[test]
fn a_non_finite_goal_is_a_fault_of_its_servo_and_nothing_is_sent() {
    let r = robot();
    let n = r.joint_count();
    let mode = all_grounded(r.n);
    // Joint 3 is a head-part yaw joint; joint 10 is a base pitch joint whose goal the lift
    // mapping replaces (refused all the same: the runtime sent a non-finite number).
    for (joint, bad) in [(3, f64::NAN), (3, f64::INFINITY), (10, f64::NEG_INFINITY)] {
        let (chain, mut b) = setup(&r);
        b.enable().unwrap();
        command(&mut b, &vec![0.1; n], &mode).unwrap();
        lock(&chain).step(0.2);
        b.read_joints().unwrap();
        let goals_before: Vec<_> = r
            .servo_ids
            .iter()
            .map(|&id| lock(&chain).servo(id).unwrap().register("goal_position"))
            .collect();
        let packets_before = lock(&chain).stats.instruction_packets;

        let mut goals = vec![0.3; n];
        goals[joint - 1] = bad;
        let err = command(&mut b, &goals, &mode).unwrap_err();
        let id = r.servo_ids[joint - 1];
        let faults = b.take_faults();
        let what = match faults.as_slice() {
            [Fault::Servo {
                id: i,
                joint: j,
                what,
            }] if *i == id && *j == joint => what.clone(),
            other => panic!("expected one fault of servo {id}: {other:?}"),
        };
        let expected = format!("goal {bad} rad of joint {joint} (servo {id}) is not finite");
        assert!(what.starts_with(&expected), "{what}");
        assert!(what.contains("last Goal Position sent"), "{what}");
        assert!(err.to_string().contains(&expected), "{err}");

        // Nothing reached the bus, no goal changed, torque stays on.
        let c = lock(&chain);
        assert_eq!(c.stats.instruction_packets, packets_before, "{bad}");
        for (k, &sid) in r.servo_ids.iter().enumerate() {
            let s = c.servo(sid).unwrap();
            assert_eq!(s.register("goal_position"), goals_before[k], "servo {sid}");
            assert_eq!(s.register("torque_enable"), Some(1), "servo {sid}");
        }
        drop(c);
        // Holding: a later, finite command is refused with the same fault and sends nothing.
        let again = command(&mut b, &vec![0.3; n], &mode).unwrap_err();
        assert!(again.to_string().contains(&expected), "{again}");
        assert_eq!(lock(&chain).stats.instruction_packets, packets_before);
    }
}

#[test]
fn an_unplugged_adapter_is_one_port_lost_fault_on_a_read_and_on_a_write() {
    let r = robot();
    let mode = all_grounded(r.n);
    let goals = vec![0.1; r.joint_count()];

    let (chain, mut b) = setup(&r);
    b.enable().unwrap();
    lock(&chain).unplug();
    let err = b.read_joints().unwrap_err();
    let read = the_bus_fault(&mut b);
    assert!(
        read.starts_with(&format!("{LOST}Sync Read of indirect_data(224) ")),
        "{read}"
    );
    assert!(read.contains(&all_servos(&r)), "{read}");
    assert!(err.to_string().contains(LOST), "{err}");

    let (chain, mut b) = setup(&r);
    b.enable().unwrap();
    lock(&chain).unplug();
    command(&mut b, &goals, &mode).unwrap_err();
    let write = the_bus_fault(&mut b);
    assert!(
        write.starts_with(&format!(
            "{LOST}Sync Write of goal_position(116) {}writing failed",
            all_servos(&r)
        )),
        "{write}"
    );
    // A broadcast to every servo names none.
    let scan = b.bus_mut().scan().unwrap_err().to_string();
    assert!(
        scan.starts_with(&format!("{LOST}Ping for every servo (broadcast): ")),
        "{scan}"
    );
    eprintln!("unplugged:\n  read: {read}\n  write: {write}\n  scan: {scan}");
}

/// The adapter's other end closed: a real tty (the pty's slave, opened by path as a serial
/// device) hung up under the backend. A read then polls as hung up, while a write fails with a
/// plain "I/O error" in clearing the input; both are the same lost port.
#[cfg(unix)]
#[test]
fn a_closed_pseudo_terminal_is_the_same_port_lost_fault_on_a_read_and_on_a_write() {
    use emulator::PtyServer;
    use std::sync::{Arc, Mutex};
    let r = robot();
    let mode = all_grounded(r.n);
    let goals = vec![0.1; r.joint_count()];
    let open = || {
        let chain = Arc::new(Mutex::new(EmulatedChain::for_robot(&r)));
        let server = PtyServer::start(chain).unwrap();
        let mut b = DynamixelBackend::open(r.clone(), &server.path, options()).unwrap();
        b.enable().unwrap();
        (server, b)
    };

    let (mut server, mut b) = open();
    b.read_joints().unwrap();
    server.stop();
    b.read_joints().unwrap_err();
    let read = the_bus_fault(&mut b);
    assert!(
        read.starts_with(&format!("{LOST}Sync Read of indirect_data(224) ")),
        "{read}"
    );
    assert!(read.contains(&all_servos(&r)), "{read}");

    let (mut server, mut b) = open();
    command(&mut b, &goals, &mode).unwrap();
    server.stop();
    command(&mut b, &goals, &mode).unwrap_err();
    let write = the_bus_fault(&mut b);
    assert!(
        write.starts_with(&format!(
            "{LOST}Sync Write of goal_position(116) {}clearing the input failed",
            all_servos(&r)
        )),
        "{write}"
    );
    // A unicast exchange names its servo.
    let ping = b.bus_mut().ping(4).unwrap_err().to_string();
    assert!(
        ping.starts_with(&format!("{LOST}Ping for servo 4: ")),
        "{ping}"
    );
    eprintln!("closed pty:\n  read: {read}\n  write: {write}\n  ping: {ping}");
}

/// A goal far from the last one is approached at the joint's speed limit: each Sync Write moves
/// the Goal Position by at most `speed · t_s` (2.0 rad/s × 0.1 s by default), a small step
/// passes unchanged, and the backend reports what it sent.
#[test]
fn a_far_goal_is_approached_at_the_speed_limit() {
    let r = robot();
    let n = r.joint_count();
    let mode = all_grounded(r.n);
    let (chain, mut b) = setup(&r);
    b.enable().unwrap();
    let start = b.read_joints().unwrap().positions_rad;
    assert_eq!(Backend::sent_goals_rad(&b), Some(start.as_slice()));
    let mut goals = start.clone();
    goals[2] = start[2] + 1.0;
    goals[0] = start[0] + 0.05;
    let step_rad = 2.0 * 0.1;
    for i in 1..=7 {
        command(&mut b, &goals, &mode).unwrap();
        let want3 = (start[2] + step_rad * i as f64).min(goals[2]);
        let sent = Backend::sent_goals_rad(&b).unwrap().to_vec();
        assert!(
            (sent[2] - want3).abs() < 1e-12,
            "command {i}: {} vs {want3}",
            sent[2]
        );
        assert_eq!(sent[0], goals[0], "a small step passes");
        let c = lock(&chain);
        let reg = |k: usize| c.servo(r.servo_ids[k]).unwrap().register("goal_position");
        assert_eq!(
            reg(2),
            Some(i64::from(b.joint_to_ticks(3, want3))),
            "command {i}"
        );
        assert_eq!(reg(0), Some(i64::from(b.joint_to_ticks(1, goals[0]))));
    }
    assert_eq!(n, start.len());
}
