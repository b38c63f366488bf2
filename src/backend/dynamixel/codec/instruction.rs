//! Instruction packets of Protocol 2.0 (e-Manual Protocol 2.0, "Instruction Details").
//!
//! [`Instruction`] encodes and decodes the parameters of every instruction the backend, the CLI and
//! the emulator use; status packets are in [`super::status`].

use std::fmt;

use super::packet::{encode_frame, Frame, BROADCAST_ID};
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
