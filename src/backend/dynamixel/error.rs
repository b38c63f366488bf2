//! Errors of the Dynamixel backend, kept apart by where they arise (style: codec, transport and
//! servo-reported errors are separate types):
//!
//! - [`CodecError`]: a packet is malformed (header, LENGTH, CRC, parameters).
//! - [`TransportError`]: the port timed out, disappeared, or failed.
//! - [`ServoError`]: the servo answered and reported a problem, in its status error byte
//!   (e-Manual Protocol 2.0, "Error") or in Hardware Error Status(70) (XM540-W270 e-Manual,
//!   "Shutdown(63)" bits).
//! - [`BusError`]: one of the above with the servo id and instruction it concerns, or a lost
//!   port with every servo the packet was for.
//! - [`GoalError`]: a goal the backend refuses to convert and send.

use std::fmt;

use thiserror::Error;

use super::codec::{InstructionCode, StatusErrorCode};

/// A malformed packet.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CodecError {
    #[error("bad header: reserved byte {found:#04x} after FF FF FD (expected 0x00)")]
    BadReserved { found: u8 },
    #[error("bad packet id {id:#04x} (0xFD and 0xFF are never used)")]
    BadId { id: u8 },
    #[error("bad LENGTH {length}")]
    BadLength { length: usize },
    #[error(
        "CRC mismatch in packet of id {id}: computed {computed:#06x}, received {received:#06x}"
    )]
    BadCrc {
        id: u8,
        computed: u16,
        received: u16,
    },
    #[error("unknown instruction {code:#04x}")]
    UnknownInstruction { code: u8 },
    #[error("not a status packet (instruction {code:#04x})")]
    NotStatus { code: u8 },
    #[error("{instruction} parameters: {reason}")]
    BadParameters {
        instruction: InstructionCode,
        reason: String,
    },
    #[error("packet too long: LENGTH would be {length}")]
    TooLong { length: usize },
}

/// A failure of the serial link itself.
#[derive(Debug, Error)]
pub enum TransportError {
    #[error(
        "no status packet within {waited_ms:.1} ms (expected {expected_bytes} bytes at {baud} bit/s, \
         {received_bytes} bytes received)"
    )]
    Timeout {
        waited_ms: f64,
        expected_bytes: usize,
        received_bytes: usize,
        baud: u32,
    },
    /// The port stopped working: the USB adapter was unplugged, the pseudo-terminal closed, the
    /// device removed. Every call on the port fails from now on.
    #[error("port lost: {op} failed with `{cause}`")]
    PortLost { op: PortOp, cause: String },
    #[error("cannot open {port}: {message}")]
    Open { port: String, message: String },
    #[error("port I/O: {0}")]
    Io(#[from] std::io::Error),
}

/// What the host was doing with the port when it found it lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortOp {
    ClearInput,
    Write,
    Flush,
    SetTimeout,
    Read,
}

impl fmt::Display for PortOp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PortOp::ClearInput => "clearing the input",
            PortOp::Write => "writing",
            PortOp::Flush => "flushing",
            PortOp::SetTimeout => "setting the read timeout",
            PortOp::Read => "reading",
        })
    }
}

/// The bits of Hardware Error Status(70) (XM540-W270 e-Manual, "Shutdown(63)" table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HardwareErrors(pub u8);

impl HardwareErrors {
    pub const INPUT_VOLTAGE: u8 = 1 << 0;
    pub const OVERHEATING: u8 = 1 << 2;
    pub const MOTOR_ENCODER: u8 = 1 << 3;
    pub const ELECTRICAL_SHOCK: u8 = 1 << 4;
    pub const OVERLOAD: u8 = 1 << 5;

    const NAMES: [(u8, &'static str); 5] = [
        (Self::INPUT_VOLTAGE, "input voltage error"),
        (Self::OVERHEATING, "overheating error"),
        (Self::MOTOR_ENCODER, "motor encoder error"),
        (Self::ELECTRICAL_SHOCK, "electrical shock error"),
        (Self::OVERLOAD, "overload error"),
    ];

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    pub fn contains(self, bit: u8) -> bool {
        self.0 & bit != 0
    }
}

impl fmt::Display for HardwareErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        let known = Self::NAMES.iter().fold(0, |m, (b, _)| m | b);
        for (bit, name) in Self::NAMES {
            if self.0 & bit != 0 {
                if !first {
                    f.write_str(", ")?;
                }
                f.write_str(name)?;
                first = false;
            }
        }
        if self.0 & !known != 0 {
            if !first {
                f.write_str(", ")?;
            }
            write!(f, "unknown bits {:#04x}", self.0 & !known)?;
            first = false;
        }
        if first {
            f.write_str("no error")?;
        }
        write!(f, " (Hardware Error Status {:#04x})", self.0)
    }
}

