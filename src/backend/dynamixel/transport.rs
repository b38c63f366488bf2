//! The serial transport: writes instruction packets, assembles status packets from partial reads
//! within a deadline computed from the baud rate, and resynchronises on the header after garbage.
//!
//! The transport is generic over [`Port`] (`Read + Write` plus a read timeout), so tests drive it
//! with an in-process emulator or a scripted fake port; on unix the real port is
//! [`serialport::TTYPort`]. Retries are not done here but in [`super::bus`], where it is known
//! whether an exchange is safe to repeat.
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
use super::error::{CodecError, TransportError};

/// What the transport needs from a serial port.
pub trait Port: Read + Write + Send {
    /// Sets how long one `read` may block waiting for the first byte.
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()>;
    /// Drops bytes received but not yet read.
    fn clear_input(&mut self) -> io::Result<()>;
}

#[cfg(unix)]
impl Port for serialport::TTYPort {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        serialport::SerialPort::set_timeout(self, timeout).map_err(io::Error::from)
    }
    fn clear_input(&mut self) -> io::Result<()> {
        serialport::SerialPort::clear(self, serialport::ClearBuffer::Input).map_err(io::Error::from)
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
        self.port.clear_input().map_err(map_io)?;
        if let Some(log) = self.log.as_mut() {
            log(Direction::Sent, packet);
        }
        self.port.write_all(packet).map_err(map_io)?;
        self.port.flush().map_err(map_io)?;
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
        self.port
            .set_read_timeout(timeout)
            .map_err(|e| ReceiveError::Transport(map_io(e)))?;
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
            Err(e) => Err(ReceiveError::Transport(map_io(e))),
        }
    }
}

fn map_io(e: io::Error) -> TransportError {
    use io::ErrorKind::*;
    match e.kind() {
        BrokenPipe | NotConnected | UnexpectedEof | ConnectionReset | ConnectionAborted => {
            TransportError::PortGone(e.to_string())
        }
        _ if matches!(e.raw_os_error(), Some(5) | Some(19)) => {
            // EIO / ENODEV: the adapter was unplugged or the pty closed.
            TransportError::PortGone(e.to_string())
        }
        _ => TransportError::Io(e),
    }
}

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
