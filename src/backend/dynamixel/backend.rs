//! [`DynamixelBackend`]: the [`Backend`] trait on a chain of XM540-W270-R servos.
//!
//! ## Start-up ([`Backend::enable`])
//! 1. Ping every id of the robot file and check Model Number 1120; refuse, naming every missing
//!    or foreign servo, before anything is written.
//! 2. Per servo, with torque off: Operating Mode(11) := 3 (position control) where it differs;
//!    Min/Max Position Limit(52, 48) := the joint limits through the calibration; Return Delay
//!    Time(9) := 0; Bus Watchdog(98) := 0 (off, and clears an old watchdog error); Indirect
//!    Address 1 ~ 10 (168) := the [`ReadBlock`] targets, read back and compared; Goal Position :=
//!    Present Position (no jump); then Torque Enable(64) := 1.
//! 3. One Sync Write of Bus Watchdog := the configured value to all servos at once (armed last,
//!    so that configuring a long chain one servo at a time cannot expire the first servos'
//!    watchdogs), then one Sync Read of the block checks every servo: torque on, watchdog armed.
//!
//! ## Every cycle
//! [`Backend::read_joints`]: one Sync Read of Indirect Data 1 ~ 10 (224, 10 bytes; 6 without
//! velocity): Torque Enable, Bus Watchdog, Present Velocity, Present Position of every servo in
//! one block ([`ReadBlock`]), failed servos read again once. [`Backend::command`]: the base
//! pitch goals of the mode from [`lift::apply`] replace those joints' goals, a non-finite goal is
//! refused (see "Fault policy"), goals are clamped to the joint limits, and one Sync Write of Goal Position (116, 4 bytes) is sent. The host
//! also times itself: a gap between two `command` calls longer than the watchdog is logged
//! (`tracing::warn!`, with the gap).
//!
//! ## Calibration
//! `servo_angle = direction · joint_angle + zero_offset` per joint (robot file
//! `servos.directions`, `servos.zero_offsets`), servo angle 0 at tick 2048.
//!
//! ## Fault policy
//! - A servo that does not answer (after the retry), answers with a bad CRC twice in a row, or
//!   reports a status error: [`Fault::Servo`] with what was sent, and the backend **holds**:
//!   torque stays on, no new goal is sent (the servos keep the last goal, and the bus watchdog
//!   stops them if the host goes silent). Every later call returns the fault.
//! - A servo whose status has the alert bit: its Hardware Error Status(70) is read and reported;
//!   the servo has already shut down (torque off, e-Manual "Shutdown(63)"), the backend writes
//!   Torque Enable 0 to it again to be sure, and holds the others.
//! - A servo whose Bus Watchdog reads −1: [`Fault::Watchdog`] naming every such servo, the
//!   watchdog and the host's longest silence since its previous read; hold. The servos have
//!   already stopped at their present position and refuse goals until the error is cleared.
//!   With [`DynamixelOptions::recover_watchdog`] (off by default) the backend instead clears
//!   the error (Bus Watchdog := 0), sets Goal Position := the Present Position just read,
//!   re-arms the watchdog, logs a warning and carries on ([`DynamixelBackend::watchdog_recoveries`]
//!   counts it); a failed recovery is a [`Fault::Servo`] and hold.
//! - A servo whose block reads Torque Enable 0 or an unexpected Bus Watchdog without an alert:
//!   it was reset (power loss, brown-out, a Reboot from elsewhere), which also reset its
//!   indirect mapping, so its reading is not a measurement: [`Fault::Servo`] and hold.
//! - A goal that is NaN or ±inf, as commanded or after the lift mapping: [`Fault::Servo`] of
//!   that joint's servo with the value ([`GoalError::NotFinite`]); nothing is sent that cycle
//!   (no goal of any joint), and hold. Converting it would send a made-up position.
//! - A lost port (adapter unplugged, pty closed), whichever read or write notices it:
//!   [`Fault::Bus`] with the one wording of [`BusError::PortLost`] (what was being sent, to
//!   which servos), and hold (nothing can be sent anyway).

