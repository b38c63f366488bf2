//! One exchange at a time with the servos of a chain: ping, read, write, sync read/write, reboot,
//! with status checking and retries where they are safe.
//!
//! Retry policy: reads and pings are retried up to [`Bus::read_retries`] times (reading twice has
//! no effect on the servo); writes are never retried — a lost status does not mean the write was
//! lost, and writing a goal twice late is worse than reporting the failure.

use super::codec::packet::OVERHEAD;
use super::codec::{
    decode_fast_sync_status, FactoryResetOption, Frame, Instruction, InstructionCode, Status,
    BROADCAST_ID,
};
use super::control_table::{self as ct, addr};
use super::error::{BusError, CodecError, ServoError, TransportError};
use super::transport::{Port, ReceiveError, Transport};

/// Status packet size for `params` parameter bytes (framing + error byte).
pub fn status_len(params: usize) -> usize {
    OVERHEAD + 1 + params
}

/// What a Ping answers (e-Manual "Ping": model number, firmware version).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PingInfo {
    pub id: u8,
    pub model: u16,
    pub firmware: u8,
}

/// A chain of servos behind one transport.
pub struct Bus<P: Port> {
    transport: Transport<P>,
    /// How often a read or ping is repeated after a timeout or CRC error; default 1.
    pub read_retries: u32,
    alerts: Vec<u8>,
    tx: Vec<u8>,
}

fn context(id: u8, instruction: &Instruction, e: ReceiveError) -> BusError {
    match e {
        ReceiveError::Codec(source) => BusError::Codec {
            id,
            instruction: instruction.code(),
            source,
        },
        ReceiveError::Transport(source) => transport_error(id, instruction, source),
    }
}

/// A transport error of an exchange of `instruction` sent to `id`: a lost port names what was
/// sent and every servo it was for ([`BusError::PortLost`]).
fn transport_error(id: u8, instruction: &Instruction, source: TransportError) -> BusError {
    match source {
        TransportError::PortLost { op, cause } => BusError::PortLost {
            instruction: instruction.code(),
            sent: sent_what(instruction),
            ids: addressed_ids(id, instruction),
            op,
            cause,
        },
        source => BusError::Transport {
            id,
            instruction: instruction.code(),
            source,
        },
    }
}

/// The instruction and the register it reads or writes: "Sync Write of goal_position(116)".
fn sent_what(instruction: &Instruction) -> String {
    let code = instruction.code();
    let address = match instruction {
        Instruction::Read { address, .. }
        | Instruction::Write { address, .. }
        | Instruction::RegWrite { address, .. }
        | Instruction::SyncRead { address, .. }
        | Instruction::SyncWrite { address, .. }
        | Instruction::FastSyncRead { address, .. } => *address,
        _ => return code.to_string(),
    };
    match ct::item_at(address) {
        Some(r) => format!("{code} of {}({address})", r.name),
        None => format!("{code} at address {address}"),
    }
}

/// The servos a packet to `id` is for: `id` itself, the ids listed by a broadcast Sync/Bulk
/// instruction, or none (a broadcast to every servo).
fn addressed_ids(id: u8, instruction: &Instruction) -> Vec<u8> {
    match instruction {
        Instruction::SyncRead { ids, .. } | Instruction::FastSyncRead { ids, .. } => ids.clone(),
        Instruction::SyncWrite { length, data, .. } => Instruction::sync_write_items(data, *length)
            .map(|(id, _)| id)
            .collect(),
        Instruction::BulkRead { items } => items.iter().map(|i| i.id).collect(),
        Instruction::BulkWrite { items } => items.iter().map(|i| i.id).collect(),
        _ if id == BROADCAST_ID => Vec::new(),
        _ => vec![id],
    }
}

impl<P: Port> Bus<P> {
    pub fn new(transport: Transport<P>) -> Self {
        Bus {
            transport,
            read_retries: 1,
            alerts: Vec::new(),
            tx: Vec::with_capacity(256),
        }
    }

    pub fn transport(&self) -> &Transport<P> {
        &self.transport
    }

    pub fn transport_mut(&mut self) -> &mut Transport<P> {
        &mut self.transport
    }

    /// Ids whose status packets had the alert bit set since the last call (a hardware error is
    /// latched in Hardware Error Status(70)).
    pub fn take_alerts(&mut self) -> Vec<u8> {
        let mut a = std::mem::take(&mut self.alerts);
        a.sort_unstable();
        a.dedup();
        a
    }

