//! A chain of emulated servos on one bus: parses instruction packets like the servos do
//! (resynchronising on the next header after garbage), answers with status packets, and injects
//! faults for tests.
//!
//! Time: the chain has its own clock ([`EmulatedChain::step`]) that drives motion, the bus
//! watchdog and timed faults. What advances it is the chain's [`ChainClock`]: by default the
//! caller (in-process tests step it by hand, `serpens emulate` steps it with real time); with
//! [`ChainClock::PerGoalWrite`] the host's own control cycles do, so that the servos move one
//! cycle between a command and the next reading however late the host runs. Status packets
//! carry a delay (Return Delay Time plus any injected delay) that the port serving the chain
//! applies in real time.

use crate::backend::dynamixel::codec::{
    encode_fast_sync_status, FastSyncPart, Frame, FrameReader, Instruction, InstructionCode,
    Status, StatusErrorCode, BROADCAST_ID,
};
use crate::backend::dynamixel::control_table::{self as ct, addr};
use crate::backend::dynamixel::error::CodecError;

use super::servo::EmulatedServo;

/// What happens to a servo's status packets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StatusFault {
    /// Not sent.
    Drop,
    /// One byte of the parameters (or the CRC) flipped: the host sees a CRC error.
    Corrupt,
    /// Sent `by_s` seconds later than due.
    Delay { by_s: f64 },
    /// Only the first half of the packet is sent.
    Truncate,
}

/// A fault to inject.
#[derive(Debug, Clone, PartialEq)]
pub enum InjectedFault {
    /// Applies to the next `count` status packets of `id` (`None`: all of them).
    Status {
        id: u8,
        fault: StatusFault,
        count: Option<u32>,
    },
    /// The servo stops answering from chain time `at_s` on (cable cut, power lost).
    Vanish { id: u8, at_s: f64 },
    /// The servo latches Hardware Error Status `bits` at chain time `at_s` and shuts down.
    HardwareError { id: u8, at_s: f64, bits: u8 },
}

/// What advances the chain clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChainClock {
    /// Whoever holds the chain calls [`EmulatedChain::step`]: a test by hand, the pty server
    /// ([`super::PtyServer`]) with the real time elapsed.
    External,
    /// Every Sync Write of Goal Position(116) — the command of one control cycle — advances the
    /// clock by `cycle_s` right after its goals are applied, in steps of at most 1 ms (as the
    /// pty server's real-time steps); nothing else does. The servos then move exactly one
    /// cycle between a command and the next reading, as the simulator's do, whatever the
    /// machine's load does to the host's timing; the bus watchdog sees the host's cycles, not
    /// its stalls. For comparing a run on the bus with a run on the simulator.
    PerGoalWrite { cycle_s: f64 },
}

/// Bytes the chain puts on the bus, `delay_s` after the previous emission (or the instruction).
#[derive(Debug, Clone, PartialEq)]
pub struct Emission {
    pub bytes: Vec<u8>,
    pub delay_s: f64,
}

/// Counters for tests and the emulator's log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ChainStats {
    pub instruction_packets: u64,
    pub invalid_packets: u64,
    pub status_packets: u64,
}

/// A chain of emulated XM540-W270-R servos.
#[derive(Debug, Clone)]
pub struct EmulatedChain {
    servos: Vec<EmulatedServo>,
    time_s: f64,
    reader: FrameReader,
    faults: Vec<InjectedFault>,
    unplugged: bool,
    clock: ChainClock,
    pub stats: ChainStats,
}

impl EmulatedChain {
    /// Servos with factory settings and the given ids, at `baud` (bit/s; sets Baud Rate(8)).
    pub fn new(ids: &[u8], baud: u32) -> Self {
        let baud_register = (0..=7u8)
            .find(|&v| ct::baud_from_register(v) == Some(baud))
            .unwrap_or(3);
        EmulatedChain {
            servos: ids
                .iter()
                .map(|&id| EmulatedServo::new(id, baud_register))
                .collect(),
            time_s: 0.0,
            reader: FrameReader::new(),
            faults: Vec::new(),
            unplugged: false,
            clock: ChainClock::External,
            stats: ChainStats::default(),
        }
    }

    /// The servos of a robot file (`servos.ids`, `servos.baud`).
    pub fn for_robot(robot: &crate::robot::Robot) -> Self {
        Self::new(&robot.servo_ids, robot.baud)
    }

