//! Instruction and status packets of Protocol 2.0 (e-Manual Protocol 2.0, "Instruction Details").
//!
//! [`Instruction`] encodes and decodes the parameters of every instruction the backend, the CLI and
//! the emulator use; [`Status`] is a status packet with its error byte ([`StatusByte`]).

use std::fmt;

use super::packet::{encode_frame, encode_frame_unstuffed, Frame, BROADCAST_ID};
use crate::backend::dynamixel::error::CodecError;

/// Instruction codes (e-Manual Protocol 2.0, "Instruction" table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum InstructionCode {
    Ping = 0x01,
    Read = 0x02,
    Write = 0x03,
    RegWrite = 0x04,
    Action = 0x05,
    FactoryReset = 0x06,
    Reboot = 0x08,
    Clear = 0x10,
    Status = 0x55,
    SyncRead = 0x82,
    SyncWrite = 0x83,
    FastSyncRead = 0x8A,
    BulkRead = 0x92,
    BulkWrite = 0x93,
}

impl InstructionCode {
    /// The code of an instruction byte, if known.
    pub fn from_u8(code: u8) -> Option<Self> {
        use InstructionCode::*;
        Some(match code {
            0x01 => Ping,
            0x02 => Read,
            0x03 => Write,
            0x04 => RegWrite,
            0x05 => Action,
            0x06 => FactoryReset,
            0x08 => Reboot,
            0x10 => Clear,
            0x55 => Status,
            0x82 => SyncRead,
            0x83 => SyncWrite,
            0x8A => FastSyncRead,
            0x92 => BulkRead,
            0x93 => BulkWrite,
            _ => return None,
        })
    }

    /// The e-Manual's name of the instruction.
    pub fn name(self) -> &'static str {
        use InstructionCode::*;
        match self {
            Ping => "Ping",
            Read => "Read",
            Write => "Write",
            RegWrite => "Reg Write",
            Action => "Action",
            FactoryReset => "Factory Reset",
            Reboot => "Reboot",
            Clear => "Clear",
            Status => "Status",
            SyncRead => "Sync Read",
            SyncWrite => "Sync Write",
            FastSyncRead => "Fast Sync Read",
            BulkRead => "Bulk Read",
            BulkWrite => "Bulk Write",
        }
    }
}

impl fmt::Display for InstructionCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Factory Reset option (e-Manual "Factory Reset", parameter 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FactoryResetOption {
    /// `0xFF`: reset everything.
    All,
    /// `0x01`: keep the id.
    ExceptId,
    /// `0x02`: keep the id and the baud rate.
    ExceptIdAndBaud,
}

impl FactoryResetOption {
    pub fn byte(self) -> u8 {
        match self {
            Self::All => 0xFF,
            Self::ExceptId => 0x01,
            Self::ExceptIdAndBaud => 0x02,
        }
    }

    pub fn from_byte(b: u8) -> Option<Self> {
        match b {
            0xFF => Some(Self::All),
            0x01 => Some(Self::ExceptId),
            0x02 => Some(Self::ExceptIdAndBaud),
            _ => None,
        }
    }
}

/// One servo's part of a Bulk Read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BulkReadItem {
    pub id: u8,
    pub address: u16,
    pub length: u16,
}

/// One servo's part of a Bulk Write.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BulkWriteItem {
    pub id: u8,
    pub address: u16,
    pub data: Vec<u8>,
}

/// An instruction with its parameters (unstuffed).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Instruction {
    Ping,
    Read {
        address: u16,
        length: u16,
    },
    Write {
        address: u16,
        data: Vec<u8>,
    },
    RegWrite {
        address: u16,
        data: Vec<u8>,
    },
    Action,
    FactoryReset {
        option: FactoryResetOption,
    },
    Reboot,
    SyncRead {
        address: u16,
        length: u16,
        ids: Vec<u8>,
    },
    /// `data` is packed as the wire has it: `id, byte 1 … byte length` for every servo.
    SyncWrite {
        address: u16,
        length: u16,
        data: Vec<u8>,
    },
    FastSyncRead {
        address: u16,
        length: u16,
        ids: Vec<u8>,
    },
    BulkRead {
        items: Vec<BulkReadItem>,
    },
    BulkWrite {
        items: Vec<BulkWriteItem>,
    },
}

fn le16(v: u16) -> [u8; 2] {
    v.to_le_bytes()
}

