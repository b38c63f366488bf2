//! Fast Sync Read (one combined status packet for all servos) against the in-process emulator:
//! the bus reads what a Sync Read reads in one packet, a lost or corrupt packet fails every
//! servo and is read again, and the backend with `fast_sync_read` reads the same joints as
//! without it.

use std::path::Path;

use serpens::backend::dynamixel::bus::{fast_sync_status_len, Bus};
use serpens::backend::dynamixel::control_table::addr;
use serpens::backend::dynamixel::emulator::{
    self, lock, EmulatedChain, EmulatorPort, InjectedFault, StatusFault,
};
use serpens::backend::dynamixel::transport::{Transport, TransportOptions};
use serpens::backend::dynamixel::{DynamixelBackend, DynamixelOptions};
use serpens::backend::{Backend, Command};
use serpens::kinematics::mode::Mode;
use serpens::robot::Robot;

fn robot() -> Robot {
    Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/robots/paper_snake15.yaml"))
        .unwrap()
}

fn transport_options() -> TransportOptions {
    // The in-process emulator answers at once; a small margin keeps timeouts short.
    TransportOptions {
        margin_s: 0.003,
        ..TransportOptions::default()
    }
}

/// The paper robot's chain at a posture with a different angle on every joint.
fn posture(r: &Robot) -> Vec<f64> {
    (0..r.joint_count())
        .map(|k| 0.4 * (0.7 * k as f64 + 0.3).sin())
        .collect()
}

fn bus_on(chain: EmulatedChain) -> (emulator::SharedChain, Bus<EmulatorPort>) {
    let (shared, port) = emulator::in_process(chain);
    (shared, Bus::new(Transport::new(port, transport_options())))
}

#[test]
fn one_combined_packet_reads_what_a_sync_read_reads() {
    let r = robot();
    let (_chain, mut bus) = bus_on(EmulatedChain::for_robot_at(&r, &posture(&r)));
    let ids = r.servo_ids.clone();
    let slow = bus.sync_read(addr::PRESENT_POSITION, 4, &ids);
    let before = bus.transport().stats().received_packets;
    let fast = bus.fast_sync_read(addr::PRESENT_POSITION, 4, &ids);
    let received = bus.transport().stats().received_packets - before;
    assert_eq!(received, 1, "one status packet for {} servos", ids.len());
    let slow: Vec<Vec<u8>> = slow.into_iter().map(Result::unwrap).collect();
    let fast: Vec<Vec<u8>> = fast.into_iter().map(Result::unwrap).collect();
    assert_eq!(fast, slow);
    // Every servo at its own position: the parts are matched to their ids.
    let mut distinct = slow.clone();
    distinct.sort();
    distinct.dedup();
    assert!(distinct.len() > 20, "{distinct:?}");
    // In another order of ids, the results follow that order.
    let reversed: Vec<u8> = ids.iter().rev().copied().collect();
    let back: Vec<Vec<u8>> = bus
        .fast_sync_read(addr::PRESENT_POSITION, 4, &reversed)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(back, slow.iter().rev().cloned().collect::<Vec<_>>());
    // 29 servos × 10 bytes: 414 bytes instead of 29 × 21.
    assert_eq!(fast_sync_status_len(29, 10), 414);
}

#[test]
fn a_missing_servo_or_a_corrupt_packet_fails_every_servo_and_a_retry_recovers() {
    let r = robot();
    let ids = r.servo_ids.clone();
    // A servo that does not answer: no combined packet at all (the servos build it together).
    let mut chain = EmulatedChain::for_robot(&r);
    chain.remove(ids[5]);
    let (_c, mut bus) = bus_on(chain);
    let fast = bus.fast_sync_read(addr::PRESENT_POSITION, 4, &ids);
    assert!(
        fast.iter().all(|x| matches!(x, Err(e) if e.is_timeout())),
        "{fast:?}"
    );
    // A Sync Read loses that servo only.
    let slow = bus.sync_read(addr::PRESENT_POSITION, 4, &ids);
    assert_eq!(slow.iter().filter(|x| x.is_err()).count(), 1);

    // One corrupted combined packet (the fault is on the packet's first servo, who sends it):
    // a CRC error for every servo, then read again and fine.
    let (chain, mut bus) = bus_on(EmulatedChain::for_robot_at(&r, &posture(&r)));
    lock(&chain).inject(InjectedFault::Status {
        id: ids[0],
        fault: StatusFault::Corrupt,
        count: Some(1),
    });
    let fast = bus.fast_sync_read(addr::PRESENT_POSITION, 4, &ids);
    assert!(
        fast.iter().all(|x| matches!(x, Err(e) if e.is_crc())),
        "{fast:?}"
    );
    lock(&chain).inject(InjectedFault::Status {
        id: ids[0],
        fault: StatusFault::Corrupt,
        count: Some(1),
    });
    let retried = bus.sync_read_retrying_with(true, addr::PRESENT_POSITION, 4, &ids);
    assert!(retried.iter().all(Result::is_ok), "{retried:?}");
}

#[test]
fn the_backend_reads_the_same_joints_with_fast_sync_read() {
    let r = robot();
    let start = posture(&r);
    let mut readings = Vec::new();
    for fast in [false, true] {
        let (chain, port) = emulator::in_process(EmulatedChain::for_robot_at(&r, &start));
        let options = DynamixelOptions {
            transport: transport_options(),
            fast_sync_read: fast,
            ..DynamixelOptions::default()
        };
        assert!(
            !DynamixelOptions::default().fast_sync_read,
            "off by default"
        );
        let mut b = DynamixelBackend::new(r.clone(), port, options).unwrap();
        b.enable().unwrap();
        let mode = Mode::parse_for(&"G".repeat(r.n), r.n).unwrap();
        let goals: Vec<f64> = start.iter().map(|q| q + 0.02).collect();
        let mut run = Vec::new();
        for _ in 0..5 {
            let before = b.bus().transport().stats().received_packets;
            let reading = b.read_joints().unwrap();
            let received = b.bus().transport().stats().received_packets - before;
            assert_eq!(received, if fast { 1 } else { r.servo_ids.len() as u64 });
            run.push(reading);
            b.command(Command {
                goals_rad: &goals,
                mode: &mode,
            })
            .unwrap();
            lock(&chain).step(0.05);
        }
        readings.push(run);
    }
    assert_eq!(readings[0], readings[1]);
    assert!(
        readings[0][4].positions_rad != readings[0][0].positions_rad,
        "the joints moved"
    );
}
