use proptest::prelude::*;

use super::*;
use crate::backend::dynamixel::codec::packet::encode_frame_unstuffed;
use crate::backend::dynamixel::codec::{decode, Decoded, Instruction, Status, StatusErrorCode};
use crate::backend::dynamixel::control_table::addr;

fn answers(chain: &mut EmulatedChain, bytes: &[u8]) -> Vec<Status> {
    chain
        .receive(bytes)
        .iter()
        .filter_map(|e| match decode(&e.bytes) {
            Decoded::Frame { frame, .. } => Status::decode(&frame).ok(),
            _ => None,
        })
        .collect()
}

#[test]
fn ping_reports_the_xm540_model() {
    let mut chain = EmulatedChain::new(&[1, 2], 1_000_000);
    let s = answers(&mut chain, &Instruction::Ping.to_packet(2).unwrap());
    assert_eq!(s.len(), 1);
    assert_eq!(
        (s[0].id, s[0].params[..2].to_vec()),
        (2, 1120u16.to_le_bytes().to_vec())
    );
    let all = answers(&mut chain, &Instruction::Ping.to_packet(0xFE).unwrap());
    assert_eq!(all.iter().map(|s| s.id).collect::<Vec<_>>(), [1, 2]);
}

#[test]
fn unstuffed_packet_is_answered_as_a_servo_would_and_the_next_packet_still_works() {
    let mut chain = EmulatedChain::new(&[1], 1_000_000);
    // A Write of FF FF FD FD to Goal Position sent without stuffing: the servo removes the
    // "stuffing" FD, sees 3 data bytes for a 4-byte register and answers Data Length Error.
    let mut bytes = vec![0x13, 0x37];
    encode_frame_unstuffed(1, 0x03, &[116, 0, 0xFF, 0xFF, 0xFD, 0xFD], &mut bytes).unwrap();
    bytes.extend(Instruction::Ping.to_packet(1).unwrap());
    let s = answers(&mut chain, &bytes);
    assert_eq!(s.len(), 2);
    assert_eq!(s[0].error.code(), Some(StatusErrorCode::DataLengthError));
    assert_eq!(s[1].params.len(), 3);
}

#[test]
fn reg_write_waits_for_action() {
    let mut chain = EmulatedChain::new(&[1], 1_000_000);
    let goal = 3000i32.to_le_bytes().to_vec();
    let reg = Instruction::RegWrite {
        address: addr::GOAL_POSITION,
        data: goal,
    };
    answers(&mut chain, &reg.to_packet(1).unwrap());
    assert_eq!(
        chain.servo(1).unwrap().register("registered_instruction"),
        Some(1)
    );
    assert_ne!(
        chain.servo(1).unwrap().register("goal_position"),
        Some(3000)
    );
    chain.receive(&Instruction::Action.to_packet(0xFE).unwrap());
    assert_eq!(
        chain.servo(1).unwrap().register("goal_position"),
        Some(3000)
    );
    let s = answers(&mut chain, &Instruction::Action.to_packet(1).unwrap());
    assert_eq!(s[0].error.code(), Some(StatusErrorCode::InstructionError));
}

#[test]
fn watchdog_stops_a_servo_when_the_host_is_silent() {
    let mut chain = EmulatedChain::new(&[1], 1_000_000);
    for (a, v) in [(addr::BUS_WATCHDOG, 5u8), (addr::TORQUE_ENABLE, 1)] {
        chain.receive(
            &Instruction::Write {
                address: a,
                data: vec![v],
            }
            .to_packet(1)
            .unwrap(),
        );
    }
    let goal = Instruction::Write {
        address: addr::GOAL_POSITION,
        data: 4000i32.to_le_bytes().to_vec(),
    };
    chain.receive(&goal.to_packet(1).unwrap());
    chain.step(0.05); // within 100 ms: still moving
    assert_eq!(chain.servo(1).unwrap().register("bus_watchdog"), Some(5));
    chain.step(0.06);
    let s = chain.servo(1).unwrap();
    assert_eq!(s.register("bus_watchdog"), Some(-1));
    let stopped_at = s.register("present_position");
    assert_eq!(s.register("goal_position"), stopped_at);
    let r = answers(&mut chain, &goal.to_packet(1).unwrap());
    assert_eq!(r[0].error.code(), Some(StatusErrorCode::DataRangeError));
}

#[test]
fn status_return_level_zero_answers_ping_only() {
    let mut chain = EmulatedChain::new(&[1], 1_000_000);
    let w = Instruction::Write {
        address: addr::STATUS_RETURN_LEVEL,
        data: vec![0],
    };
    assert_eq!(answers(&mut chain, &w.to_packet(1).unwrap()).len(), 0);
    let read = Instruction::Read {
        address: 132,
        length: 4,
    };
    assert_eq!(answers(&mut chain, &read.to_packet(1).unwrap()).len(), 0);
    assert_eq!(
        answers(&mut chain, &Instruction::Ping.to_packet(1).unwrap()).len(),
        1
    );
}

#[test]
fn injected_faults_apply_to_the_next_status_packets() {
    let mut chain = EmulatedChain::new(&[1], 1_000_000);
    chain.inject(InjectedFault::Status {
        id: 1,
        fault: StatusFault::Corrupt,
        count: Some(1),
    });
    let ping = Instruction::Ping.to_packet(1).unwrap();
    let e = chain.receive(&ping);
    assert!(matches!(decode(&e[0].bytes), Decoded::Invalid { .. }));
    assert_eq!(answers(&mut chain, &ping).len(), 1);
    chain.inject(InjectedFault::Vanish { id: 1, at_s: 0.5 });
    chain.step(0.6);
    assert!(chain.receive(&ping).is_empty());
}

proptest! {
    #[test]
    fn any_bytes_are_handled_without_panicking(
        chunks in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..64), 0..8)
    ) {
        let mut chain = EmulatedChain::new(&[1, 2, 3], 1_000_000);
        for c in &chunks {
            let _ = chain.receive(c);
            chain.step(0.01);
        }
        chain.drop_partial_packet();
        // The chain still answers afterwards.
        let s = answers(&mut chain, &Instruction::Ping.to_packet(2).unwrap());
        prop_assert!(s.iter().any(|s| s.id == 2));
    }
}