fn bad(instruction: InstructionCode, reason: impl Into<String>) -> CodecError {
    CodecError::BadParameters {
        instruction,
        reason: reason.into(),
    }
}

fn u16_at(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[i], p[i + 1]])
}

impl Instruction {
    /// A Sync Write from `(id, data)` pairs; every `data` must be `length` bytes long.
    pub fn sync_write<'a>(
        address: u16,
        length: u16,
        items: impl IntoIterator<Item = (u8, &'a [u8])>,
    ) -> Result<Self, CodecError> {
        let mut data = Vec::new();
        for (id, bytes) in items {
            if bytes.len() != usize::from(length) {
                return Err(bad(
                    InstructionCode::SyncWrite,
                    format!("id {id}: {} bytes, expected {length}", bytes.len()),
                ));
            }
            data.push(id);
            data.extend_from_slice(bytes);
        }
        Ok(Instruction::SyncWrite {
            address,
            length,
            data,
        })
    }

    /// `(id, data)` of every servo of a Sync Write.
    pub fn sync_write_items(data: &[u8], length: u16) -> impl Iterator<Item = (u8, &[u8])> {
        data.chunks_exact(usize::from(length) + 1)
            .map(|c| (c[0], &c[1..]))
    }

    pub fn code(&self) -> InstructionCode {
        use InstructionCode as C;
        match self {
            Instruction::Ping => C::Ping,
            Instruction::Read { .. } => C::Read,
            Instruction::Write { .. } => C::Write,
            Instruction::RegWrite { .. } => C::RegWrite,
            Instruction::Action => C::Action,
            Instruction::FactoryReset { .. } => C::FactoryReset,
            Instruction::Reboot => C::Reboot,
            Instruction::SyncRead { .. } => C::SyncRead,
            Instruction::SyncWrite { .. } => C::SyncWrite,
            Instruction::FastSyncRead { .. } => C::FastSyncRead,
            Instruction::BulkRead { .. } => C::BulkRead,
            Instruction::BulkWrite { .. } => C::BulkWrite,
        }
    }

    /// Appends the parameters (unstuffed) to `out`.
    pub fn write_params(&self, out: &mut Vec<u8>) {
        match self {
            Instruction::Ping | Instruction::Action | Instruction::Reboot => {}
            Instruction::Read { address, length } => {
                out.extend_from_slice(&le16(*address));
                out.extend_from_slice(&le16(*length));
            }
            Instruction::Write { address, data } | Instruction::RegWrite { address, data } => {
                out.extend_from_slice(&le16(*address));
                out.extend_from_slice(data);
            }
            Instruction::FactoryReset { option } => out.push(option.byte()),
            Instruction::SyncRead {
                address,
                length,
                ids,
            }
            | Instruction::FastSyncRead {
                address,
                length,
                ids,
            } => {
                out.extend_from_slice(&le16(*address));
                out.extend_from_slice(&le16(*length));
                out.extend_from_slice(ids);
            }
            Instruction::SyncWrite {
                address,
                length,
                data,
            } => {
                out.extend_from_slice(&le16(*address));
                out.extend_from_slice(&le16(*length));
                out.extend_from_slice(data);
            }
            Instruction::BulkRead { items } => {
                for it in items {
                    out.push(it.id);
                    out.extend_from_slice(&le16(it.address));
                    out.extend_from_slice(&le16(it.length));
                }
            }
            Instruction::BulkWrite { items } => {
                for it in items {
                    out.push(it.id);
                    out.extend_from_slice(&le16(it.address));
                    out.extend_from_slice(&le16(it.data.len() as u16));
                    out.extend_from_slice(&it.data);
                }
            }
        }
    }

    /// Appends the whole instruction packet for `id` to `out`.
    pub fn encode(&self, id: u8, out: &mut Vec<u8>) -> Result<(), CodecError> {
        let mut params = Vec::new();
        self.write_params(&mut params);
        encode_frame(id, self.code() as u8, &params, out)
    }

    /// The instruction packet for `id` as a new vector.
    pub fn to_packet(&self, id: u8) -> Result<Vec<u8>, CodecError> {
        let mut out = Vec::new();
        self.encode(id, &mut out)?;
        Ok(out)
    }

