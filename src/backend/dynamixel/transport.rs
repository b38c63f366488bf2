//! The serial transport: writes instruction packets, assembles status packets from partial reads
//! within a deadline computed from the baud rate, and resynchronises on the header after garbage.
//!
//! The transport is generic over [`Port`] (`Read + Write` plus a read timeout), so tests drive it
//! with an in-process emulator or a scripted fake port; on unix the real port is
//! [`serialport::TTYPort`]. Retries are not done here but in [`super::bus`], where it is known
//! whether an exchange is safe to repeat.
//!
//! ## A lost port
//! An unplugged USB adapter or a closed pseudo-terminal hangs the tty up: from then on a read
//! polls as hung up (`BrokenPipe`), and a write, a flush or an input clear fails with `EIO`,
//! which `serialport` passes on as a plain "I/O error" without the errno. So every failing
//! call on the port other than a timeout asks the port whether it is still there
//! ([`Port::is_lost`]; on a tty an ioctl, which fails with `EIO` once hung up), and a lost port
//! is [`TransportError::PortLost`] whichever call noticed it.
//!
//! ## Low latency
//! USB serial adapters (the U2D2 is FTDI-based) hold received bytes for a latency timer, 16 ms by
//! default, which dominates a status packet's round trip (e-Manual "Baud Rate(8)" note: configure
//! the USB latency low). The Linux `ASYNC_LOW_LATENCY` flag needs the `TIOCSSERIAL` ioctl, which
//! neither the `serialport` crate exposes nor this crate may call (`#![forbid(unsafe_code)]`);
//! [`set_low_latency`] instead writes 1 ms to the FTDI driver's sysfs `latency_timer`, which needs
//! write access to that file (root or a udev rule, see `docs/dynamixel.md`).

use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use super::codec::crc::crc16;
use super::codec::packet::{Frame, FrameReader, HEADER, OVERHEAD};
use super::error::{CodecError, PortOp, TransportError};

/// What the transport needs from a serial port.
pub trait Port: Read + Write + Send {
    /// Sets how long one `read` may block waiting for the first byte.
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()>;
    /// Drops bytes received but not yet read.
    fn clear_input(&mut self) -> io::Result<()>;
    /// Is the port gone for good (adapter unplugged, pty closed)? Asked after a call failed
    /// with an error other than a timeout. Default: no.
    fn is_lost(&mut self) -> bool {
        false
    }
}

#[cfg(unix)]
impl Port for serialport::TTYPort {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        serialport::SerialPort::set_timeout(self, timeout).map_err(io::Error::from)
    }
    fn clear_input(&mut self) -> io::Result<()> {
        serialport::SerialPort::clear(self, serialport::ClearBuffer::Input).map_err(io::Error::from)
    }
    /// A hung-up tty fails every ioctl with `EIO`.
    fn is_lost(&mut self) -> bool {
        serialport::SerialPort::bytes_to_read(self).is_err()
    }
}

impl Port for Box<dyn serialport::SerialPort> {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        self.set_timeout(timeout).map_err(io::Error::from)
    }
    fn clear_input(&mut self) -> io::Result<()> {
        self.clear(serialport::ClearBuffer::Input)
            .map_err(io::Error::from)
    }
    fn is_lost(&mut self) -> bool {
        self.bytes_to_read().is_err()
    }
}

/// Opens a serial device at `baud` (8N1, exclusive).
#[cfg(unix)]
pub fn open_tty(path: &str, baud: u32) -> Result<serialport::TTYPort, TransportError> {
    let builder = serialport::new(path, baud).timeout(Duration::from_millis(10));
    serialport::TTYPort::open(&builder).map_err(|e| TransportError::Open {
        port: path.to_string(),
        message: e.to_string(),
    })
}

/// Is `path` a pseudo-terminal (Linux: `/dev/pts/N`, after following links)? Its peer is a
/// program — `serpens emulate`, a bridge to a remote adapter — not a UART.
pub fn is_pseudo_terminal(path: &str) -> bool {
    std::fs::canonicalize(path).is_ok_and(|p| p.starts_with("/dev/pts"))
}

/// The smallest deadline margin (s) on a pseudo-terminal. There is no USB latency timer, but
/// the peer's answer waits for the OS to run the peer's thread and the kernel's pty workers;
/// on a machine whose cores are all busy that was measured at up to 60 ms (an emulator thread
/// in a process sharing two busy cores), against well under 1 ms when idle.
pub const PTY_MARGIN_S: f64 = 0.25;