use super::bus::Bus;
use super::control_table::{self as ct, addr};
use super::error::{BusError, GoalError, HardwareErrors};
use super::transport::{Port, Transport, TransportOptions};
use super::watchdog::{self, BlockReading, HostSilence, ReadBlock};
use crate::backend::step_limit::StepLimiter;
use crate::backend::{lift, Backend, BackendError, Command, Fault, JointReading};
use crate::robot::Robot;

mod start_up;

/// Tuning of the backend. Every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamixelOptions {
    /// Read Present Velocity together with Present Position (one 8-byte Sync Read instead of a
    /// 4-byte one). Default `true`.
    pub read_velocity: bool,
    /// Bus Watchdog(98) set at start-up (s, rounded to 20 ms units, 1 ~ 127 units; 0 = off).
    ///
    /// Must exceed the host's longest silence, which is about one control cycle `t_s` (the host
    /// talks twice a cycle, then waits): [`DynamixelOptions::for_cycle`] sets five cycles
    /// ([`watchdog::watchdog_for_cycle_s`]). Default 0.5 s, five cycles of the paper's
    /// `t_s` = 0.1 s; a watchdog of one cycle fires on ordinary jitter, after which the servos
    /// refuse every goal (reported as [`Fault::Watchdog`]).
    pub bus_watchdog_s: f64,
    /// Return Delay Time(9) set at start-up (2 µs units, 0 ~ 254). Default 0.
    pub return_delay_raw: u8,
    /// Repeats of a read or ping after a timeout or CRC error (never of a write). Default 1.
    pub read_retries: u32,
    /// Baud rate and deadline margin; `baud` is taken from the robot file by the constructors.
    pub transport: TransportOptions,
    /// On an expired bus watchdog, clear it, set each such servo's goal to its present position,
    /// re-arm it and carry on (logged, counted) instead of holding with [`Fault::Watchdog`].
    /// Default `false`: a host that stalled past the watchdog has broken the mission's timing,
    /// and whether the mission may continue is the operator's call. When on, the next goal the
    /// runtime sends may be up to about two cycles' increments from where the servo stopped.
    pub recover_watchdog: bool,
    /// The control cycle the goals come at (s): each goal moves by at most its joint's speed
    /// limit times this from the goal sent before (`backend::step_limit`). Default 0.1, the
    /// paper's `t_s`; [`DynamixelOptions::for_cycle`] sets it.
    pub cycle_s: f64,
    /// Read the per-cycle block with Fast Sync Read (0x8A): the servos answer with one combined
    /// status packet (`8 + n·(bytes + 4)` bytes) instead of one status packet per servo
    /// (`n·(11 + bytes)`), about 2 ms less per cycle for the paper robot at 1 Mbps
    /// (`docs/performance.md`). A lost or corrupt combined packet fails the read of every servo
    /// (then read again, [`DynamixelOptions::read_retries`]). Default `false` until it has been
    /// tried on real servos (firmware that lacks the instruction does not answer it).
    pub fast_sync_read: bool,
}

impl DynamixelOptions {
    /// The defaults with the Bus Watchdog sized for a control cycle of `t_s` seconds
    /// ([`watchdog::watchdog_for_cycle_s`]: five cycles, within 0.1 s ~ 2.54 s).
    pub fn for_cycle(t_s: f64) -> Self {
        DynamixelOptions {
            bus_watchdog_s: watchdog::watchdog_for_cycle_s(t_s),
            cycle_s: t_s,
            ..DynamixelOptions::default()
        }
    }
}

