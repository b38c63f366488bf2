//! [`DynamixelBackend`]: the [`Backend`] trait on a chain of XM540-W270-R servos.
//!
//! ## Start-up ([`Backend::enable`])
//! 1. Ping every id of the robot file and check Model Number 1120; refuse, naming every missing
//!    or foreign servo, before anything is written.
//! 2. With torque off: Operating Mode(11) := 3 (position control) where it differs; Min/Max
//!    Position Limit(52, 48) := the joint limits through the calibration; Return Delay Time(9) :=
//!    0; Bus Watchdog(98) := 0 (clears an old watchdog error) then the configured value; Goal
//!    Position := Present Position (no jump); then Torque Enable(64) := 1.
//!
//! ## Every cycle
//! [`Backend::read_joints`]: one Sync Read of Present Velocity + Present Position (128, 8 bytes;
//! or Present Position alone), failed servos read again once. [`Backend::command`]: the base
//! pitch goals of the mode from [`lift::apply`] replace those joints' goals, goals are
//! clamped to the joint limits, and one Sync Write of Goal Position (116, 4 bytes) is sent.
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
//! - The port disappearing: [`Fault::Bus`] and hold (nothing can be sent anyway).

use super::bus::{Bus, PingInfo};
use super::control_table::{self as ct, addr};
use super::error::{BusError, HardwareErrors};
use super::transport::{Port, Transport, TransportOptions};
use crate::backend::{lift, Backend, BackendError, Command, Fault, JointReading};
use crate::robot::Robot;

/// Tuning of the backend. Every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamixelOptions {
    /// Read Present Velocity together with Present Position (one 8-byte Sync Read instead of a
    /// 4-byte one). Default `true`.
    pub read_velocity: bool,
    /// Bus Watchdog(98) set at start-up (s, rounded to 20 ms units, 1 ~ 127 units; 0 = off).
    /// Default 0.1 s: a host silent for five 20 ms cycles stops the servos.
    pub bus_watchdog_s: f64,
    /// Return Delay Time(9) set at start-up (2 µs units, 0 ~ 254). Default 0.
    pub return_delay_raw: u8,
    /// Repeats of a read or ping after a timeout or CRC error (never of a write). Default 1.
    pub read_retries: u32,
    /// Baud rate and deadline margin; `baud` is taken from the robot file by the constructors.
    pub transport: TransportOptions,
}

impl Default for DynamixelOptions {
    fn default() -> Self {
        DynamixelOptions {
            read_velocity: true,
            bus_watchdog_s: 0.1,
            return_delay_raw: 0,
            read_retries: 1,
            transport: TransportOptions::default(),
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
}

#[cfg(unix)]
impl DynamixelBackend<serialport::TTYPort> {
    /// Opens the serial device at the robot file's baud rate and lowers the USB latency timer
    /// where possible (see [`super::transport::set_low_latency`]).
    pub fn open(robot: Robot, path: &str, options: DynamixelOptions) -> Result<Self, BackendError> {
        let port = super::transport::open_tty(path, robot.baud)
            .map_err(|e| BackendError::Io(e.to_string()))?;
        let outcome = super::transport::set_low_latency(path);
        tracing::info!(?outcome, "USB latency timer");
        Self::new(robot, port, options)
    }
}

fn config(message: String) -> BackendError {
    BackendError::Config(message)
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
        })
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

    fn setup_error(&self, id: u8, what: &str, e: BusError) -> BackendError {
        config(format!(
            "servo id {id} (joint {}): {what}: {e}",
            self.joint_of(id)
        ))
    }

