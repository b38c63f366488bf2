//! A pure Protocol 2.0 codec: no I/O, no clock (e-Manual Protocol 2.0).
//!
//! - [`crc`]: CRC-16 (polynomial 0x8005).
//! - [`packet`]: framing, byte stuffing, the stream parser [`FrameReader`].
//! - [`instruction`]: [`Instruction`] parameters.
//! - [`status`]: [`Status`] packets, the error byte, the Fast Sync Read status packet.

pub mod crc;
pub mod instruction;
pub mod packet;
pub mod status;

pub use instruction::{
    BulkReadItem, BulkWriteItem, FactoryResetOption, Instruction, InstructionCode,
};
pub use packet::{decode, encode_frame, Decoded, Frame, FrameReader, BROADCAST_ID, HEADER};
pub use status::{
    decode_fast_sync_status, encode_fast_sync_status, FastSyncPart, Status, StatusByte,
    StatusErrorCode,
};

/// Bytes as spaced upper-case hex (`FF FF FD 00 …`), the notation of the e-Manual and of
/// `serpens servo --dump-packets`.
pub fn hex(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len() * 3);
    for (i, b) in bytes.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        s.push_str(&format!("{b:02X}"));
    }
    s
}

#[cfg(test)]
mod emanual_tests;
#[cfg(test)]
mod property_tests;