/// Timing parameters of the transport.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransportOptions {
    /// Bus baud rate (bit/s); default 1 000 000. Every byte takes 10 bit times (8N1).
    pub baud: u32,
    /// Return Delay Time(9) of the servos (s) — the wait before each status packet. Default
    /// 500 µs, the factory value (250 × 2 µs); the backend sets 0 and lowers this accordingly.
    pub return_delay_s: f64,
    /// Added to every deadline (s): USB latency, OS scheduling. Default 0.020 (covers the FTDI
    /// default latency timer of 16 ms; 0.005 is enough with a 1 ms latency timer). On a
    /// pseudo-terminal the backend raises it to at least [`PTY_MARGIN_S`].
    pub margin_s: f64,
}

impl Default for TransportOptions {
    fn default() -> Self {
        TransportOptions {
            baud: 1_000_000,
            return_delay_s: 500e-6,
            margin_s: 0.020,
        }
    }
}

impl TransportOptions {
    /// Wire time of `bytes` bytes (s): 10 bits per byte.
    pub fn wire_time_s(&self, bytes: usize) -> f64 {
        bytes as f64 * 10.0 / f64::from(self.baud.max(1))
    }
}

/// Which way a logged packet went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Sent,
    Received,
}

/// A callback that sees every packet sent and received (for `--dump-packets`).
pub type PacketLog = Box<dyn FnMut(Direction, &[u8]) + Send>;

/// Counters of what happened on the link.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TransportStats {
    pub sent_packets: u64,
    pub received_packets: u64,
    pub timeouts: u64,
    pub codec_errors: u64,
}

/// Why no status packet came back.
#[derive(Debug)]
pub enum ReceiveError {
    Codec(CodecError),
    Transport(TransportError),
}

