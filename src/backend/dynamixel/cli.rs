//! `serpens servo …` and `serpens emulate …`: clap types and handlers. The binary only parses
//! arguments and maps errors to exit codes (style: ripgrep); the work is here.

use std::io::Write;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use thiserror::Error;

use super::bus::Bus;
use super::codec::hex;
use super::control_table::{self as ct, addr, Register};
use super::emulator::{EmulatedChain, PtyServer};
use super::error::{BusError, TransportError};
use super::transport::{open_tty, Direction, Transport, TransportOptions};
use crate::robot::{Robot, RobotError};

/// The serial port to use.
#[derive(Debug, Clone, clap::Args)]
pub struct PortArgs {
    /// Serial device, e.g. /dev/ttyUSB0 (or the pty `serpens emulate` prints).
    #[arg(long)]
    pub port: String,
    /// Bus baud rate (bit/s).
    #[arg(long, default_value_t = 1_000_000)]
    pub baud: u32,
    /// Print every packet sent (`> `) and received (`< `) as hex bytes, one per line.
    #[arg(long)]
    pub dump_packets: bool,
}

/// A register by name, or a raw address and size.
#[derive(Debug, Clone, clap::Args)]
pub struct RegisterArgs {
    /// Register name from the XM540-W270 control table, e.g. present_position.
    #[arg(conflicts_with_all = ["addr", "size"], required_unless_present = "addr")]
    pub register: Option<String>,
    /// Start address (with --size instead of a name).
    #[arg(long, requires = "size")]
    pub addr: Option<u16>,
    /// Number of bytes (1, 2 or 4 to print a number).
    #[arg(long, requires = "addr")]
    pub size: Option<u16>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

/// `serpens servo …`: bring-up and diagnosis of a Dynamixel bus.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum ServoCommand {
    /// Broadcast ping: list every servo that answers.
    Scan {
        #[command(flatten)]
        port: PortArgs,
    },
    /// Ping one servo: model number and firmware.
    Ping {
        #[command(flatten)]
        port: PortArgs,
        #[arg(long)]
        id: u8,
    },
    /// Read a register; printed raw and in physical units.
    Read {
        #[command(flatten)]
        port: PortArgs,
        #[arg(long)]
        id: u8,
        #[command(flatten)]
        register: RegisterArgs,
    },
    /// Write a raw value to a register (EEPROM registers need torque off).
    Write {
        #[command(flatten)]
        port: PortArgs,
        #[arg(long)]
        id: u8,
        #[command(flatten)]
        register: RegisterArgs,
        /// Raw value in the register's unit (e.g. ticks for goal_position).
        #[arg(long, allow_hyphen_values = true)]
        value: i64,
    },
    /// Torque Enable(64) on or off.
    Torque {
        #[command(flatten)]
        port: PortArgs,
        #[arg(long)]
        id: u8,
        #[arg(value_enum)]
        state: OnOff,
    },
    /// Reboot a servo (clears a hardware-error shutdown).
    Reboot {
        #[command(flatten)]
        port: PortArgs,
        #[arg(long)]
        id: u8,
    },
}

/// `serpens emulate`: serve an emulated chain on a pseudo-terminal until killed.
#[derive(Debug, Clone, clap::Args)]
pub struct EmulateArgs {
    /// Robot description file; the chain has its servo ids.
    #[arg(long)]
    pub robot: PathBuf,
    /// Baud rate the servos are set to (default: the robot file's).
    #[arg(long)]
    pub baud: Option<u32>,
}

/// Why a command failed.
#[derive(Debug, Error)]
pub enum CliError {
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error("{0}")]
    Usage(String),
    #[error("output: {0}")]
    Io(#[from] std::io::Error),
}

type Dump = Arc<Mutex<Vec<(Direction, Vec<u8>)>>>;

struct Session {
    bus: Bus<serialport::TTYPort>,
    dump: Option<Dump>,
}

impl Session {
    fn open(p: &PortArgs) -> Result<Self, CliError> {
        let port = open_tty(&p.port, p.baud)?;
        // Interactive use: a generous margin (50 ms) costs nothing a person notices and keeps a
        // busy machine or a slow adapter from turning a late answer into an error.
        let options = TransportOptions {
            baud: p.baud,
            margin_s: 0.050,
            ..TransportOptions::default()
        };
        let mut transport = Transport::new(port, options);
        let dump = p.dump_packets.then(Dump::default);
        if let Some(d) = dump.clone() {
            transport.set_packet_log(Some(Box::new(move |dir, bytes: &[u8]| {
                if let Ok(mut v) = d.lock() {
                    v.push((dir, bytes.to_vec()));
                }
            })));
        }
        Ok(Session {
            bus: Bus::new(transport),
            dump,
        })
    }

    /// Prints the packets of the last exchange.
    fn flush(&self, out: &mut dyn Write) -> Result<(), CliError> {
        if let Some(d) = &self.dump {
            let lines: Vec<_> = d
                .lock()
                .map(|mut v| v.drain(..).collect())
                .unwrap_or_default();
            for (dir, bytes) in lines {
                let p = if dir == Direction::Sent { ">" } else { "<" };
                writeln!(out, "{p} {}", hex(&bytes))?;
            }
        }
        Ok(())
    }