    fn send(&mut self, id: u8, instruction: &Instruction) -> Result<usize, BusError> {
        let code = instruction.code();
        self.tx.clear();
        instruction
            .encode(id, &mut self.tx)
            .map_err(|source| BusError::Codec {
                id,
                instruction: code,
                source,
            })?;
        let tx = std::mem::take(&mut self.tx);
        let r = self.transport.send(&tx);
        let n = tx.len();
        self.tx = tx;
        r.map_err(|source| transport_error(id, instruction, source))?;
        Ok(n)
    }

    /// Checks a status: the error number becomes an error, the alert bit is remembered.
    fn check(&mut self, instruction: InstructionCode, status: &Status) -> Result<(), BusError> {
        if status.error.alert() {
            self.alerts.push(status.id);
        }
        match status.error.number() {
            0 => Ok(()),
            n => Err(BusError::Servo {
                id: status.id,
                instruction,
                source: match status.error.code() {
                    Some(code) => ServoError::Status(code),
                    None => ServoError::UnknownStatus(n),
                },
            }),
        }
    }

    /// One unicast exchange: send, wait for the status of `id`, check it.
    fn exchange(
        &mut self,
        id: u8,
        instruction: &Instruction,
        expected_params: usize,
    ) -> Result<Status, BusError> {
        let code = instruction.code();
        let sent = self.send(id, instruction)?;
        let expected = status_len(expected_params);
        let deadline = self.transport.deadline(sent, expected, 1);
        loop {
            let frame = self
                .transport
                .receive_until(deadline, expected)
                .map_err(|e| context(id, instruction, e))?;
            // Skip our own echo (RS-485 adapters with echo) and stale packets of other servos.
            if frame.instruction != InstructionCode::Status as u8 || frame.id != id {
                continue;
            }
            let status = Status::decode(&frame).map_err(|source| BusError::Codec {
                id,
                instruction: code,
                source,
            })?;
            self.check(code, &status)?;
            return Ok(status);
        }
    }

    fn with_retries<T>(
        &mut self,
        mut f: impl FnMut(&mut Self) -> Result<T, BusError>,
    ) -> Result<T, BusError> {
        let mut tries = 0;
        loop {
            match f(self) {
                Err(e) if (e.is_timeout() || e.is_crc()) && tries < self.read_retries => tries += 1,
                r => return r,
            }
        }
    }

    /// Pings one servo (retried).
    pub fn ping(&mut self, id: u8) -> Result<PingInfo, BusError> {
        self.with_retries(|bus| {
            let s = bus.exchange(id, &Instruction::Ping, 3)?;
            ping_info(&s).ok_or_else(|| BusError::Unexpected {
                id,
                instruction: InstructionCode::Ping,
                detail: format!("{} parameter bytes, expected 3", s.params.len()),
            })
        })
    }

    /// Broadcast ping: every servo answers in turn; collects answers until the deadline for a
    /// full chain of 253 servos. Sorted by id.
    pub fn scan(&mut self) -> Result<Vec<PingInfo>, BusError> {
        let sent = self.send(BROADCAST_ID, &Instruction::Ping)?;
        let per = status_len(3);
        let deadline = self.transport.deadline(sent, 253 * per, 253);
        let mut found = Vec::new();
        loop {
            match self.transport.receive_until(deadline, per) {
                Ok(frame) => {
                    if let Some(info) = Status::decode(&frame).ok().as_ref().and_then(ping_info) {
                        found.push(info);
                    }
                }
                Err(ReceiveError::Codec(_)) => {}
                Err(ReceiveError::Transport(e)) => {
                    if matches!(e, TransportError::Timeout { .. }) {
                        break;
                    }
                    return Err(transport_error(BROADCAST_ID, &Instruction::Ping, e));
                }
            }
        }
        found.sort_by_key(|i| i.id);
        found.dedup_by_key(|i| i.id);
        Ok(found)
    }

    /// Reads `length` bytes from `address` (retried).
    pub fn read(&mut self, id: u8, address: u16, length: u16) -> Result<Vec<u8>, BusError> {
        let instruction = Instruction::Read { address, length };
        self.with_retries(|bus| {
            let s = bus.exchange(id, &instruction, usize::from(length))?;
            if s.params.len() != usize::from(length) {
                return Err(BusError::Unexpected {
                    id,
                    instruction: InstructionCode::Read,
                    detail: format!("{} bytes, expected {length}", s.params.len()),
                });
            }
            Ok(s.params)
        })
    }

    /// Writes `data` at `address` and checks the status (never retried).
    pub fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<(), BusError> {
        let instruction = Instruction::Write {
            address,
            data: data.to_vec(),
        };
        self.exchange(id, &instruction, 0).map(|_| ())
    }

