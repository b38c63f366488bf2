//! The example packets printed in the e-Manual (Protocol 2.0, "Instruction Details"), byte for
//! byte. Instruction examples use XM430-W210 servos; the Fast Sync Read example XC330-T288.

use super::*;

fn bytes(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap())
        .collect()
}

fn one_frame(wire: &[u8]) -> Frame {
    match decode(wire) {
        Decoded::Frame { frame, consumed } => {
            assert_eq!(consumed, wire.len());
            frame
        }
        other => panic!("{other:?}"),
    }
}

fn check_instruction(id: u8, instruction: Instruction, wire: &str) {
    let wire = bytes(wire);
    assert_eq!(hex(&instruction.to_packet(id).unwrap()), hex(&wire));
    let frame = one_frame(&wire);
    assert_eq!(frame.id, id);
    assert_eq!(Instruction::decode(&frame).unwrap(), instruction);
}

fn check_status(id: u8, params: &[u8], wire: &str) {
    let wire = bytes(wire);
    let status = Status {
        id,
        error: StatusByte(0),
        params: params.to_vec(),
    };
    assert_eq!(hex(&status.to_packet().unwrap()), hex(&wire));
    assert_eq!(Status::decode(&one_frame(&wire)).unwrap(), status);
}

const OK_STATUS_ID1: &str = "FF FF FD 00 01 04 00 55 00 A1 0C";

#[test]
fn ping() {
    check_instruction(1, Instruction::Ping, "FF FF FD 00 01 03 00 01 19 4E");
    // Model number 1030 (0x0406), firmware 38 (0x26).
    check_status(
        1,
        &[0x06, 0x04, 0x26],
        "FF FF FD 00 01 07 00 55 00 06 04 26 65 5D",
    );
}

#[test]
fn broadcast_ping() {
    check_instruction(
        BROADCAST_ID,
        Instruction::Ping,
        "FF FF FD 00 FE 03 00 01 31 42",
    );
    check_status(
        2,
        &[0x06, 0x04, 0x26],
        "FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D",
    );
}

#[test]
fn read() {
    check_instruction(
        1,
        Instruction::Read {
            address: 132,
            length: 4,
        },
        "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15",
    );
    check_status(
        1,
        &[0xA6, 0, 0, 0],
        "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0",
    );
}

#[test]
fn write() {
    check_instruction(
        1,
        Instruction::Write {
            address: 116,
            data: 512u32.to_le_bytes().to_vec(),
        },
        "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89",
    );
    check_status(1, &[], OK_STATUS_ID1);
}

#[test]
fn reg_write_and_action() {
    check_instruction(
        1,
        Instruction::RegWrite {
            address: 104,
            data: 200u32.to_le_bytes().to_vec(),
        },
        "FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E",
    );
    check_instruction(1, Instruction::Action, "FF FF FD 00 01 03 00 05 02 CE");
}

#[test]
fn factory_reset_and_reboot() {
    check_instruction(
        1,
        Instruction::FactoryReset {
            option: FactoryResetOption::ExceptId,
        },
        "FF FF FD 00 01 04 00 06 01 A1 E6",
    );
    check_instruction(1, Instruction::Reboot, "FF FF FD 00 01 03 00 08 2F 4E");
}

#[test]
fn sync_read() {
    check_instruction(
        BROADCAST_ID,
        Instruction::SyncRead {
            address: 132,
            length: 4,
            ids: vec![1, 2],
        },
        "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA",
    );
    check_status(
        1,
        &[0xA6, 0, 0, 0],
        "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0",
    );
    check_status(
        2,
        &[0x1F, 0x08, 0, 0],
        "FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE",
    );
}

#[test]
fn sync_write() {
    let goal150 = 150u32.to_le_bytes();
    let goal170 = 170u32.to_le_bytes();
    check_instruction(
        BROADCAST_ID,
        Instruction::sync_write(116, 4, [(1, &goal150[..]), (2, &goal170[..])]).unwrap(),
        "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87",
    );
}

#[test]
fn fast_sync_read() {
    check_instruction(
        BROADCAST_ID,
        Instruction::FastSyncRead {
            address: 132,
            length: 4,
            ids: vec![3, 7, 4],
        },
        "FF FF FD 00 FE 0A 00 8A 84 00 04 00 03 07 04 20 F2",
    );
    let wire = bytes(
        "FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08 00 07 1F 08 00 00 16 CA \
         00 04 FF 03 00 00 D1 9E",
    );
    let (p3, p7, p4) = (
        166u32.to_le_bytes(),
        2079u32.to_le_bytes(),
        1023u32.to_le_bytes(),
    );
    let parts = [
        FastSyncPart {
            error: StatusByte(0),
            id: 3,
            data: &p3,
        },
        FastSyncPart {
            error: StatusByte(0),
            id: 7,
            data: &p7,
        },
        FastSyncPart {
            error: StatusByte(0),
            id: 4,
            data: &p4,
        },
    ];
    let mut out = Vec::new();
    encode_fast_sync_status(&parts, &mut out).unwrap();
    assert_eq!(hex(&out), hex(&wire));
    let statuses = decode_fast_sync_status(&one_frame(&wire), 4).unwrap();
    let ids: Vec<u8> = statuses.iter().map(|s| s.id).collect();
    assert_eq!(ids, [3, 7, 4]);
    assert_eq!(statuses[1].params, p7);
}

#[test]
fn bulk_read() {
    check_instruction(
        BROADCAST_ID,
        Instruction::BulkRead {
            items: vec![
                BulkReadItem {
                    id: 1,
                    address: 144,
                    length: 2,
                },
                BulkReadItem {
                    id: 2,
                    address: 146,
                    length: 1,
                },
            ],
        },
        "FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05",
    );
    check_status(1, &[0x77, 0x00], "FF FF FD 00 01 06 00 55 00 77 00 C3 69");
    check_status(2, &[0x24], "FF FF FD 00 02 05 00 55 00 24 8B A9");
}

#[test]
fn bulk_write() {
    check_instruction(
        BROADCAST_ID,
        Instruction::BulkWrite {
            items: vec![
                BulkWriteItem {
                    id: 1,
                    address: 32,
                    data: vec![0xA0, 0x00],
                },
                BulkWriteItem {
                    id: 2,
                    address: 31,
                    data: vec![0x50],
                },
            ],
        },
        "FF FF FD 00 FE 10 00 93 01 20 00 02 00 A0 00 02 1F 00 01 00 50 B7 68",
    );
}

#[test]
fn status_error_byte() {
    let s = StatusByte(0x87);
    assert!(s.alert());
    assert_eq!(s.code(), Some(StatusErrorCode::AccessError));
    assert_eq!(StatusByte(0x80).code(), None);
    assert_eq!(
        StatusByte::new(false, Some(StatusErrorCode::DataLimitError)).0,
        6
    );
}

#[test]
fn stuffed_write_counts_stuffed_bytes_in_length() {
    // Writing FF FF FD 7F to address 0x0100: the parameters need one stuffing byte, so LENGTH is
    // 3 + 6 + 1 = 10 and the CRC covers the stuffed bytes.
    let w = Instruction::Write {
        address: 0x0100,
        data: vec![0xFF, 0xFF, 0xFD, 0x7F],
    };
    let wire = w.to_packet(1).unwrap();
    assert_eq!(&wire[5..7], &[10, 0]);
    assert_eq!(&wire[8..15], &[0x00, 0x01, 0xFF, 0xFF, 0xFD, 0xFD, 0x7F]);
    assert_eq!(Instruction::decode(&one_frame(&wire)).unwrap(), w);
}