/// What a servo reports about itself.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ServoError {
    #[error("{0}")]
    Status(StatusErrorCode),
    #[error("undocumented status error number {0}")]
    UnknownStatus(u8),
    #[error("{0}")]
    Hardware(HardwareErrors),
}

/// An error of one exchange with one servo: what went wrong, with the servo id and instruction.
/// For broadcast instructions (Sync Read, …) `id` is the servo whose part failed.
#[derive(Debug, Error)]
pub enum BusError {
    #[error("servo {id}, {instruction}: {source}")]
    Codec {
        id: u8,
        instruction: InstructionCode,
        source: CodecError,
    },
    #[error("servo {id}, {instruction}: {source}")]
    Transport {
        id: u8,
        instruction: InstructionCode,
        source: TransportError,
    },
    #[error("servo {id}, {instruction}: servo reports {source}")]
    Servo {
        id: u8,
        instruction: InstructionCode,
        source: ServoError,
    },
    #[error("servo {id}, {instruction}: unexpected reply: {detail}")]
    Unexpected {
        id: u8,
        instruction: InstructionCode,
        detail: String,
    },
    /// The port was lost during an exchange. `sent` says what the packet was (instruction and
    /// register), `ids` every servo it was for (empty for a broadcast to all servos). The one
    /// wording of a lost port, whichever call noticed it.
    #[error(
        "port lost (adapter unplugged or port closed) during {sent} for {}: {op} failed with \
         `{cause}`",
        servo_list(ids)
    )]
    PortLost {
        instruction: InstructionCode,
        sent: String,
        ids: Vec<u8>,
        op: PortOp,
        cause: String,
    },
}

fn servo_list(ids: &[u8]) -> String {
    match ids {
        [] => "every servo (broadcast)".into(),
        [id] => format!("servo {id}"),
        _ => {
            let ids: Vec<String> = ids.iter().map(u8::to_string).collect();
            format!("servos {}", ids.join(", "))
        }
    }
}

impl BusError {
    /// The servo id the error concerns.
    pub fn id(&self) -> u8 {
        match self {
            BusError::Codec { id, .. }
            | BusError::Transport { id, .. }
            | BusError::Servo { id, .. }
            | BusError::Unexpected { id, .. } => *id,
            BusError::PortLost { ids, .. } => {
                ids.first().copied().unwrap_or(super::codec::BROADCAST_ID)
            }
        }
    }

    /// Is this a timeout (no answer)?
    pub fn is_timeout(&self) -> bool {
        matches!(
            self,
            BusError::Transport {
                source: TransportError::Timeout { .. },
                ..
            }
        )
    }

    /// Is this a CRC mismatch?
    pub fn is_crc(&self) -> bool {
        matches!(
            self,
            BusError::Codec {
                source: CodecError::BadCrc { .. },
                ..
            }
        )
    }

    /// Is the port lost (unplugged adapter, closed pty)?
    pub fn is_port_lost(&self) -> bool {
        matches!(self, BusError::PortLost { .. })
    }
}

/// A goal the backend refuses to send.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GoalError {
    /// NaN or ±inf: converting it would send a made-up position (a NaN cast to ticks is 0).
    #[error("goal {goal_rad} rad of joint {joint} (servo {id}) is not finite; nothing was sent")]
    NotFinite { joint: usize, id: u8, goal_rad: f64 },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hardware_errors_name_their_bits() {
        let e = HardwareErrors(HardwareErrors::OVERHEATING | HardwareErrors::OVERLOAD);
        assert_eq!(
            e.to_string(),
            "overheating error, overload error (Hardware Error Status 0x24)"
        );
    }

    #[test]
    fn bus_error_names_id_and_instruction() {
        let e = BusError::Servo {
            id: 7,
            instruction: InstructionCode::Write,
            source: ServoError::Status(StatusErrorCode::AccessError),
        };
        assert_eq!(
            e.to_string(),
            "servo 7, Write: servo reports Access Error (0x07)"
        );
    }
}