    /// Torque Enable(64).
    pub fn set_torque(&mut self, id: u8, on: bool) -> Result<(), BusError> {
        self.write(id, addr::TORQUE_ENABLE, &[u8::from(on)])
    }

    /// Reboot: the only way out of a hardware-error shutdown (e-Manual "Shutdown(63)").
    pub fn reboot(&mut self, id: u8) -> Result<(), BusError> {
        self.exchange(id, &Instruction::Reboot, 0).map(|_| ())
    }

    pub fn factory_reset(&mut self, id: u8, option: FactoryResetOption) -> Result<(), BusError> {
        self.exchange(id, &Instruction::FactoryReset { option }, 0)
            .map(|_| ())
    }

    /// One Sync Read; the result of every id, in the order of `ids`. Not retried here.
    pub fn sync_read(
        &mut self,
        address: u16,
        length: u16,
        ids: &[u8],
    ) -> Vec<Result<Vec<u8>, BusError>> {
        const CODE: InstructionCode = InstructionCode::SyncRead;
        let instruction = Instruction::SyncRead {
            address,
            length,
            ids: ids.to_vec(),
        };
        let mut results: Vec<Option<Result<Vec<u8>, BusError>>> =
            ids.iter().map(|_| None).collect();
        let sent = match self.send(BROADCAST_ID, &instruction) {
            Ok(n) => n,
            Err(e) => return not_sent(CODE, ids, e),
        };
        let per = status_len(usize::from(length));
        let deadline = self.transport.deadline(sent, per * ids.len(), ids.len());
        let slot = |id: u8, results: &[Option<_>]| {
            ids.iter()
                .zip(results)
                .position(|(&i, r)| i == id && r.is_none())
        };
        while results.iter().any(Option::is_none) {
            match self.transport.receive_until(deadline, per) {
                Ok(frame) => {
                    if frame.instruction != InstructionCode::Status as u8 {
                        continue;
                    }
                    let Some(k) = slot(frame.id, &results) else {
                        continue;
                    };
                    results[k] = Some(self.sync_read_item(&frame, length));
                }
                Err(ReceiveError::Codec(source)) => {
                    let id = match source {
                        CodecError::BadCrc { id, .. } => id,
                        _ => continue,
                    };
                    if let Some(k) = slot(id, &results) {
                        results[k] = Some(Err(BusError::Codec {
                            id,
                            instruction: CODE,
                            source,
                        }));
                    }
                }
                Err(ReceiveError::Transport(source)) => {
                    let baud = self.transport.options().baud;
                    let timeout = || TransportError::Timeout {
                        waited_ms: 0.0,
                        expected_bytes: per,
                        received_bytes: 0,
                        baud,
                    };
                    // The first servo still missing gets the error itself; the ones after it
                    // were not waited for separately (a lost port is the same for all).
                    let mut source = Some(source);
                    for (k, &id) in ids.iter().enumerate() {
                        if results[k].is_some() {
                            continue;
                        }
                        let e = match &source {
                            Some(TransportError::PortLost { op, cause }) => BusError::PortLost {
                                instruction: CODE,
                                sent: sent_what(&instruction),
                                ids: ids.to_vec(),
                                op: *op,
                                cause: cause.clone(),
                            },
                            _ => transport_error(
                                id,
                                &instruction,
                                source.take().unwrap_or_else(timeout),
                            ),
                        };
                        results[k] = Some(Err(e));
                    }
                }
            }
        }
        results.into_iter().flatten().collect()
    }

    fn sync_read_item(&mut self, frame: &Frame, length: u16) -> Result<Vec<u8>, BusError> {
        const CODE: InstructionCode = InstructionCode::SyncRead;
        let status = Status::decode(frame).map_err(|source| BusError::Codec {
            id: frame.id,
            instruction: CODE,
            source,
        })?;
        self.check(CODE, &status)?;
        if status.params.len() != usize::from(length) {
            return Err(BusError::Unexpected {
                id: frame.id,
                instruction: CODE,
                detail: format!("{} bytes, expected {length}", status.params.len()),
            });
        }
        Ok(status.params)
    }