    fn check_chain(&mut self) -> Result<(), BackendError> {
        let mut problems = Vec::new();
        for k in 0..self.ids().len() {
            let id = self.ids()[k];
            match self.bus.ping(id) {
                Ok(PingInfo { model, .. }) if model == ct::XM540_W270_MODEL => {}
                Ok(PingInfo { model, .. }) => problems.push(format!(
                    "servo id {id} (joint {}) is model number {model}, the robot file says {} \
                     (model number {})",
                    k + 1,
                    ct::XM540_W270_NAME,
                    ct::XM540_W270_MODEL
                )),
                Err(e) => problems.push(format!(
                    "servo id {id} (joint {}) does not answer Ping at {} bit/s: {e}",
                    k + 1,
                    self.robot.baud
                )),
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(config(format!(
                "refusing to start: {}",
                problems.join("; ")
            )))
        }
    }

    fn configure(&mut self, k: usize) -> Result<(), BackendError> {
        let id = self.ids()[k];
        let (lo, hi) = self.limits_ticks[k];
        let w = |s: &mut Self, address: u16, data: &[u8], what: &str| {
            s.bus
                .write(id, address, data)
                .map_err(|e| s.setup_error(id, what, e))
        };
        w(self, addr::TORQUE_ENABLE, &[0], "torque off")?;
        let mode = self
            .bus
            .read(id, addr::OPERATING_MODE, 1)
            .map_err(|e| self.setup_error(id, "read Operating Mode", e))?;
        if mode.first() != Some(&ct::POSITION_CONTROL_MODE) {
            w(
                self,
                addr::OPERATING_MODE,
                &[ct::POSITION_CONTROL_MODE],
                "set position control",
            )?;
        }
        w(
            self,
            addr::MAX_POSITION_LIMIT,
            &hi.to_le_bytes(),
            "set Max Position Limit",
        )?;
        w(
            self,
            addr::MIN_POSITION_LIMIT,
            &lo.to_le_bytes(),
            "set Min Position Limit",
        )?;
        let delay = self.options.return_delay_raw.min(254);
        w(
            self,
            addr::RETURN_DELAY_TIME,
            &[delay],
            "set Return Delay Time",
        )?;
        let watchdog = (self.options.bus_watchdog_s / ct::units::WATCHDOG_S).round();
        let watchdog = if watchdog <= 0.0 {
            0
        } else {
            watchdog.min(127.0) as u8
        };
        w(self, addr::BUS_WATCHDOG, &[0], "clear Bus Watchdog")?;
        w(self, addr::BUS_WATCHDOG, &[watchdog], "set Bus Watchdog")?;
        let present = self
            .bus
            .read(id, addr::PRESENT_POSITION, 4)
            .map_err(|e| self.setup_error(id, "read Present Position", e))?;
        let p = i32::from_le_bytes([present[0], present[1], present[2], present[3]]).clamp(lo, hi);
        w(
            self,
            addr::GOAL_POSITION,
            &p.to_le_bytes(),
            "set Goal Position",
        )?;
        self.last_goal_ticks[k] = Some(p);
        w(self, addr::TORQUE_ENABLE, &[1], "torque on")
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

    fn not_running(&self) -> Option<BackendError> {
        match &self.state {
            State::Running => None,
            State::Idle => Some(config("enable() was not called".into())),
            State::Stopped => Some(config("the backend was stopped".into())),
            State::Holding(f) => Some(BackendError::Fault(f.clone())),
        }
    }

    /// Handles alert bits: reads Hardware Error Status of each alerting servo.
    fn hardware_faults(&mut self) -> Vec<Fault> {
        let mut faults = Vec::new();
        for id in self.bus.take_alerts() {
            let what = match self.bus.read(id, addr::HARDWARE_ERROR_STATUS, 1) {
                Ok(b) => format!(
                    "{}; servo shut down (torque off)",
                    HardwareErrors(b.first().copied().unwrap_or(0))
                ),
                Err(e) => format!("alert bit set, Hardware Error Status unreadable: {e}"),
            };
            let _ = self.bus.set_torque(id, false);
            faults.push(self.servo_fault(id, format!("hardware error: {what}")));
        }
        faults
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
        self.state = State::Running;
        Ok(())
    }

    fn read_joints(&mut self) -> Result<JointReading, BackendError> {
        if let Some(e) = self.not_running() {
            return Err(e);
        }
        let (address, length) = if self.options.read_velocity {
            (addr::PRESENT_VELOCITY, 8)
        } else {
            (addr::PRESENT_POSITION, 4)
        };
        let ids = self.robot.servo_ids.clone();
        let results = self.bus.sync_read_retrying(address, length, &ids);
        let n = ids.len();
        let mut positions_rad = vec![0.0; n];
        let mut velocities_rad_s = vec![0.0; n];
        let mut faults = Vec::new();
        for (k, r) in results.into_iter().enumerate() {
            match r {
                Ok(b) => {
                    let (v, p) = if length == 8 {
                        (
                            i32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                            i32::from_le_bytes([b[4], b[5], b[6], b[7]]),
                        )
                    } else {
                        (0, i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                    };
                    positions_rad[k] = self.ticks_to_joint(k + 1, p);
                    velocities_rad_s[k] =
                        ct::velocity_raw_to_rad_s(v) * f64::from(self.robot.directions[k]);
                }
                Err(e) if e.is_port_gone() => {
                    faults.push(Fault::Bus(e.to_string()));
                    break;
                }
                Err(e) => {
                    faults.push(self.servo_fault(
                        ids[k],
                        format!("{e} (after {} retries)", self.options.read_retries),
                    ));
                }
            }
        }
        faults.extend(self.hardware_faults());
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
        let mut goals = command.goals_rad.to_vec();
        lift::apply(&self.robot, command.mode, &mut goals);
        let mut data = Vec::with_capacity(5 * n);
        for (k, goal) in goals.iter().enumerate() {
            let limit = self.robot.joint_limit_rad(k + 1);
            let goal = if goal.is_finite() {
                goal.clamp(-limit, limit)
            } else {
                0.0
            };
            let (lo, hi) = self.limits_ticks[k];
            let ticks = self.joint_to_ticks(k + 1, goal).clamp(lo, hi);
            data.push(self.robot.servo_ids[k]);
            data.extend_from_slice(&ticks.to_le_bytes());
            self.last_goal_ticks[k] = Some(ticks);
        }
        if let Err(e) = self.bus.sync_write(addr::GOAL_POSITION, 4, data) {
            let fault = Fault::Bus(format!("{e}"));
            return Err(self.hold(vec![fault]));
        }
        Ok(())
    }

    fn advance(&mut self, _dt_s: f64) -> Result<(), BackendError> {
        Ok(())
    }

    fn take_faults(&mut self) -> Vec<Fault> {
        std::mem::take(&mut self.faults)
    }

    /// Holds the present posture: Goal Position := Present Position for every servo that answers
    /// (torque stays on), then stops commanding.
    fn stop(&mut self) -> Result<(), BackendError> {
        if self.state == State::Running {
            let ids = self.robot.servo_ids.clone();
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