    /// Places every servo of `robot` at the servo position of its joint angle (rad, joint k at
    /// index k−1) through the robot file's calibration (`servo = direction · joint +
    /// zero_offset`, 0 rad at tick 2048), with Goal Position there too — as if the robot had
    /// been put in that posture by hand before power-up. Joints beyond `joints_rad` or servos
    /// not on the bus are left alone.
    pub fn set_joint_positions(&mut self, robot: &crate::robot::Robot, joints_rad: &[f64]) {
        for (k, &q) in joints_rad.iter().enumerate() {
            let (Some(&id), Some(&d), Some(&off)) = (
                robot.servo_ids.get(k),
                robot.directions.get(k),
                robot.zero_offsets_rad.get(k),
            ) else {
                continue;
            };
            if let Some(s) = self.servo_mut(id) {
                let ticks = ct::rad_to_ticks(f64::from(d) * q + off);
                s.place_at(f64::from(ticks));
            }
        }
    }

    /// The chain of a robot file at a start posture (see [`EmulatedChain::set_joint_positions`]).
    pub fn for_robot_at(robot: &crate::robot::Robot, joints_rad: &[f64]) -> Self {
        let mut chain = Self::for_robot(robot);
        chain.set_joint_positions(robot, joints_rad);
        chain
    }

    /// The chain with `clock` advancing its time (default [`ChainClock::External`]).
    pub fn with_clock(mut self, clock: ChainClock) -> Self {
        self.clock = clock;
        self
    }