    /// Decodes the instruction of a received instruction packet.
    pub fn decode(frame: &Frame) -> Result<Self, CodecError> {
        use InstructionCode as C;
        let code =
            InstructionCode::from_u8(frame.instruction).ok_or(CodecError::UnknownInstruction {
                code: frame.instruction,
            })?;
        let p = frame.unstuffed_body();
        let need = |n: usize| {
            if p.len() < n {
                Err(bad(code, format!("{} parameter bytes, need {n}", p.len())))
            } else {
                Ok(())
            }
        };
        let exact = |n: usize| {
            if p.len() != n {
                Err(bad(
                    code,
                    format!("{} parameter bytes, expected {n}", p.len()),
                ))
            } else {
                Ok(())
            }
        };
        Ok(match code {
            C::Ping => Instruction::Ping,
            C::Action => Instruction::Action,
            C::Reboot => Instruction::Reboot,
            C::Read => {
                exact(4)?;
                Instruction::Read {
                    address: u16_at(&p, 0),
                    length: u16_at(&p, 2),
                }
            }
            C::Write | C::RegWrite => {
                need(3)?;
                let address = u16_at(&p, 0);
                let data = p[2..].to_vec();
                if code == C::Write {
                    Instruction::Write { address, data }
                } else {
                    Instruction::RegWrite { address, data }
                }
            }
            C::FactoryReset => {
                exact(1)?;
                let option = FactoryResetOption::from_byte(p[0])
                    .ok_or_else(|| bad(code, format!("option {:#04x}", p[0])))?;
                Instruction::FactoryReset { option }
            }
            C::SyncRead | C::FastSyncRead => {
                need(5)?;
                let (address, length, ids) = (u16_at(&p, 0), u16_at(&p, 2), p[4..].to_vec());
                if code == C::SyncRead {
                    Instruction::SyncRead {
                        address,
                        length,
                        ids,
                    }
                } else {
                    Instruction::FastSyncRead {
                        address,
                        length,
                        ids,
                    }
                }
            }
            C::SyncWrite => {
                need(4)?;
                let (address, length) = (u16_at(&p, 0), u16_at(&p, 2));
                let data = p[4..].to_vec();
                let chunk = usize::from(length) + 1;
                if length == 0 || data.is_empty() || data.len() % chunk != 0 {
                    return Err(bad(
                        code,
                        format!("{} data bytes for items of {chunk}", data.len()),
                    ));
                }
                Instruction::SyncWrite {
                    address,
                    length,
                    data,
                }
            }
            C::BulkRead => {
                if p.is_empty() || p.len() % 5 != 0 {
                    return Err(bad(code, format!("{} bytes for items of 5", p.len())));
                }
                let items = p
                    .chunks_exact(5)
                    .map(|c| BulkReadItem {
                        id: c[0],
                        address: u16_at(c, 1),
                        length: u16_at(c, 3),
                    })
                    .collect();
                Instruction::BulkRead { items }
            }
            C::BulkWrite => {
                let mut items = Vec::new();
                let mut i = 0;
                while i < p.len() {
                    if p.len() - i < 5 {
                        return Err(bad(code, "truncated item header"));
                    }
                    let (id, address) = (p[i], u16_at(&p, i + 1));
                    let n = usize::from(u16_at(&p, i + 3));
                    let start = i + 5;
                    let data = p
                        .get(start..start + n)
                        .ok_or_else(|| bad(code, format!("id {id}: {n} data bytes missing")))?;
                    items.push(BulkWriteItem {
                        id,
                        address,
                        data: data.to_vec(),
                    });
                    i = start + n;
                }
                if items.is_empty() {
                    return Err(bad(code, "no items"));
                }
                Instruction::BulkWrite { items }
            }
            C::Status | C::Clear => {
                return Err(CodecError::UnknownInstruction { code: code as u8 })
            }
        })
    }

    /// Does a servo answer this instruction sent to `id` with a status packet (at Status Return
    /// Level 2)? Broadcast answers only Ping, Sync Read, Fast Sync Read and Bulk Read (e-Manual
    /// "Packet ID", warning).
    pub fn expects_status(&self, id: u8) -> bool {
        match self {
            Instruction::SyncWrite { .. } | Instruction::BulkWrite { .. } => false,
            Instruction::Ping
            | Instruction::SyncRead { .. }
            | Instruction::FastSyncRead { .. }
            | Instruction::BulkRead { .. } => true,
            _ => id != BROADCAST_ID,
        }
    }
}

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
        return Err(bad(
            InstructionCode::FastSyncRead,
            format!("status body of {} bytes for blocks of {block}", body.len()),
        ));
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