    /// One Fast Sync Read (e-Manual "Fast Sync Read (0x8A)"): the servos answer together with
    /// one combined status packet, `8 + n·(length + 4)` bytes instead of `n` status packets of
    /// `11 + length` each. The result of every id, in the order of `ids`. A lost or corrupt
    /// packet fails every id alike (the servos' parts share one packet and one final CRC); a
    /// servo's error byte fails that servo's part only. Not retried here.
    pub fn fast_sync_read(
        &mut self,
        address: u16,
        length: u16,
        ids: &[u8],
    ) -> Vec<Result<Vec<u8>, BusError>> {
        const CODE: InstructionCode = InstructionCode::FastSyncRead;
        let instruction = Instruction::FastSyncRead {
            address,
            length,
            ids: ids.to_vec(),
        };
        let sent = match self.send(BROADCAST_ID, &instruction) {
            Ok(n) => n,
            Err(e) => return not_sent(CODE, ids, e),
        };
        let expected = fast_sync_status_len(ids.len(), usize::from(length));
        let deadline = self.transport.deadline(sent, expected, ids.len());
        let frame = loop {
            match self.transport.receive_until(deadline, expected) {
                Ok(frame) if frame.instruction != InstructionCode::Status as u8 => continue,
                Ok(frame) => break Ok(frame),
                Err(e) => break Err(e),
            }
        };
        let statuses = match frame {
            Ok(frame) => {
                decode_fast_sync_status(&frame, length).map_err(|source| (frame.id, source))
            }
            Err(ReceiveError::Codec(source)) => Err((BROADCAST_ID, source)),
            Err(ReceiveError::Transport(source)) => {
                // The first servo gets the error itself; a lost port is the same for all, any
                // other error (a timeout) is the others' too.
                let baud = self.transport.options().baud;
                let mut source = Some(source);
                return ids
                    .iter()
                    .map(|&id| {
                        let e = match &source {
                            Some(TransportError::PortLost { op, cause }) => BusError::PortLost {
                                instruction: CODE,
                                sent: sent_what(&instruction),
                                ids: ids.to_vec(),
                                op: *op,
                                cause: cause.clone(),
                            },
                            _ => transport_error(
                                id,
                                &instruction,
                                source.take().unwrap_or(TransportError::Timeout {
                                    waited_ms: 0.0,
                                    expected_bytes: expected,
                                    received_bytes: 0,
                                    baud,
                                }),
                            ),
                        };
                        Err(e)
                    })
                    .collect();
            }
        };
        let statuses = match statuses {
            Ok(s) => s,
            Err((_, source)) => {
                return ids
                    .iter()
                    .map(|&id| {
                        Err(BusError::Codec {
                            id,
                            instruction: CODE,
                            source: source.clone(),
                        })
                    })
                    .collect();
            }
        };
        ids.iter()
            .map(|&id| {
                let Some(status) = statuses.iter().find(|s| s.id == id) else {
                    return Err(BusError::Unexpected {
                        id,
                        instruction: CODE,
                        detail: "no part for this servo in the combined status".into(),
                    });
                };
                self.check(CODE, status)?;
                Ok(status.params.clone())
            })
            .collect()
    }

    /// Sync Read (or Fast Sync Read, `fast`) with the failed ids read again, up to
    /// [`Bus::read_retries`] times.
    pub fn sync_read_retrying_with(
        &mut self,
        fast: bool,
        address: u16,
        length: u16,
        ids: &[u8],
    ) -> Vec<Result<Vec<u8>, BusError>> {
        let read = |bus: &mut Self, ids: &[u8]| {
            if fast {
                bus.fast_sync_read(address, length, ids)
            } else {
                bus.sync_read(address, length, ids)
            }
        };
        let mut results = read(self, ids);
        for _ in 0..self.read_retries {
            let failed: Vec<usize> = results
                .iter()
                .enumerate()
                .filter(|(_, r)| matches!(r, Err(e) if e.is_timeout() || e.is_crc()))
                .map(|(k, _)| k)
                .collect();
            if failed.is_empty() {
                break;
            }
            let retry_ids: Vec<u8> = failed.iter().map(|&k| ids[k]).collect();
            for (k, r) in failed.into_iter().zip(read(self, &retry_ids)) {
                results[k] = r;
            }
        }
        results
    }

    /// Sync Read with the failed ids read again, up to [`Bus::read_retries`] times.
    pub fn sync_read_retrying(
        &mut self,
        address: u16,
        length: u16,
        ids: &[u8],
    ) -> Vec<Result<Vec<u8>, BusError>> {
        self.sync_read_retrying_with(false, address, length, ids)
    }

    /// One Sync Write of packed `id, data…` items (no status; never retried).
    pub fn sync_write(&mut self, address: u16, length: u16, data: Vec<u8>) -> Result<(), BusError> {
        let instruction = Instruction::SyncWrite {
            address,
            length,
            data,
        };
        self.send(BROADCAST_ID, &instruction).map(|_| ())
    }
}