    pub fn clock(&self) -> ChainClock {
        self.clock
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    pub fn servo(&self, id: u8) -> Option<&EmulatedServo> {
        self.servos.iter().find(|s| s.id() == id)
    }

    pub fn servo_mut(&mut self, id: u8) -> Option<&mut EmulatedServo> {
        self.servos.iter_mut().find(|s| s.id() == id)
    }

    /// Removes a servo from the bus for good (as if never connected).
    pub fn remove(&mut self, id: u8) {
        self.servos.retain(|s| s.id() != id);
    }

    pub fn inject(&mut self, fault: InjectedFault) {
        self.faults.push(fault);
        self.apply_timed_faults();
    }

    /// Pulls the USB adapter: the host's port reports that it is gone.
    pub fn unplug(&mut self) {
        self.unplugged = true;
    }

    pub fn is_unplugged(&self) -> bool {
        self.unplugged
    }

    /// Advances the chain clock: motion, watchdog, timed faults.
    pub fn step(&mut self, dt_s: f64) {
        if dt_s <= 0.0 || !dt_s.is_finite() {
            return;
        }
        self.time_s += dt_s;
        self.apply_timed_faults();
        let now = self.time_s;
        for s in &mut self.servos {
            s.check_watchdog(now);
            s.step(dt_s);
            s.set_realtime_tick(now);
        }
    }

    fn apply_timed_faults(&mut self) {
        let now = self.time_s;
        let mut i = 0;
        while i < self.faults.len() {
            let fired = match self.faults[i] {
                InjectedFault::Vanish { id, at_s } if at_s <= now => {
                    if let Some(s) = self.servo_mut(id) {
                        s.present = false;
                    }
                    true
                }
                InjectedFault::HardwareError { id, at_s, bits } if at_s <= now => {
                    if let Some(s) = self.servo_mut(id) {
                        s.raise_hardware_error(bits);
                    }
                    true
                }
                _ => false,
            };
            if fired {
                self.faults.remove(i);
            } else {
                i += 1;
            }
        }
    }

    /// One control cycle of [`ChainClock::PerGoalWrite`]: `cycle_s` in steps of at most 1 ms.
    fn advance_cycle(&mut self, cycle_s: f64) {
        if !(cycle_s.is_finite() && cycle_s > 0.0) {
            return;
        }
        let n = (cycle_s / 1e-3).ceil().clamp(1.0, 1e6) as u32;
        for _ in 0..n {
            self.step(cycle_s / f64::from(n));
        }
    }

    /// Bytes from the host. Returns what the servos send back, in order.
    pub fn receive(&mut self, bytes: &[u8]) -> Vec<Emission> {
        self.reader.push(bytes);
        let mut out = Vec::new();
        while let Some(r) = self.reader.next_frame() {
            match r {
                Ok(frame) => {
                    self.stats.instruction_packets += 1;
                    self.handle(&frame, &mut out);
                }
                Err(CodecError::BadCrc { id, .. }) => {
                    self.stats.invalid_packets += 1;
                    // A unicast packet with a bad CRC is answered with CRC Error.
                    if let Some(k) = self.index(id) {
                        self.status(k, Err(StatusErrorCode::CrcError), 2, &mut out);
                    }
                }
                Err(_) => self.stats.invalid_packets += 1,
            }
        }
        out
    }

    /// A servo that sees a packet whose bytes stopped arriving drops it and waits for the next
    /// header (e-Manual "Byte to Byte Time", 1.5 ms). Called by the port serving the chain.
    pub fn drop_partial_packet(&mut self) {
        while self.reader.abandon_partial() {}
    }

    fn index(&self, id: u8) -> Option<usize> {
        self.servos.iter().position(|s| s.present && s.id() == id)
    }

    fn handle(&mut self, frame: &Frame, out: &mut Vec<Emission>) {
        if frame.instruction == InstructionCode::Status as u8 {
            return; // another device's status packet
        }
        let now = self.time_s;
        for s in self.servos.iter_mut().filter(|s| s.present) {
            if frame.id == BROADCAST_ID || frame.id == s.id() {
                s.last_instruction_s = now;
            }
        }
        let instruction = match Instruction::decode(frame) {
            Ok(i) => i,
            Err(_) => {
                if let Some(k) = self.index(frame.id) {
                    let code = match InstructionCode::from_u8(frame.instruction) {
                        None => StatusErrorCode::InstructionError,
                        Some(_) => StatusErrorCode::DataLengthError,
                    };
                    self.status(k, Err(code), 2, out);
                }
                return;
            }
        };
        let broadcast = frame.id == BROADCAST_ID;
        let targets: Vec<usize> = if broadcast {
            (0..self.servos.len())
                .filter(|&k| self.servos[k].present)
                .collect()
        } else {
            self.index(frame.id).into_iter().collect()
        };
        match &instruction {
            Instruction::Ping => {
                for k in targets {
                    let model = self.servos[k].get(addr::MODEL_NUMBER, 2) as u16;
                    let [lo, hi] = model.to_le_bytes();
                    let fw = self.servos[k].get(addr::FIRMWARE_VERSION, 1) as u8;
                    self.status(k, Ok(vec![lo, hi, fw]), 0, out);
                }
            }
            Instruction::Read { address, length } if !broadcast => {
                for k in targets {
                    let r = self.servos[k].read(*address, *length);
                    self.status(k, r, 1, out);
                }
            }
            Instruction::Write { address, data } => {
                for k in targets {
                    let r = self.servos[k].write(*address, data).map(|_| Vec::new());
                    if !broadcast {
                        self.status(k, r, 2, out);
                    }
                }
            }
            Instruction::RegWrite { address, data } => {
                for k in targets {
                    let r = self.servos[k].reg_write(*address, data).map(|_| Vec::new());
                    if !broadcast {
                        self.status(k, r, 2, out);
                    }
                }
            }
            Instruction::Action => {
                for k in targets {
                    let r = self.servos[k].action().map(|_| Vec::new());
                    if !broadcast {
                        self.status(k, r, 2, out);
                    }
                }
            }
            Instruction::Reboot => {
                for k in targets {
                    if !broadcast {
                        self.status(k, Ok(Vec::new()), 2, out);
                    }
                    self.servos[k].reboot();
                }
            }
            Instruction::FactoryReset { option } => {
                // Broadcast with "reset all" is refused (e-Manual "Factory Reset", FW42+).
                if broadcast && *option == crate::backend::dynamixel::codec::FactoryResetOption::All
                {
                    return;
                }
                for k in targets {
                    if !broadcast {
                        self.status(k, Ok(Vec::new()), 2, out);
                    }
                    self.servos[k].factory_reset(*option);
                }
            }
            Instruction::SyncRead {
                address,
                length,
                ids,
            } if broadcast => {
                for &id in ids {
                    if let Some(k) = self.index(id) {
                        let r = self.servos[k].read(*address, *length);
                        self.status(k, r, 1, out);
                    }
                }
            }
            Instruction::FastSyncRead {
                address,
                length,
                ids,
            } if broadcast => self.fast_sync_read(*address, *length, ids, out),
            Instruction::SyncWrite {
                address,
                length,
                data,
            } if broadcast => {
                for (id, bytes) in Instruction::sync_write_items(data, *length) {
                    if let Some(k) = self.index(id) {
                        // No status for a broadcast write: errors are silent, as on the bus.
                        let _ = self.servos[k].write(*address, bytes);
                    }
                }
                if let ChainClock::PerGoalWrite { cycle_s } = self.clock {
                    if *address == addr::GOAL_POSITION {
                        self.advance_cycle(cycle_s);
                    }
                }
            }
            Instruction::BulkRead { items } if broadcast => {
                for it in items {
                    if let Some(k) = self.index(it.id) {
                        let r = self.servos[k].read(it.address, it.length);
                        self.status(k, r, 1, out);
                    }
                }
            }
            Instruction::BulkWrite { items } if broadcast => {
                for it in items {
                    if let Some(k) = self.index(it.id) {
                        let _ = self.servos[k].write(it.address, &it.data);
                    }
                }
            }
            // Read to broadcast, Sync/Bulk to a unicast id: not defined; servos ignore it.
            _ => {}
        }
    }

    fn fast_sync_read(&mut self, address: u16, length: u16, ids: &[u8], out: &mut Vec<Emission>) {
        // The servos build one packet together; one missing servo breaks it (no answer).
        let Some(ks) = ids
            .iter()
            .map(|&id| self.index(id))
            .collect::<Option<Vec<_>>>()
        else {
            return;
        };
        let Some(&first) = ks.first() else { return };
        let mut datas = Vec::new();
        for &k in &ks {
            let s = &self.servos[k];
            match s.read(address, length) {
                Ok(d) => datas.push((s.status_byte(None), s.id(), d)),
                Err(code) => datas.push((
                    s.status_byte(Some(code)),
                    s.id(),
                    vec![0; usize::from(length)],
                )),
            }
        }
        let parts: Vec<FastSyncPart<'_>> = datas
            .iter()
            .map(|(error, id, data)| FastSyncPart {
                error: *error,
                id: *id,
                data,
            })
            .collect();
        let mut bytes = Vec::new();
        if encode_fast_sync_status(&parts, &mut bytes).is_ok() {
            self.emit(first, bytes, out);
        }
    }

    /// Answers with a status packet from servo `k`, honouring Status Return Level(68)
    /// (0: ping only, 1: ping and reads, 2: all): the answer is sent when the level is at least
    /// `min_level`.
    fn status(
        &mut self,
        k: usize,
        result: Result<Vec<u8>, StatusErrorCode>,
        min_level: i64,
        out: &mut Vec<Emission>,
    ) {
        let s = &self.servos[k];
        if s.get(addr::STATUS_RETURN_LEVEL, 1) < min_level {
            return;
        }
        let (error, params) = match result {
            Ok(p) => (s.status_byte(None), p),
            Err(code) => (s.status_byte(Some(code)), Vec::new()),
        };
        let status = Status {
            id: s.id(),
            error,
            params,
        };
        let bytes = match status.to_packet() {
            Ok(b) => b,
            Err(_) => return,
        };
        self.emit(k, bytes, out);
    }

    fn emit(&mut self, k: usize, mut bytes: Vec<u8>, out: &mut Vec<Emission>) {
        let s = &self.servos[k];
        let id = s.id();
        let mut delay_s = s.get(addr::RETURN_DELAY_TIME, 1) as f64 * ct::units::RETURN_DELAY_S;
        if let Some(fault) = self.take_status_fault(id) {
            match fault {
                StatusFault::Drop => return,
                StatusFault::Corrupt => {
                    let n = bytes.len();
                    bytes[n - 3] ^= 0x5A;
                }
                StatusFault::Delay { by_s } => delay_s += by_s,
                StatusFault::Truncate => bytes.truncate(bytes.len() / 2),
            }
        }
        self.stats.status_packets += 1;
        out.push(Emission { bytes, delay_s });
    }

    fn take_status_fault(&mut self, id: u8) -> Option<StatusFault> {
        let i = self
            .faults
            .iter()
            .position(|f| matches!(f, InjectedFault::Status { id: fid, .. } if *fid == id))?;
        let InjectedFault::Status { fault, count, .. } = &mut self.faults[i] else {
            return None;
        };
        let fault = *fault;
        match count {
            Some(0) => {
                self.faults.remove(i);
                return self.take_status_fault(id);
            }
            Some(n) => {
                *n -= 1;
                if *n == 0 {
                    self.faults.remove(i);
                }
            }
            None => {}
        }
        Some(fault)
    }
}
