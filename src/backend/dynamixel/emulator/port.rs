//! Serving an [`EmulatedChain`]: in-process as a [`Port`] the transport can use directly, or on a
//! pseudo-terminal for other programs (`serpens servo`, the ROBOTIS SDK).

use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::chain::{ChainClock, Emission, EmulatedChain};
use crate::backend::dynamixel::transport::Port;

/// A chain shared between a port and the test that steps and inspects it.
pub type SharedChain = Arc<Mutex<EmulatedChain>>;

/// Locks a shared chain, recovering it if a panicking thread poisoned the lock.
pub fn lock(chain: &SharedChain) -> MutexGuard<'_, EmulatedChain> {
    chain.lock().unwrap_or_else(|p| p.into_inner())
}

/// The host's end of an in-process bus: writes go to the chain at once, its answers become
/// readable after their (real-time) delays. Reads honour the read timeout.
pub struct EmulatorPort {
    chain: SharedChain,
    rx: VecDeque<(Instant, Vec<u8>)>,
    timeout: Duration,
}

impl EmulatorPort {
    pub fn new(chain: SharedChain) -> Self {
        EmulatorPort {
            chain,
            rx: VecDeque::new(),
            timeout: Duration::from_millis(10),
        }
    }

    pub fn chain(&self) -> &SharedChain {
        &self.chain
    }

    fn gone(&self) -> bool {
        lock(&self.chain).is_unplugged()
    }
}

fn gone_error() -> io::Error {
    io::Error::new(io::ErrorKind::BrokenPipe, "emulated adapter unplugged")
}

impl Read for EmulatorPort {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.gone() {
            return Err(gone_error());
        }
        let now = Instant::now();
        let due = self.rx.front().map(|(t, _)| *t);
        match due {
            Some(t) if t <= now + self.timeout => {
                if t > now {
                    std::thread::sleep(t - now);
                }
                let Some((t, mut bytes)) = self.rx.pop_front() else {
                    return Ok(0);
                };
                let n = bytes.len().min(buf.len());
                buf[..n].copy_from_slice(&bytes[..n]);
                if n < bytes.len() {
                    bytes.drain(..n);
                    self.rx.push_front((t, bytes));
                }
                Ok(n)
            }
            _ => {
                std::thread::sleep(self.timeout);
                Err(io::Error::new(io::ErrorKind::TimedOut, "no data"))
            }
        }
    }
}

impl Write for EmulatorPort {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let emissions = {
            let mut chain = lock(&self.chain);
            if chain.is_unplugged() {
                return Err(gone_error());
            }
            chain.receive(buf)
        };
        let mut t = Instant::now();
        for Emission { bytes, delay_s } in emissions {
            t += Duration::from_secs_f64(delay_s.max(0.0));
            self.rx.push_back((t, bytes));
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Port for EmulatorPort {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        self.timeout = timeout;
        Ok(())
    }

    /// Drops what has "arrived"; answers still in flight stay (they arrive late).
    fn clear_input(&mut self) -> io::Result<()> {
        let now = Instant::now();
        self.rx.retain(|(t, _)| *t > now);
        Ok(())
    }

    fn is_lost(&mut self) -> bool {
        self.gone()
    }
}

/// A chain served on a pseudo-terminal by a background thread, in real time.
#[cfg(unix)]
pub struct PtyServer {
    /// The path clients open (`/dev/pts/N`).
    pub path: String,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

#[cfg(unix)]
impl PtyServer {
    /// Opens a pty pair and serves `chain` on it until [`PtyServer::stop`] or drop.
    pub fn start(chain: SharedChain) -> io::Result<Self> {
        use serialport::SerialPort;
        let (mut master, slave) = serialport::TTYPort::pair().map_err(io::Error::from)?;
        let path = slave
            .name()
            .ok_or_else(|| io::Error::other("pty without a name"))?;
        master
            .set_timeout(Duration::from_millis(1))
            .map_err(io::Error::from)?;
        let stop = Arc::new(AtomicBool::new(false));
        let stop_flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name("dxl-emulator".into())
            .spawn(move || serve(master, slave, chain, &stop_flag))?;
        Ok(PtyServer {
            path,
            stop,
            thread: Some(thread),
        })
    }

    /// Stops serving and waits for the thread.
    pub fn stop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    /// Serves until the process is killed (for `serpens emulate`).
    pub fn wait(mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(unix)]
impl Drop for PtyServer {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The serving loop: read what the host sent, let the chain answer after its delays, advance
/// the chain clock by the real time elapsed (unless the chain's [`ChainClock`] is the host's
/// cycles). The slave end stays open so that the master never
/// sees a hang-up between clients.
#[cfg(unix)]
fn serve(
    mut master: serialport::TTYPort,
    _slave: serialport::TTYPort,
    chain: SharedChain,
    stop: &AtomicBool,
) {
    let mut buf = [0u8; 1024];
    let mut last = Instant::now();
    let mut last_byte = Instant::now();
    let mut partial = false;
    while !stop.load(Ordering::Relaxed) {
        let n = match master.read(&mut buf) {
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::TimedOut => 0,
            Err(_) => {
                std::thread::sleep(Duration::from_millis(5));
                0
            }
        };
        let now = Instant::now();
        let emissions = {
            let mut c = lock(&chain);
            if c.clock() == ChainClock::External {
                c.step((now - last).as_secs_f64().min(0.1));
            }
            last = now;
            if n > 0 {
                last_byte = now;
                partial = true;
                c.receive(&buf[..n])
            } else {
                if partial && now - last_byte > Duration::from_micros(1500) {
                    c.drop_partial_packet();
                    partial = false;
                }
                Vec::new()
            }
        };
        for e in emissions {
            if e.delay_s > 0.0 {
                std::thread::sleep(Duration::from_secs_f64(e.delay_s));
            }
            let _ = master.write_all(&e.bytes);
        }
    }
}