/// Every id's result when a broadcast read could not be sent.
fn not_sent(code: InstructionCode, ids: &[u8], e: BusError) -> Vec<Result<Vec<u8>, BusError>> {
    match e {
        BusError::PortLost {
            instruction,
            sent,
            ids: lost_ids,
            op,
            cause,
        } => ids
            .iter()
            .map(|_| {
                Err(BusError::PortLost {
                    instruction,
                    sent: sent.clone(),
                    ids: lost_ids.clone(),
                    op,
                    cause: cause.clone(),
                })
            })
            .collect(),
        e => {
            let msg = e.to_string();
            ids.iter()
                .map(|&id| {
                    Err(BusError::Unexpected {
                        id,
                        instruction: code,
                        detail: format!("not sent: {msg}"),
                    })
                })
                .collect()
        }
    }
}

/// Bytes of the combined status packet of a Fast Sync Read of `length` bytes from `n` servos:
/// header, id, LENGTH and instruction (8), then error, id, data and CRC per servo.
pub fn fast_sync_status_len(n: usize, length: usize) -> usize {
    8 + n * (length + 4)
}

fn ping_info(s: &Status) -> Option<PingInfo> {
    match s.params.as_slice() {
        [lo, hi, fw] => Some(PingInfo {
            id: s.id,
            model: u16::from_le_bytes([*lo, *hi]),
            firmware: *fw,
        }),
        _ => None,
    }
}

/// Bytes on the wire in one control cycle of `n` servos: a Sync Read of `read_len` bytes (its
/// instruction packet and `n` status packets) and a Sync Write of 4-byte goal positions. Goal
/// ticks (0 ~ 4095) and ids (≤ 252) never form `FF FF FD`, so no stuffing is added; a status
/// packet's data can (a velocity of −1 then a position whose low byte is `FD`), adding one byte,
/// which is not counted.
pub fn cycle_wire_bytes(n: usize, read_len: usize) -> usize {
    let sync_read = OVERHEAD + 4 + n;
    let sync_write = OVERHEAD + 4 + 5 * n;
    sync_read + n * status_len(read_len) + sync_write
}

/// Theoretical bus time of that cycle (s): 10 bits per byte (8N1) at `baud`, plus one Return
/// Delay Time per status packet. Excludes the servos' own processing and USB latency.
pub fn cycle_bus_time_s(n: usize, read_len: usize, baud: u32, return_delay_s: f64) -> f64 {
    cycle_wire_bytes(n, read_len) as f64 * 10.0 / f64::from(baud) + n as f64 * return_delay_s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The figures of `docs/performance.md`, "Dynamixel bus".
    #[test]
    fn bus_time_of_the_paper_robot_cycle() {
        assert_eq!(cycle_wire_bytes(29, 4), 43 + 29 * 15 + 159);
        assert_eq!(cycle_wire_bytes(29, 4), 637);
        assert_eq!(cycle_wire_bytes(29, 8), 753);
        let t = |len, baud, rd| cycle_bus_time_s(29, len, baud, rd) * 1e3;
        assert!((t(4, 1_000_000, 0.0) - 6.37).abs() < 1e-9);
        assert!((t(4, 4_000_000, 0.0) - 1.5925).abs() < 1e-9);
        assert!((t(8, 1_000_000, 0.0) - 7.53).abs() < 1e-9);
        assert!((t(8, 4_000_000, 0.0) - 1.8825).abs() < 1e-9);
        assert!((t(8, 1_000_000, 500e-6) - 22.03).abs() < 1e-9);
        // The backend's block through Indirect Data: Torque Enable, Bus Watchdog, Present
        // Velocity, Present Position (10 bytes), or without velocity (6 bytes).
        assert_eq!(cycle_wire_bytes(29, 10), 43 + 29 * 21 + 159);
        assert_eq!(cycle_wire_bytes(29, 10), 811);
        assert_eq!(cycle_wire_bytes(29, 6), 695);
        assert!((t(10, 1_000_000, 0.0) - 8.11).abs() < 1e-9);
        assert!((t(10, 4_000_000, 0.0) - 2.0275).abs() < 1e-9);
        assert!((t(10, 1_000_000, 500e-6) - 22.61).abs() < 1e-9);
        assert!((t(10, 4_000_000, 500e-6) - 16.5275).abs() < 1e-9);
        assert!((t(6, 1_000_000, 0.0) - 6.95).abs() < 1e-9);
    }
}
