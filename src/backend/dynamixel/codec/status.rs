//! Status packets of Protocol 2.0: the error byte (alert bit and error number) and the combined
//! Fast Sync Read status packet (e-Manual Protocol 2.0, "Status Packet", "Fast Sync Read (0x8A)").

use std::fmt;

use super::instruction::InstructionCode;
use super::packet::{encode_frame, encode_frame_unstuffed, Frame, BROADCAST_ID};
use crate::backend::dynamixel::error::CodecError;

/// Error numbers of the status packet's error byte (e-Manual Protocol 2.0, "Error").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StatusErrorCode {
    ResultFail = 1,
    InstructionError = 2,
    CrcError = 3,
    DataRangeError = 4,
    DataLengthError = 5,
    DataLimitError = 6,
    AccessError = 7,
}

impl StatusErrorCode {
    pub fn from_number(n: u8) -> Option<Self> {
        use StatusErrorCode::*;
        Some(match n {
            1 => ResultFail,
            2 => InstructionError,
            3 => CrcError,
            4 => DataRangeError,
            5 => DataLengthError,
            6 => DataLimitError,
            7 => AccessError,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        use StatusErrorCode::*;
        match self {
            ResultFail => "Result Fail",
            InstructionError => "Instruction Error",
            CrcError => "CRC Error",
            DataRangeError => "Data Range Error",
            DataLengthError => "Data Length Error",
            DataLimitError => "Data Limit Error",
            AccessError => "Access Error",
        }
    }
}

impl fmt::Display for StatusErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({:#04x})", self.name(), *self as u8)
    }
}

/// The error byte of a status packet: bit 7 is the alert bit (a hardware error is latched, see
/// Hardware Error Status(70)), bits 0–6 the error number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StatusByte(pub u8);

impl StatusByte {
    pub const ALERT: u8 = 0x80;

    pub fn new(alert: bool, code: Option<StatusErrorCode>) -> Self {
        StatusByte(if alert { Self::ALERT } else { 0 } | code.map_or(0, |c| c as u8))
    }

    pub fn alert(self) -> bool {
        self.0 & Self::ALERT != 0
    }

    /// The raw error number (0: none).
    pub fn number(self) -> u8 {
        self.0 & 0x7F
    }

    /// The error number as a known code (`None` for 0 and for numbers the e-Manual does not list).
    pub fn code(self) -> Option<StatusErrorCode> {
        StatusErrorCode::from_number(self.number())
    }
}

/// A status packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status {
    pub id: u8,
    pub error: StatusByte,
    pub params: Vec<u8>,
}

impl Status {
    /// Appends the status packet to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) -> Result<(), CodecError> {
        let mut body = Vec::with_capacity(1 + self.params.len());
        body.push(self.error.0);
        body.extend_from_slice(&self.params);
        encode_frame(self.id, InstructionCode::Status as u8, &body, out)
    }

    pub fn to_packet(&self) -> Result<Vec<u8>, CodecError> {
        let mut out = Vec::new();
        self.encode(&mut out)?;
        Ok(out)
    }

    /// Decodes a status packet.
    pub fn decode(frame: &Frame) -> Result<Self, CodecError> {
        if frame.instruction != InstructionCode::Status as u8 {
            return Err(CodecError::NotStatus {
                code: frame.instruction,
            });
        }
        let body = frame.unstuffed_body();
        let (&error, params) = body.split_first().ok_or(CodecError::BadLength {
            length: super::packet::MIN_LENGTH,
        })?;
        Ok(Status {
            id: frame.id,
            error: StatusByte(error),
            params: params.to_vec(),
        })
    }
}

/// One servo's part of a Fast Sync Read status packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FastSyncPart<'a> {
    pub error: StatusByte,
    pub id: u8,
    pub data: &'a [u8],
}

/// Encodes the single Fast Sync Read status packet of a chain (e-Manual "Fast Sync Read (0x8A)"):
/// id 0xFE, then for every servo `ERR, ID, data…` followed by the running CRC of the packet so far,
/// the last servo's CRC being the packet CRC. Not stuffed.
pub fn encode_fast_sync_status(
    parts: &[FastSyncPart<'_>],
    out: &mut Vec<u8>,
) -> Result<(), CodecError> {
    // Build the body with placeholder CRCs, then fill them with the running CRC.
    let start = out.len();
    let mut body = Vec::new();
    let mut crc_slots = Vec::new();
    for (k, part) in parts.iter().enumerate() {
        body.push(part.error.0);
        body.push(part.id);
        body.extend_from_slice(part.data);
        if k + 1 < parts.len() {
            crc_slots.push(body.len());
            body.extend_from_slice(&[0, 0]);
        }
    }
    encode_frame_unstuffed(BROADCAST_ID, InstructionCode::Status as u8, &body, out)?;
    let body_start = start + super::packet::PREFIX_LEN;
    for slot in crc_slots {
        let at = body_start + slot;
        let crc = super::crc::crc16(&out[start..at]);
        out[at..at + 2].copy_from_slice(&crc.to_le_bytes());
    }
    // The packet CRC covers the filled-in intermediate CRCs.
    let end = out.len();
    let crc = super::crc::crc16(&out[start..end - 2]);
    out[end - 2..].copy_from_slice(&crc.to_le_bytes());
    Ok(())
}

/// Splits a Fast Sync Read status packet into per-servo statuses (`length` data bytes each).
/// The intermediate CRCs are not checked; the packet CRC was (e-Manual: "You can let the main
/// controller check CRC only at the end of Status Packet").
pub fn decode_fast_sync_status(frame: &Frame, length: u16) -> Result<Vec<Status>, CodecError> {
    if frame.instruction != InstructionCode::Status as u8 {
        return Err(CodecError::NotStatus {
            code: frame.instruction,
        });
    }
    let block = usize::from(length) + 2;
    let body = &frame.body;
    if body.len() < block || (body.len() + 2) % (block + 2) != 0 {
        return Err(CodecError::BadParameters {
            instruction: InstructionCode::FastSyncRead,
            reason: format!("status body of {} bytes for blocks of {block}", body.len()),
        });
    }
    Ok(body
        .chunks(block + 2)
        .map(|c| Status {
            id: c[1],
            error: StatusByte(c[0]),
            params: c[2..block].to_vec(),
        })
        .collect())
}