impl Default for DynamixelOptions {
    fn default() -> Self {
        DynamixelOptions {
            read_velocity: true,
            bus_watchdog_s: watchdog::watchdog_for_cycle_s(0.1),
            return_delay_raw: 0,
            read_retries: 1,
            transport: TransportOptions::default(),
            recover_watchdog: false,
            cycle_s: 0.1,
            fast_sync_read: false,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum State {
    Idle,
    Running,
    Holding(Fault),
    Stopped,
}

/// The Dynamixel backend over any [`Port`].
pub struct DynamixelBackend<P: Port> {
    robot: Robot,
    bus: Bus<P>,
    options: DynamixelOptions,
    state: State,
    faults: Vec<Fault>,
    /// Min/Max Position Limit of each joint (ticks), from the joint limits.
    limits_ticks: Vec<(i32, i32)>,
    last_goal_ticks: Vec<Option<i32>>,
    /// The per-cycle bound on each goal's change, from the posture found at start-up.
    limiter: Option<StepLimiter>,
    /// The first-link tilt the lift mapping added in the last command (rad).
    last_tilt_rad: Option<f64>,
    block: ReadBlock,
    silence: HostSilence,
    watchdog_recoveries: u64,
}

#[cfg(unix)]
impl DynamixelBackend<serialport::TTYPort> {
    /// Opens the serial device at the robot file's baud rate and lowers the USB latency timer
    /// where possible (see [`super::transport::set_low_latency`]). On a pseudo-terminal the
    /// deadline margin is raised to at least [`super::transport::PTY_MARGIN_S`]: its peer is a
    /// program that answers when the OS runs it.
    pub fn open(
        robot: Robot,
        path: &str,
        mut options: DynamixelOptions,
    ) -> Result<Self, BackendError> {
        use super::transport::{is_pseudo_terminal, open_tty, set_low_latency, PTY_MARGIN_S};
        let port = open_tty(path, robot.baud).map_err(|e| BackendError::Io(e.to_string()))?;
        if is_pseudo_terminal(path) {
            let margin_s = options.transport.margin_s.max(PTY_MARGIN_S);
            options.transport.margin_s = margin_s;
            tracing::info!(margin_s, "pseudo-terminal: deadline margin");
        } else {
            let outcome = set_low_latency(path);
            tracing::info!(?outcome, "USB latency timer");
        }
        Self::new(robot, port, options)
    }
}

pub(super) fn config(message: String) -> BackendError {
    BackendError::Config(message.into())
}

impl<P: Port> DynamixelBackend<P> {
    /// A backend on `port`; validates the calibration against the servo's range. Nothing is sent
    /// before [`Backend::enable`].
    pub fn new(robot: Robot, port: P, mut options: DynamixelOptions) -> Result<Self, BackendError> {
        if robot.servo_model != ct::XM540_W270_NAME {
            return Err(config(format!(
                "servos.model is `{}`; the Dynamixel backend drives {} only",
                robot.servo_model,
                ct::XM540_W270_NAME
            )));
        }
        options.transport.baud = robot.baud;
        let mut limits_ticks = Vec::with_capacity(robot.joint_count());
        for k in 1..=robot.joint_count() {
            let limit = robot.joint_limit_rad(k);
            let (d, off) = (
                f64::from(robot.directions[k - 1]),
                robot.zero_offsets_rad[k - 1],
            );
            let a = ct::rad_to_ticks(d * -limit + off);
            let b = ct::rad_to_ticks(d * limit + off);
            let (lo, hi) = (a.min(b), a.max(b));
            if lo < 0 || hi > ct::MAX_POSITION_TICKS {
                return Err(config(format!(
                    "joint {k} (servo id {}): limit ±{limit:.3} rad with zero offset {off:.3} rad \
                     spans ticks {lo}..{hi}, outside the single-turn range 0..4095",
                    robot.servo_ids[k - 1]
                )));
            }
            limits_ticks.push((lo, hi));
        }
        let mut bus = Bus::new(Transport::new(port, options.transport));
        bus.read_retries = options.read_retries;
        let n = robot.joint_count();
        Ok(DynamixelBackend {
            robot,
            bus,
            options,
            state: State::Idle,
            faults: Vec::new(),
            limits_ticks,
            last_goal_ticks: vec![None; n],
            limiter: None,
            last_tilt_rad: None,
            block: ReadBlock {
                with_velocity: options.read_velocity,
            },
            silence: HostSilence::monotonic(),
            watchdog_recoveries: 0,
        })
    }

    /// The clock the host times its silences on (s, monotonic; default: the process's monotonic
    /// clock). Tests pass the emulated chain's clock so that the host and the servos agree.
    pub fn set_clock(&mut self, clock: impl Fn() -> f64 + Send + 'static) {
        self.silence = HostSilence::on(Box::new(clock));
    }

    /// Bus Watchdog(98) as written (raw, 20 ms units; 0 = off).
    pub fn bus_watchdog_raw(&self) -> u8 {
        watchdog::watchdog_raw(self.options.bus_watchdog_s)
    }

    /// Bus Watchdog as written (s; 0 = off).
    pub fn bus_watchdog_s(&self) -> f64 {
        f64::from(self.bus_watchdog_raw()) * ct::units::WATCHDOG_S
    }

    /// The per-cycle read block (what each servo returns to the one Sync Read).
    pub fn read_block(&self) -> ReadBlock {
        self.block
    }

    /// Expired watchdogs recovered so far ([`DynamixelOptions::recover_watchdog`]), per servo.
    pub fn watchdog_recoveries(&self) -> u64 {
        self.watchdog_recoveries
    }

    pub fn bus(&self) -> &Bus<P> {
        &self.bus
    }

    pub fn bus_mut(&mut self) -> &mut Bus<P> {
        &mut self.bus
    }

    /// Min/Max Position Limit written to each joint's servo (ticks).
    pub fn limits_ticks(&self) -> &[(i32, i32)] {
        &self.limits_ticks
    }

    /// Joint angle (rad) → servo position (ticks), through the calibration.
    pub fn joint_to_ticks(&self, joint: usize, angle_rad: f64) -> i32 {
        let d = f64::from(self.robot.directions[joint - 1]);
        ct::rad_to_ticks(d * angle_rad + self.robot.zero_offsets_rad[joint - 1])
    }

    /// Servo position (ticks) → joint angle (rad).
    pub fn ticks_to_joint(&self, joint: usize, ticks: i32) -> f64 {
        let d = f64::from(self.robot.directions[joint - 1]);
        (ct::ticks_to_rad(ticks) - self.robot.zero_offsets_rad[joint - 1]) * d
    }

    fn ids(&self) -> &[u8] {
        &self.robot.servo_ids
    }

    fn joint_of(&self, id: u8) -> usize {
        self.ids()
            .iter()
            .position(|&i| i == id)
            .map_or(0, |k| k + 1)
    }

    fn hold(&mut self, faults: Vec<Fault>) -> BackendError {
        let first = faults
            .first()
            .cloned()
            .unwrap_or_else(|| Fault::Bus("unknown fault".into()));
        self.faults.extend(faults);
        self.state = State::Holding(first.clone());
        BackendError::Fault(first)
    }

    fn servo_fault(&self, id: u8, what: String) -> Fault {
        let joint = self.joint_of(id);
        let sent = match self
            .last_goal_ticks
            .get(joint.wrapping_sub(1))
            .copied()
            .flatten()
        {
            Some(t) => format!(
                "; last Goal Position sent {t} ticks (joint angle {:.4} rad)",
                self.ticks_to_joint(joint, t)
            ),
            None => "; no goal sent yet".into(),
        };
        Fault::Servo {
            id,
            joint,
            what: format!("{what}{sent}"),
        }
    }

    /// Holds with a [`GoalError::NotFinite`] servo fault for the first non-finite goal.
    fn refuse_non_finite(&mut self, goals_rad: &[f64]) -> Result<(), BackendError> {
        let Some(k) = goals_rad.iter().position(|g| !g.is_finite()) else {
            return Ok(());
        };
        let id = self.robot.servo_ids[k];
        let e = GoalError::NotFinite {
            joint: k + 1,
            id,
            goal_rad: goals_rad[k],
        };
        let fault = self.servo_fault(id, e.to_string());
        Err(self.hold(vec![fault]))
    }

    /// The fault of a failed exchange with servo `id` while doing `what`: a lost port is
    /// [`Fault::Bus`] with the one wording of [`BusError::PortLost`], anything else a fault of
    /// that servo.
    fn exchange_fault(&self, id: u8, what: &str, e: BusError) -> Fault {
        if e.is_port_lost() {
            Fault::Bus(e.to_string())
        } else {
            self.servo_fault(id, format!("{what}: {e}"))
        }
    }

    fn not_running(&self) -> Option<BackendError> {
        match &self.state {
            State::Running => None,
            State::Idle => Some(config("enable() was not called".into())),
            State::Stopped => Some(config("the backend was stopped".into())),
            State::Holding(f) => Some(BackendError::Fault(f.clone())),
        }
    }

    /// Handles alert bits: reads Hardware Error Status of each alerting servo.
    fn hardware_faults(&mut self, alerts: &[u8]) -> Vec<Fault> {
        let mut faults = Vec::new();
        for &id in alerts {
            let bits = match self.bus.read(id, addr::HARDWARE_ERROR_STATUS, 1) {
                Ok(b) => HardwareErrors(b.first().copied().unwrap_or(0)),
                Err(e) => {
                    let what = "hardware error: alert bit set, Hardware Error Status unreadable";
                    faults.push(self.exchange_fault(id, what, e));
                    continue;
                }
            };
            let _ = self.bus.set_torque(id, false);
            faults.push(self.servo_fault(
                id,
                format!("hardware error: {bits}; servo shut down (torque off)"),
            ));
        }
        faults
    }

    /// Clears the expired watchdog of joints `ks` (index k−1), sets their goals to the present
    /// position `ticks` and re-arms the watchdog; unicast writes, each checked.
    fn recover(&mut self, ks: &[usize], ticks: &[i32]) -> Result<(), Fault> {
        let raw = self.bus_watchdog_raw();
        for &k in ks {
            let id = self.robot.servo_ids[k];
            let (lo, hi) = self.limits_ticks[k];
            let goal = ticks[k].clamp(lo, hi);
            self.silence.sent();
            let steps: [(u16, Vec<u8>, &str); 3] = [
                (addr::BUS_WATCHDOG, vec![0], "clear Bus Watchdog"),
                (
                    addr::GOAL_POSITION,
                    goal.to_le_bytes().to_vec(),
                    "set Goal Position",
                ),
                (addr::BUS_WATCHDOG, vec![raw], "re-arm Bus Watchdog"),
            ];
            for (address, data, what) in steps {
                if let Err(e) = self.bus.write(id, address, &data) {
                    let what = format!("bus watchdog recovery failed at `{what}`");
                    return Err(self.exchange_fault(id, &what, e));
                }
                if address == addr::GOAL_POSITION {
                    self.last_goal_ticks[k] = Some(goal);
                }
            }
            self.watchdog_recoveries += 1;
        }
        Ok(())
    }
}

impl<P: Port> Backend for DynamixelBackend<P> {
    fn name(&self) -> &str {
        "dynamixel"
    }

    fn enable(&mut self) -> Result<(), BackendError> {
        self.check_chain()?;
        for k in 0..self.ids().len() {
            self.configure(k)?;
        }
        let delay_s = f64::from(self.options.return_delay_raw) * ct::units::RETURN_DELAY_S;
        self.bus.transport_mut().options_mut().return_delay_s = delay_s;
        self.arm_and_check()?;
        self.silence.take_longest_s();
        // The step bound starts from the goals start-up set: every servo's present position.
        let start: Option<Vec<f64>> = self
            .last_goal_ticks
            .iter()
            .enumerate()
            .map(|(k, t)| t.map(|t| self.ticks_to_joint(k + 1, t)))
            .collect();
        self.limiter = start.map(|s| StepLimiter::new(&self.robot, &s));
        self.state = State::Running;
        Ok(())
    }

    fn read_joints(&mut self) -> Result<JointReading, BackendError> {
        if let Some(e) = self.not_running() {
            return Err(e);
        }
        let ids = self.robot.servo_ids.clone();
        self.silence.sent();
        let host_silence_s = self.silence.take_longest_s();
        let results = self.bus.sync_read_retrying_with(
            self.options.fast_sync_read,
            addr::INDIRECT_DATA_1,
            self.block.bytes_per_servo(),
            &ids,
        );
        let alerts = self.bus.take_alerts();
        let n = ids.len();
        let mut positions_rad = vec![0.0; n];
        let mut velocities_rad_s = vec![0.0; n];
        let mut ticks = vec![0; n];
        let mut faults = Vec::new();
        let mut expired = Vec::new();
        let raw = self.bus_watchdog_raw();
        for (k, r) in results.into_iter().enumerate() {
            let id = ids[k];
            let block = match r.map(|b| (self.block.parse(&b), b.len())) {
                Ok((Some(b), _)) => b,
                Ok((None, len)) => {
                    faults.push(self.servo_fault(
                        id,
                        format!(
                            "Sync Read answered {len} bytes, expected {}",
                            self.block.bytes_per_servo()
                        ),
                    ));
                    continue;
                }
                Err(e) if e.is_port_lost() => {
                    faults.push(Fault::Bus(e.to_string()));
                    break;
                }
                Err(e) => {
                    faults.push(self.servo_fault(
                        id,
                        format!("{e} (after {} retries)", self.options.read_retries),
                    ));
                    continue;
                }
            };
            let BlockReading {
                torque_enable,
                bus_watchdog_raw,
                velocity_raw,
                position_ticks,
            } = block;
            if alerts.contains(&id) {
                // Shut down by a hardware error: reported below with its bits.
            } else if bus_watchdog_raw == -1 && torque_enable == 1 {
                expired.push(k);
            } else if torque_enable != 1 || bus_watchdog_raw != raw as i8 {
                faults.push(self.servo_fault(
                    id,
                    format!(
                        "reads Torque Enable {torque_enable} and Bus Watchdog \
                         {bus_watchdog_raw} (set 1 and {raw}) without a hardware error: the \
                         servo was reset (power loss, brown-out or a Reboot from elsewhere), \
                         its indirect mapping with it, so its reading is not a measurement"
                    ),
                ));
            }
            ticks[k] = position_ticks;
            positions_rad[k] = self.ticks_to_joint(k + 1, position_ticks);
            velocities_rad_s[k] = ct::velocity_raw_to_rad_s(velocity_raw.unwrap_or(0))
                * f64::from(self.robot.directions[k]);
        }
        faults.extend(self.hardware_faults(&alerts));
        if !expired.is_empty() {
            let expired_ids: Vec<u8> = expired.iter().map(|&k| ids[k]).collect();
            if self.options.recover_watchdog && faults.is_empty() {
                self.recover(&expired, &ticks)
                    .map_err(|f| self.hold(vec![f]))?;
                tracing::warn!(
                    ids = ?expired_ids,
                    watchdog_s = self.bus_watchdog_s(),
                    host_silence_s = ?host_silence_s,
                    "bus watchdog expired; cleared it, goals set to the present positions, re-armed"
                );
            } else {
                faults.push(Fault::Watchdog {
                    joints: expired.iter().map(|&k| k + 1).collect(),
                    ids: expired_ids,
                    watchdog_s: self.bus_watchdog_s(),
                    host_silence_s,
                });
            }
        }
        if !faults.is_empty() {
            return Err(self.hold(faults));
        }
        Ok(JointReading {
            positions_rad,
            velocities_rad_s: self.options.read_velocity.then_some(velocities_rad_s),
        })
    }

    fn command(&mut self, command: Command<'_>) -> Result<(), BackendError> {
        if let Some(e) = self.not_running() {
            return Err(e);
        }
        let n = self.robot.joint_count();
        if command.goals_rad.len() != n {
            return Err(config(format!(
                "{} goals for {n} joints",
                command.goals_rad.len()
            )));
        }
        // A non-finite goal is refused before anything is converted or sent, both as commanded
        // and after the lift mapping has replaced the base pitch goals.
        self.refuse_non_finite(command.goals_rad)?;
        let mut goals = command.goals_rad.to_vec();
        self.last_tilt_rad = Some(lift::apply(&self.robot, command.mode, &mut goals));
        self.refuse_non_finite(&goals)?;
        let Some(limiter) = self.limiter.as_mut() else {
            return Err(config(
                "no starting posture for the per-cycle step bound (enable first)".into(),
            ));
        };
        // Clamp to the joint limits first, so the bound is measured against what is sent.
        for (k, goal) in goals.iter_mut().enumerate() {
            let limit = self.robot.joint_limit_rad(k + 1);
            *goal = goal.clamp(-limit, limit);
        }
        limiter.limit(&mut goals, self.options.cycle_s);
        let mut data = Vec::with_capacity(5 * n);
        let mut ticks_of = Vec::with_capacity(n);
        for (k, goal) in goals.iter().enumerate() {
            let limit = self.robot.joint_limit_rad(k + 1);
            let (lo, hi) = self.limits_ticks[k];
            let ticks = self
                .joint_to_ticks(k + 1, goal.clamp(-limit, limit))
                .clamp(lo, hi);
            data.push(self.robot.servo_ids[k]);
            data.extend_from_slice(&ticks.to_le_bytes());
            ticks_of.push(ticks);
        }
        let watchdog_s = self.bus_watchdog_s();
        if let Some(gap_s) = self.silence.command_sent() {
            if watchdog_s > 0.0 && gap_s > watchdog_s {
                tracing::warn!(
                    gap_s,
                    watchdog_s,
                    "{gap_s:.3} s between two goal commands, longer than the {watchdog_s:.2} s \
                     bus watchdog: the servos may have stopped (checked at the next read)"
                );
            }
        }
        if let Err(e) = self.bus.sync_write(addr::GOAL_POSITION, 4, data) {
            return Err(self.hold(vec![Fault::Bus(e.to_string())]));
        }
        for (last, ticks) in self.last_goal_ticks.iter_mut().zip(ticks_of) {
            *last = Some(ticks);
        }
        Ok(())
    }

    fn advance(&mut self, _dt_s: f64) -> Result<(), BackendError> {
        Ok(())
    }

    fn lift_tilt_rad(&self) -> Option<f64> {
        self.last_tilt_rad
    }

    fn sent_goals_rad(&self) -> Option<&[f64]> {
        self.limiter.as_ref().map(StepLimiter::last_rad)
    }

    fn take_faults(&mut self) -> Vec<Fault> {
        std::mem::take(&mut self.faults)
    }

    /// Holds the present posture: Goal Position := Present Position for every servo that answers
    /// (torque stays on), then stops commanding.
    fn stop(&mut self) -> Result<(), BackendError> {
        if self.state == State::Running {
            let ids = self.robot.servo_ids.clone();
            self.silence.sent();
            let results = self.bus.sync_read(addr::PRESENT_POSITION, 4, &ids);
            let mut data = Vec::new();
            for (id, r) in ids.iter().zip(results) {
                if let Ok(b) = r {
                    data.push(*id);
                    data.extend_from_slice(&b);
                }
            }
            if !data.is_empty() {
                self.bus
                    .sync_write(addr::GOAL_POSITION, 4, data)
                    .map_err(|e| BackendError::Io(e.to_string()))?;
            }
        }
        self.state = State::Stopped;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::dynamixel::emulator::{self, EmulatedChain};
    use crate::robot::tests::second_robot;

    fn backend(robot: Robot) -> Result<DynamixelBackend<emulator::EmulatorPort>, BackendError> {
        let (_, port) = emulator::in_process(EmulatedChain::for_robot(&robot));
        DynamixelBackend::new(robot, port, DynamixelOptions::default())
    }

    #[test]
    fn calibration_round_trips_and_maps_the_limits() {
        let mut r = second_robot();
        r.directions[2] = -1;
        r.zero_offsets_rad[2] = 0.25;
        let b = backend(r.clone()).unwrap();
        for angle in [-1.2, 0.0, 0.7] {
            let t = b.joint_to_ticks(3, angle);
            assert!((b.ticks_to_joint(3, t) - angle).abs() < 2.0 * std::f64::consts::PI / 4096.0);
        }
        // Joint 3 (yaw, limit 1.6 rad) reversed with offset 0.25 rad: servo angles −1.35 ~ 1.85.
        let (lo, hi) = b.limits_ticks()[2];
        assert_eq!((lo, hi), (ct::rad_to_ticks(-1.35), ct::rad_to_ticks(1.85)));
    }

    #[test]
    fn a_calibration_outside_one_turn_is_refused() {
        let mut r = second_robot();
        r.zero_offsets_rad[1] = 2.0; // pitch limit 2.0 rad: 0 ~ 4.0 rad leaves the turn
        let err = backend(r).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(err.contains("joint 2 (servo id 2)"), "{err}");
        let mut r = second_robot();
        r.servo_model = "XM430-W350-R".into();
        assert!(backend(r).is_err());
    }
}
