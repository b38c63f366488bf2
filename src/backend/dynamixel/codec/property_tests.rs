//! Property tests of the codec: round trips with payloads that need stuffing, and a parser that
//! takes any byte string without panicking.

use proptest::prelude::*;

use super::packet::{unstuff, FrameReader};
use super::*;

fn payload() -> impl Strategy<Value = Vec<u8>> {
    // Bias towards 0xFF/0xFD so that stuffing patterns are common.
    proptest::collection::vec(
        prop_oneof![Just(0xFFu8), Just(0xFDu8), Just(0x00u8), any::<u8>()],
        0..64,
    )
}

proptest! {
    #[test]
    fn write_round_trips(id in 0u8..=252, address in any::<u16>(), mut data in payload()) {
        data.push(1); // Write needs at least one data byte.
        let w = Instruction::Write { address, data };
        let wire = w.to_packet(id).unwrap();
        match decode(&wire) {
            Decoded::Frame { frame, consumed } => {
                prop_assert_eq!(consumed, wire.len());
                prop_assert_eq!(frame.id, id);
                prop_assert_eq!(Instruction::decode(&frame).unwrap(), w);
            }
            other => prop_assert!(false, "{:?}", other),
        }
    }

    #[test]
    fn status_round_trips_in_a_stream(
        id in 0u8..=252, error in any::<u8>(), params in payload(), garbage in payload()
    ) {
        let status = Status { id, error: StatusByte(error), params };
        let mut reader = FrameReader::new();
        // Garbage must not end in a partial header that swallows the packet's first bytes.
        reader.push(&garbage);
        reader.push(&[0x00]);
        reader.push(&status.to_packet().unwrap());
        // As the transport does at its deadline: a partial packet whose (garbage) LENGTH runs
        // past the end of the stream is abandoned and the search goes on behind its header.
        let mut found = None;
        loop {
            while let Some(r) = reader.next_frame() {
                if let Ok(frame) = r {
                    if let Ok(s) = Status::decode(&frame) {
                        if s == status { found = Some(s); }
                    }
                }
            }
            if !reader.abandon_partial() { break; }
        }
        prop_assert!(found.is_some());
    }

    #[test]
    fn encoded_packets_contain_no_inner_header(id in 0u8..=252, data in payload()) {
        let mut wire = Vec::new();
        encode_frame(id, 0x03, &data, &mut wire).unwrap();
        // After the leading header, FF FF FD appears only as the stuffed FF FF FD FD.
        let body = &wire[8..wire.len() - 2];
        for (i, w) in body.windows(3).enumerate() {
            if w == [0xFF, 0xFF, 0xFD] {
                prop_assert_eq!(body.get(i + 3), Some(&0xFD));
            }
        }
        prop_assert_eq!(unstuff(body), data);
    }

    #[test]
    fn parser_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let _ = decode(&bytes);
        let mut reader = FrameReader::new();
        for chunk in bytes.chunks(7) {
            reader.push(chunk);
            while let Some(r) = reader.next_frame() {
                if let Ok(frame) = r {
                    let _ = Instruction::decode(&frame);
                    let _ = Status::decode(&frame);
                    let _ = decode_fast_sync_status(&frame, 4);
                }
            }
            reader.abandon_partial();
        }
    }
}