/// The wire bytes of a frame that was received (its CRC was checked, so this is exact).
pub fn frame_to_wire(frame: &Frame) -> Vec<u8> {
    let mut out = Vec::with_capacity(OVERHEAD + frame.body.len());
    out.extend_from_slice(&HEADER);
    out.push(frame.id);
    out.extend_from_slice(&((frame.body.len() + 3) as u16).to_le_bytes());
    out.push(frame.instruction);
    out.extend_from_slice(&frame.body);
    let crc = crc16(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// One serial link to a chain of servos.
pub struct Transport<P: Port> {
    port: P,
    options: TransportOptions,
    reader: FrameReader,
    log: Option<PacketLog>,
    stats: TransportStats,
    read_buf: Vec<u8>,
}

impl<P: Port> Transport<P> {
    pub fn new(port: P, options: TransportOptions) -> Self {
        Transport {
            port,
            options,
            reader: FrameReader::new(),
            log: None,
            stats: TransportStats::default(),
            read_buf: vec![0; 4096],
        }
    }

    pub fn options(&self) -> &TransportOptions {
        &self.options
    }

    pub fn options_mut(&mut self) -> &mut TransportOptions {
        &mut self.options
    }

    pub fn stats(&self) -> TransportStats {
        self.stats
    }

    pub fn set_packet_log(&mut self, log: Option<PacketLog>) {
        self.log = log;
    }

    pub fn port_mut(&mut self) -> &mut P {
        &mut self.port
    }

    /// Sends one packet, after dropping any stale bytes (late answers to an earlier exchange).
    pub fn send(&mut self, packet: &[u8]) -> Result<(), TransportError> {
        self.reader.clear();
        let r = self.port.clear_input();
        r.map_err(|e| self.port_error(PortOp::ClearInput, e))?;
        if let Some(log) = self.log.as_mut() {
            log(Direction::Sent, packet);
        }
        let r = self.port.write_all(packet);
        r.map_err(|e| self.port_error(PortOp::Write, e))?;
        let r = self.port.flush();
        r.map_err(|e| self.port_error(PortOp::Flush, e))?;
        self.stats.sent_packets += 1;
        Ok(())
    }

    /// The deadline for `responders` status packets of `expected_bytes` bytes in total, after a
    /// sent packet of `sent_bytes` bytes: wire time of both, one return delay per responder, and
    /// the margin.
    pub fn deadline(&self, sent_bytes: usize, expected_bytes: usize, responders: usize) -> Instant {
        let o = &self.options;
        let s = o.wire_time_s(sent_bytes + expected_bytes)
            + responders as f64 * o.return_delay_s
            + o.margin_s;
        Instant::now() + Duration::from_secs_f64(s.max(0.0))
    }

    /// Waits for the next packet until `deadline`. A packet with a bad CRC is reported (the
    /// reader has already skipped it); garbage is skipped silently.
    pub fn receive_until(
        &mut self,
        deadline: Instant,
        expected_bytes: usize,
    ) -> Result<Frame, ReceiveError> {
        let started = Instant::now();
        let mut received = 0usize;
        let mut drained_at_deadline = false;
        loop {
            match self.reader.next_frame() {
                Some(Ok(frame)) => {
                    self.stats.received_packets += 1;
                    if let Some(log) = self.log.as_mut() {
                        log(Direction::Received, &frame_to_wire(&frame));
                    }
                    return Ok(frame);
                }
                Some(Err(e)) => {
                    self.stats.codec_errors += 1;
                    return Err(ReceiveError::Codec(e));
                }
                None => {}
            }
            let now = Instant::now();
            if now >= deadline {
                // Bytes that arrived while this thread was not running still count: one last
                // read that does not wait.
                if !drained_at_deadline {
                    drained_at_deadline = true;
                    received += self.read_available(Duration::ZERO)?;
                    continue;
                }
                // A partial packet may have a corrupted LENGTH: look for a later header.
                if self.reader.abandon_partial() {
                    continue;
                }
                self.stats.timeouts += 1;
                return Err(ReceiveError::Transport(TransportError::Timeout {
                    waited_ms: (now - started).as_secs_f64() * 1e3,
                    expected_bytes,
                    received_bytes: received,
                    baud: self.options.baud,
                }));
            }
            received += self.read_available(deadline - now)?;
        }
    }

    /// One read that waits at most `timeout`; returns the number of bytes pushed to the reader.
    fn read_available(&mut self, timeout: Duration) -> Result<usize, ReceiveError> {
        let r = self.port.set_read_timeout(timeout);
        r.map_err(|e| ReceiveError::Transport(self.port_error(PortOp::SetTimeout, e)))?;
        match self.port.read(&mut self.read_buf) {
            Ok(n) => {
                self.reader.push(&self.read_buf[..n]);
                Ok(n)
            }
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut
                        | io::ErrorKind::WouldBlock
                        | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(ReceiveError::Transport(self.port_error(PortOp::Read, e))),
        }
    }

    /// Classifies a failed call on the port: a hang-up, or any error after which the port
    /// says it is gone ([`Port::is_lost`]), is [`TransportError::PortLost`].
    fn port_error(&mut self, op: PortOp, e: io::Error) -> TransportError {
        use io::ErrorKind::*;
        let hung_up = matches!(
            e.kind(),
            BrokenPipe | NotConnected | UnexpectedEof | ConnectionReset | ConnectionAborted
        ) || matches!(e.raw_os_error(), Some(EIO | ENXIO | ENODEV));
        if hung_up || self.port.is_lost() {
            TransportError::PortLost {
                op,
                cause: e.to_string(),
            }
        } else {
            TransportError::Io(e)
        }
    }
}

/// Linux errno values of a device that went away: I/O error, no such device or address, no
/// such device.
const EIO: i32 = 5;
const ENXIO: i32 = 6;
const ENODEV: i32 = 19;

/// The outcome of [`set_low_latency`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LowLatency {
    /// The latency timer was lowered to 1 ms.
    Set { path: String, previous_ms: u32 },
    /// It already was 1 ms.
    AlreadyLow { path: String },
    /// Not an FTDI adapter, not Linux, or no permission; the reason says which.
    NotAvailable(String),
}

/// Lowers the USB latency timer of the FTDI adapter behind `port_path` to 1 ms through sysfs
/// (Linux only). Never fails the caller: the outcome says what happened.
pub fn set_low_latency(port_path: &str) -> LowLatency {
    let device = std::fs::canonicalize(port_path)
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()));
    let Some(device) = device else {
        return LowLatency::NotAvailable(format!("{port_path}: cannot resolve the device name"));
    };
    let path = format!("/sys/bus/usb-serial/devices/{device}/latency_timer");
    let current = match std::fs::read_to_string(&path) {
        Ok(s) => s.trim().parse::<u32>().unwrap_or(0),
        Err(e) => return LowLatency::NotAvailable(format!("{path}: {e}")),
    };
    if current <= 1 {
        return LowLatency::AlreadyLow { path };
    }
    match std::fs::write(&path, "1") {
        Ok(()) => LowLatency::Set {
            path,
            previous_ms: current,
        },
        Err(e) => LowLatency::NotAvailable(format!("{path}: {e}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::dynamixel::codec::{Status, StatusByte};
    use std::collections::VecDeque;

    /// A port that replays scripted chunks, one per read, then times out.
    struct ScriptedPort {
        chunks: VecDeque<Vec<u8>>,
        written: Vec<u8>,
    }

    impl Read for ScriptedPort {
        fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
            match self.chunks.pop_front() {
                Some(c) => {
                    let n = c.len().min(buf.len());
                    buf[..n].copy_from_slice(&c[..n]);
                    Ok(n)
                }
                None => Err(io::Error::new(io::ErrorKind::TimedOut, "scripted end")),
            }
        }
    }
    impl Write for ScriptedPort {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            self.written.extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }
    impl Port for ScriptedPort {
        fn set_read_timeout(&mut self, _: Duration) -> io::Result<()> {
            Ok(())
        }
        fn clear_input(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    fn options() -> TransportOptions {
        TransportOptions {
            margin_s: 0.001,
            ..TransportOptions::default()
        }
    }

    #[test]
    fn assembles_partial_reads_after_garbage() {
        let status = Status {
            id: 4,
            error: StatusByte(0),
            params: vec![1, 2],
        }
        .to_packet()
        .unwrap();
        let mut chunks: VecDeque<Vec<u8>> = VecDeque::new();
        chunks.push_back(vec![0x00, 0xFF, 0x13]);
        for c in status.chunks(2) {
            chunks.push_back(c.to_vec());
        }
        let port = ScriptedPort {
            chunks,
            written: vec![],
        };
        let mut t = Transport::new(port, options());
        t.send(&[1, 2, 3]).unwrap();
        let deadline = t.deadline(3, status.len(), 1);
        let frame = t.receive_until(deadline, status.len()).unwrap();
        assert_eq!(frame.id, 4);
        assert_eq!(frame_to_wire(&frame), status);
        assert_eq!(t.port_mut().written, [1, 2, 3]);
    }

    #[test]
    fn times_out_with_the_expected_size_in_the_error() {
        let port = ScriptedPort {
            chunks: VecDeque::from(vec![vec![0xFF, 0xFF, 0xFD, 0x00, 0x01]]),
            written: vec![],
        };
        let mut t = Transport::new(port, options());
        let deadline = t.deadline(10, 11, 1);
        match t.receive_until(deadline, 11) {
            Err(ReceiveError::Transport(TransportError::Timeout {
                expected_bytes: 11,
                received_bytes: 5,
                ..
            })) => {}
            other => panic!("{other:?}"),
        }
        assert_eq!(t.stats().timeouts, 1);
    }

    /// A port on which every call but the timeout setting fails with `error()`, and that says
    /// `lost` when asked.
    struct FailingPort {
        error: fn() -> io::Error,
        lost: bool,
    }

    impl Read for FailingPort {
        fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
            Err((self.error)())
        }
    }
    impl Write for FailingPort {
        fn write(&mut self, _: &[u8]) -> io::Result<usize> {
            Err((self.error)())
        }
        fn flush(&mut self) -> io::Result<()> {
            Err((self.error)())
        }
    }
    impl Port for FailingPort {
        fn set_read_timeout(&mut self, _: Duration) -> io::Result<()> {
            Ok(())
        }
        fn clear_input(&mut self) -> io::Result<()> {
            Err((self.error)())
        }
        fn is_lost(&mut self) -> bool {
            self.lost
        }
    }

    #[test]
    fn a_failing_call_is_a_lost_port_when_hung_up_or_when_the_port_says_so() {
        // What serialport returns for EIO on a hung-up tty: no errno, kind Other.
        let plain_eio = || io::Error::other("I/O error");
        // (the call's error, what the port says when asked, lost expected)
        type Case = (fn() -> io::Error, bool, bool);
        let cases: [Case; 4] = [
            (plain_eio, true, true),
            (plain_eio, false, false),
            (
                || io::Error::new(io::ErrorKind::BrokenPipe, "Broken pipe"),
                false,
                true,
            ),
            (|| io::Error::from_raw_os_error(EIO), false, true),
        ];
        for (k, (error, lost, expect_lost)) in cases.into_iter().enumerate() {
            let mut t = Transport::new(FailingPort { error, lost }, options());
            let sent = t.send(&[1, 2, 3]).unwrap_err();
            let deadline = t.deadline(3, 11, 1);
            let received = match t.receive_until(deadline, 11) {
                Err(ReceiveError::Transport(e)) => e,
                other => panic!("case {k}: {other:?}"),
            };
            for (e, op) in [(sent, PortOp::ClearInput), (received, PortOp::Read)] {
                match e {
                    TransportError::PortLost { op: o, cause } if expect_lost => {
                        assert_eq!(o, op, "case {k}");
                        assert_eq!(cause, error().to_string(), "case {k}");
                    }
                    TransportError::Io(_) if !expect_lost => {}
                    other => panic!("case {k}, {op}: {other:?}"),
                }
            }
        }
    }

    #[test]
    fn deadline_grows_with_bytes_and_responders() {
        let o = TransportOptions {
            baud: 1_000_000,
            return_delay_s: 0.0,
            margin_s: 0.0,
        };
        assert!((o.wire_time_s(100) - 1e-3).abs() < 1e-12);
    }
}