    fn run<T>(
        &mut self,
        out: &mut dyn Write,
        f: impl FnOnce(&mut Bus<serialport::TTYPort>) -> Result<T, BusError>,
    ) -> Result<T, CliError> {
        let r = f(&mut self.bus);
        self.flush(out)?;
        Ok(r?)
    }
}

fn resolve(r: &RegisterArgs) -> Result<(u16, u16, Option<&'static Register>), CliError> {
    match (&r.register, r.addr, r.size) {
        (Some(name), _, _) => ct::by_name(name)
            .map(|reg| (reg.address, reg.size, Some(reg)))
            .ok_or_else(|| {
                let names: Vec<&str> = ct::XM540_W270.iter().map(|r| r.name).collect();
                CliError::Usage(format!(
                    "no register `{name}` in the XM540-W270 control table; known: {}",
                    names.join(", ")
                ))
            }),
        (None, Some(a), Some(s)) if s > 0 => Ok((a, s, ct::at(a).filter(|reg| reg.size == s))),
        _ => Err(CliError::Usage(
            "give a register name, or --addr and --size (size > 0)".into(),
        )),
    }
}

/// `name (address, size bytes) = raw [= physical unit]`.
fn describe(address: u16, bytes: &[u8], reg: Option<&Register>) -> String {
    match reg.and_then(|r| r.decode(bytes).map(|v| (r, v))) {
        Some((r, raw)) => {
            let physical = if r.unit == ct::Unit::None {
                String::new()
            } else {
                format!(" = {:.6} {}", r.unit.to_physical(raw), r.unit.si_symbol())
            };
            format!(
                "{} ({}, {} bytes) = {raw}{physical}",
                r.name, r.address, r.size
            )
        }
        None => format!("address {address}, {} bytes = {}", bytes.len(), hex(bytes)),
    }
}

/// Runs one `serpens servo` command; returns the exit code.
pub fn run_servo(cmd: &ServoCommand, out: &mut dyn Write) -> Result<i32, CliError> {
    match cmd {
        ServoCommand::Scan { port } => {
            let mut s = Session::open(port)?;
            let found = s.run(out, |b| b.scan())?;
            for info in &found {
                let model = if info.model == ct::XM540_W270_MODEL {
                    ct::XM540_W270_NAME.to_string()
                } else {
                    format!("model {}", info.model)
                };
                writeln!(
                    out,
                    "id {}: {model} (model number {}), firmware {}",
                    info.id, info.model, info.firmware
                )?;
            }
            writeln!(
                out,
                "{} servo(s) at {} bit/s on {}",
                found.len(),
                port.baud,
                port.port
            )?;
            Ok(if found.is_empty() { 1 } else { 0 })
        }
        ServoCommand::Ping { port, id } => {
            let mut s = Session::open(port)?;
            let info = s.run(out, |b| b.ping(*id))?;
            writeln!(
                out,
                "id {}: model number {}, firmware {}",
                info.id, info.model, info.firmware
            )?;
            Ok(0)
        }
        ServoCommand::Read { port, id, register } => {
            let (address, size, reg) = resolve(register)?;
            let mut s = Session::open(port)?;
            let bytes = s.run(out, |b| b.read(*id, address, size))?;
            writeln!(out, "servo {id}: {}", describe(address, &bytes, reg))?;
            Ok(0)
        }
        ServoCommand::Write {
            port,
            id,
            register,
            value,
        } => {
            let (address, size, reg) = resolve(register)?;
            let data = value.to_le_bytes();
            let data = data
                .get(..usize::from(size))
                .ok_or_else(|| CliError::Usage(format!("--size {size}: at most 8 bytes")))?;
            let mut s = Session::open(port)?;
            s.run(out, |b| b.write(*id, address, data))?;
            writeln!(out, "servo {id}: wrote {}", describe(address, data, reg))?;
            Ok(0)
        }
        ServoCommand::Torque { port, id, state } => {
            let mut s = Session::open(port)?;
            let on = *state == OnOff::On;
            s.run(out, |b| b.write(*id, addr::TORQUE_ENABLE, &[u8::from(on)]))?;
            writeln!(out, "servo {id}: torque {}", if on { "on" } else { "off" })?;
            Ok(0)
        }
        ServoCommand::Reboot { port, id } => {
            let mut s = Session::open(port)?;
            s.run(out, |b| b.reboot(*id))?;
            writeln!(out, "servo {id}: rebooted")?;
            Ok(0)
        }
    }
}

/// Serves the robot's chain on a pty: prints the pty path as the first line of stdout, then runs
/// until the process is killed.
pub fn run_emulate(args: &EmulateArgs) -> Result<(), CliError> {
    let robot = Robot::load(&args.robot)?;
    let baud = args.baud.unwrap_or(robot.baud);
    let chain = EmulatedChain::new(&robot.servo_ids, baud);
    let shared = Arc::new(Mutex::new(chain));
    let server = PtyServer::start(shared)?;
    let mut stdout = std::io::stdout();
    writeln!(stdout, "{}", server.path)?;
    stdout.flush()?;
    eprintln!(
        "serpens emulate: {} emulated {} (ids {:?}) at {baud} bit/s on {}; Ctrl-C to stop",
        robot.servo_ids.len(),
        ct::XM540_W270_NAME,
        robot.servo_ids,
        server.path
    );
    server.wait();
    Ok(())
}
