//! Processor in the loop: the plant (and the sensors) here, the controller on a board
//! (QEMU's `mps2-an386` started here, or a real board at a serial port), one framed
//! exchange per plant step ([`pendulab_core::link`], [`pendulab_core::onboard`]).
//!
//! Every wait for the board is bounded: a lost, late or corrupt frame ends the run with
//! a message saying which, the files written so far stay whole, and QEMU is stopped.

use crate::output::atomic;
use pendulab_core::link::{encode_into, Decoder, FrameError, BOOT};
use pendulab_core::onboard::{Act, FromBoard, Reading, Settings, ToBoard, VERSION};
use pendulab_core::simulation::{RemoteControl, RemoteFailed};
use pendulab_core::NmpcConfig;
use std::io::{self, Read, Write};
use std::os::unix::io::AsRawFd;
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The clock a board's instruction counts are read against in the README's shares: one
/// cycle per instruction at this rate (Hz).
pub const REFERENCE_HZ: f64 = 168e6;

/// What went wrong between the desktop and the board.
#[derive(Debug, thiserror::Error)]
pub enum PilError {
    /// No answer within the bounded wait.
    #[error("the board did not answer {what} within {waited:.1} s (lost or late frame; --wait sets the bound)")]
    Timeout {
        /// What was asked.
        what: &'static str,
        /// How long it was waited for (s).
        waited: f64,
    },
    /// A frame arrived corrupt.
    #[error("a frame from the board was corrupt while waiting for {what}: {error}")]
    Corrupt {
        /// What was asked.
        what: &'static str,
        /// How.
        error: FrameError,
    },
    /// A frame's payload was no message.
    #[error("the board's answer to {what} is no message of link version {VERSION}: {why}")]
    Decode {
        /// What was asked.
        what: &'static str,
        /// Why.
        why: String,
    },
    /// The board answered with something else than asked for.
    #[error("the board answered {what} with {got}")]
    Unexpected {
        /// What was asked.
        what: &'static str,
        /// What came.
        got: String,
    },
    /// The board reported an error.
    #[error("the board reported: {0}")]
    Board(String),
    /// The board speaks another version of the link.
    #[error("the board {board} speaks link version {version}; this desktop speaks {VERSION}")]
    Version {
        /// The board.
        board: String,
        /// Its version.
        version: u32,
    },
    /// The line closed.
    #[error("the line to the board closed while waiting for {what}")]
    Closed {
        /// What was asked.
        what: &'static str,
    },
    /// The line failed.
    #[error("the line to the board failed: {0}")]
    Io(#[from] io::Error),
    /// QEMU could not be started or stopped early.
    #[error("{0}")]
    Qemu(String),
}

/// The byte line to a board: QEMU's serial socket, or a serial port.
pub enum Line {
    /// QEMU's serial line: a socket through QEMU's character multiplexer (`mux=on`), its
    /// read timeout in force, and a buffer for the escaped bytes.
    ///
    /// The multiplexer buffers what arrives while the board's one-byte UART is full and
    /// hands the next byte over as the board reads one, so a frame crosses in about a
    /// fifth of the time it takes when QEMU's main loop delivers each byte (measured: a
    /// 3 s run of `ecp505-stabilize` took 13.3 s that way, 4.7 s this way). Its escape
    /// byte, 0x01, is sent twice to pass through as data.
    Qemu(UnixStream, Option<Duration>, Vec<u8>),
    /// A serial port or pseudo-terminal (raw mode, 115200 8N1).
    Port(std::fs::File),
}

impl Line {
    /// Open a serial port (a real board's, or a pseudo-terminal) in raw mode.
    pub fn port(path: &Path) -> Result<Self, PilError> {
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|e| {
                PilError::Io(io::Error::new(
                    e.kind(),
                    format!("--port {}: {e}", path.display()),
                ))
            })?;
        let fd = file.as_raw_fd();
        // SAFETY: termios calls on a file this function owns; a file that is no terminal
        // (tcgetattr fails) is used as it is.
        unsafe {
            let mut t: libc::termios = std::mem::zeroed();
            if libc::tcgetattr(fd, &mut t) == 0 {
                libc::cfmakeraw(&mut t);
                libc::cfsetispeed(&mut t, libc::B115200);
                libc::cfsetospeed(&mut t, libc::B115200);
                t.c_cflag |= libc::CLOCAL | libc::CREAD;
                t.c_cc[libc::VMIN] = 1;
                t.c_cc[libc::VTIME] = 0;
                libc::tcsetattr(fd, libc::TCSANOW, &t);
            }
        }
        Ok(Self::Port(file))
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        match self {
            Self::Qemu(s, _, escaped) => {
                escaped.clear();
                for &b in bytes {
                    escaped.push(b);
                    if b == QEMU_ESCAPE {
                        escaped.push(b);
                    }
                }
                s.write_all(escaped)
            }
            Self::Port(f) => f.write_all(bytes),
        }
    }

    /// Read what is there, waiting at most `wait`: `Ok(None)` when nothing came.
    fn read_within(&mut self, buf: &mut [u8], wait: Duration) -> io::Result<Option<usize>> {
        let wait = wait.max(Duration::from_millis(1));
        match self {
            Self::Qemu(s, set, _) => {
                // Set again only when it changes by more than a millisecond (a syscall).
                if set.is_none_or(|w| w.abs_diff(wait) > Duration::from_millis(1)) {
                    s.set_read_timeout(Some(wait))?;
                    *set = Some(wait);
                }
                match s.read(buf) {
                    Ok(n) => Ok(Some(n)),
                    Err(e)
                        if matches!(
                            e.kind(),
                            io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                        ) =>
                    {
                        Ok(None)
                    }
                    Err(e) => Err(e),
                }
            }
            Self::Port(f) => {
                let mut p = libc::pollfd {
                    fd: f.as_raw_fd(),
                    events: libc::POLLIN,
                    revents: 0,
                };
                let ms = wait.as_millis().min(i32::MAX as u128) as i32;
                // SAFETY: one pollfd of an open file.
                let r = unsafe { libc::poll(&mut p, 1, ms) };
                if r < 0 {
                    let e = io::Error::last_os_error();
                    return if e.kind() == io::ErrorKind::Interrupted {
                        Ok(None)
                    } else {
                        Err(e)
                    };
                }
                if r == 0 {
                    return Ok(None);
                }
                if p.revents & libc::POLLIN == 0 && p.revents & (libc::POLLHUP | libc::POLLERR) != 0
                {
                    return Ok(Some(0));
                }
                f.read(buf).map(Some)
            }
        }
    }
}

/// QEMU's multiplexer's escape byte (Ctrl-A): doubled, it passes as data.
const QEMU_ESCAPE: u8 = 0x01;

/// A board at the end of a line, spoken to in frames.
pub struct Board {
    line: Line,
    decoder: Decoder,
    wait: Duration,
    pending: Vec<u8>,
    at: usize,
    out: Vec<u8>,
    /// The board's name (from its hello).
    pub name: String,
}

impl Board {
    /// Greet the board on `line`; every later answer is waited for at most `wait`.
    pub fn connect(line: Line, wait: Duration) -> Result<Self, PilError> {
        let mut b = Self {
            line,
            decoder: Decoder::new(),
            wait,
            pending: Vec::with_capacity(4096),
            at: 0,
            out: Vec::with_capacity(4096),
            name: String::new(),
        };
        match b.request(&ToBoard::Hello, "the hello")? {
            FromBoard::Hello { board, version } if version == VERSION => b.name = board,
            FromBoard::Hello { board, version } => {
                return Err(PilError::Version { board, version })
            }
            other => return Err(unexpected("the hello", &other)),
        }
        Ok(b)
    }

    /// Send the run's settings; the board builds its controller. A controller that
    /// does not fit the board's memory is reported with what its size comes from.
    pub fn start(&mut self, settings: Settings) -> Result<(), PilError> {
        let message = ToBoard::Settings(settings);
        match self.request(&message, "the settings") {
            Ok(FromBoard::Ready) => Ok(()),
            Ok(other) => Err(unexpected("the settings", &other)),
            Err(PilError::Board(text)) if text.contains("memory is full") => {
                let ToBoard::Settings(settings) = &message else {
                    unreachable!("the message sent is the settings")
                };
                Err(PilError::Board(match memory_hint(settings) {
                    Some(h) => format!("{text}; {h}"),
                    None => text,
                }))
            }
            Err(e) => Err(e),
        }
    }

    fn send(&mut self, message: &ToBoard) -> Result<(), PilError> {
        let payload = postcard::to_allocvec(message).map_err(|e| PilError::Decode {
            what: "a message to the board",
            why: e.to_string(),
        })?;
        self.out.clear();
        encode_into(&payload, &mut self.out).map_err(|error| PilError::Corrupt {
            what: "a message to the board",
            error,
        })?;
        self.line.write_all(&self.out)?;
        Ok(())
    }

    /// One message from the board, waited for at most the bound.
    fn receive(&mut self, what: &'static str) -> Result<FromBoard, PilError> {
        let deadline = Instant::now() + self.wait;
        loop {
            while self.at < self.pending.len() {
                let b = self.pending[self.at];
                self.at += 1;
                match self.decoder.push(b) {
                    Ok(Some(n)) => {
                        let m: FromBoard = postcard::from_bytes(&self.decoder.payload()[..n])
                            .map_err(|e| PilError::Decode {
                                what,
                                why: e.to_string(),
                            })?;
                        return match m {
                            FromBoard::Error(text) => Err(PilError::Board(text)),
                            m => Ok(m),
                        };
                    }
                    Ok(None) => {}
                    Err(error) => return Err(PilError::Corrupt { what, error }),
                }
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(PilError::Timeout {
                    what,
                    waited: self.wait.as_secs_f64(),
                });
            }
            self.pending.resize(4096, 0);
            let got = self.line.read_within(&mut self.pending, deadline - now);
            match got {
                Ok(Some(0)) => {
                    self.pending.clear();
                    return Err(PilError::Closed { what });
                }
                Ok(Some(n)) => self.pending.truncate(n),
                Ok(None) => self.pending.clear(),
                Err(e) => {
                    self.pending.clear();
                    return Err(e.into());
                }
            }
            self.at = 0;
        }
    }

    fn request(&mut self, message: &ToBoard, what: &'static str) -> Result<FromBoard, PilError> {
        self.send(message)?;
        self.receive(what)
    }

    /// One plant step: the reading out, the answer and its instruction counts back.
    pub fn step(&mut self, reading: &Reading) -> Result<(Act, u64, u64), PilError> {
        match self.request(&ToBoard::Step(*reading), "a step")? {
            FromBoard::Act {
                act,
                instructions,
                decision_instructions,
            } => Ok((act, instructions, decision_instructions)),
            other => Err(unexpected("a step", &other)),
        }
    }

    /// End the run: the board's memory figures.
    pub fn finish(&mut self) -> Result<Memory, PilError> {
        match self.request(&ToBoard::Finish, "the end of the run")? {
            FromBoard::Done {
                stack_bytes,
                flash_bytes,
                ram_bytes,
                region_bytes,
            } => Ok(Memory {
                stack_bytes,
                flash_bytes,
                ram_bytes,
                region_bytes,
            }),
            other => Err(unexpected("the end of the run", &other)),
        }
    }
}

/// What the NMPC's memory on a board comes from: the section map's linearisation at
/// each target (`None` without an NMPC).
fn memory_hint(settings: &Settings) -> Option<String> {
    let config = settings.controller.nmpc_config()?;
    let targets = config.targets.len();
    Some(format!(
        "the NMPC keeps a linearisation of the section map for each target: {targets} \
         target{} (controller.targets) x {} nodes (controller.prediction_steps + 1) x {} \
         bytes = {} bytes of the board's region; fewer targets or prediction steps \
         need less",
        if targets == 1 { "" } else { "s" },
        config.linearisation_nodes(),
        NmpcConfig::LINEARISATION_NODE_BYTES,
        config.linearisation_bytes()
    ))
}

fn unexpected(what: &'static str, got: &FromBoard) -> PilError {
    let mut got = format!("{got:?}");
    got.truncate(120);
    PilError::Unexpected { what, got }
}

/// A board's memory, as it reports it at the end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Memory {
    /// Stack high-water mark (bytes).
    pub stack_bytes: u32,
    /// Flash used (bytes).
    pub flash_bytes: u32,
    /// RAM used: static data (the controller's region included) and the stack (bytes).
    pub ram_bytes: u32,
    /// Of the region, what the controller took (bytes).
    pub region_bytes: u32,
}

/// What a processor-in-the-loop run measured.
#[derive(Debug, Default)]
pub struct Record {
    /// Instructions of each plant step's controller work.
    pub steps: Vec<u64>,
    /// The same less the step's decision, if it took one (its estimate and input alone).
    pub besides_decisions: Vec<u64>,
    /// Instructions of each decision.
    pub decisions: Vec<u64>,
    /// Why the link failed, if it did.
    pub error: Option<PilError>,
}

/// The board as a simulation's controller, sharing what it measures.
pub struct BoardControl {
    /// The board and the record.
    pub shared: Arc<Mutex<(Board, Record)>>,
}

impl RemoteControl for BoardControl {
    fn step(&mut self, reading: &Reading) -> Result<Act, RemoteFailed> {
        let mut guard = self.shared.lock().unwrap_or_else(|e| e.into_inner());
        let (board, record) = &mut *guard;
        match board.step(reading) {
            Ok((mut act, instructions, decision)) => {
                record.steps.push(instructions);
                record
                    .besides_decisions
                    .push(instructions.saturating_sub(decision));
                if let Some(d) = act.decision.as_mut() {
                    record.decisions.push(decision);
                    // The decision's time on a 168 MHz core at one cycle per instruction.
                    d.solve_us = decision as f64 / REFERENCE_HZ * 1e6;
                }
                Ok(act)
            }
            Err(e) => {
                record.error = Some(e);
                Err(RemoteFailed)
            }
        }
    }
}

/// QEMU running the firmware, its serial line on a socket; stopped when dropped.
pub struct Qemu {
    child: Child,
    dir: PathBuf,
}

impl Qemu {
    /// Start `qemu` (the `qemu-system-arm` binary) as `board` (one of [`BOARDS`]) on
    /// `firmware` (the ELF) and connect to its serial line, waiting at most `wait`.
    pub fn start(
        qemu: &Path,
        board: &str,
        firmware: &Path,
        wait: Duration,
    ) -> Result<(Self, Line), PilError> {
        static COUNT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("pendulab-pil-{}-{n}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        // An interrupt (SIGINT, SIGTERM) stops QEMU and removes its folder too.
        atomic::register(&dir);
        let sock = dir.join("serial");
        let child = Command::new(qemu)
            .args([
                "-M",
                board,
                "-nodefaults",
                "-display",
                "none",
                "-monitor",
                "none",
            ])
            .args(["-icount", "shift=0"])
            .arg("-kernel")
            .arg(firmware)
            .arg("-chardev")
            .arg(format!(
                "socket,id=line,path={},server=on,wait=on,mux=on",
                sock.display()
            ))
            .args(["-serial", "chardev:line"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                PilError::Qemu(format!(
                    "--qemu {}: {e} (install qemu-system-arm, or name its path)",
                    qemu.display()
                ))
            });
        let child = match child {
            Ok(c) => c,
            Err(e) => {
                let _ = std::fs::remove_dir_all(&dir);
                atomic::unregister(&dir);
                return Err(e);
            }
        };
        atomic::register_child(child.id());
        let mut q = Self { child, dir };
        let deadline = Instant::now() + wait;
        loop {
            if let Ok(s) = UnixStream::connect(&sock) {
                let mut line = Line::Qemu(s, None, Vec::new());
                await_boot(&mut line, deadline)?;
                return Ok((q, line));
            }
            if let Ok(Some(status)) = q.child.try_wait() {
                let mut text = String::new();
                if let Some(mut e) = q.child.stderr.take() {
                    let _ = e.read_to_string(&mut text);
                }
                return Err(PilError::Qemu(format!(
                    "QEMU ended at once ({status}): {}",
                    text.trim()
                )));
            }
            if Instant::now() >= deadline {
                return Err(PilError::Qemu(format!(
                    "QEMU's serial line did not open within {:.1} s",
                    wait.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// Wait for the board's boot byte: QEMU's multiplexer holds, until the board reads its
/// UART, whatever arrives before the board has enabled it, so nothing is sent before the
/// board says it listens.
fn await_boot(line: &mut Line, deadline: Instant) -> Result<(), PilError> {
    let mut byte = [0u8; 1];
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match line.read_within(&mut byte, left)? {
            Some(1) if byte[0] == BOOT => return Ok(()),
            Some(1) => {
                return Err(PilError::Qemu(format!(
                    "the firmware began with byte {:#04x}, not its boot byte {BOOT:#04x} \
                     (a firmware of another version? firmware/build.sh builds this one's)",
                    byte[0]
                )));
            }
            Some(_) => {
                return Err(PilError::Qemu(
                    "QEMU closed the serial line before the firmware started".into(),
                ));
            }
            None if left.is_zero() => {
                return Err(PilError::Qemu(
                    "the firmware did not start within the wait (no boot byte; a \
                     firmware of another version? firmware/build.sh builds this one's)"
                        .into(),
                ));
            }
            None => {}
        }
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        atomic::unregister_child(self.child.id());
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
        atomic::unregister(&self.dir);
    }
}

/// `instructions` as a share of `period` seconds, in percent, at [`REFERENCE_HZ`] and one
/// cycle per instruction.
pub fn share_percent(instructions: u64, period: f64) -> f64 {
    100.0 * instructions as f64 / (period * REFERENCE_HZ)
}

/// The median and the largest of `v` (0 for none).
pub fn median_max(v: &[u64]) -> (u64, u64) {
    if v.is_empty() {
        return (0, 0);
    }
    let mut s = v.to_vec();
    s.sort_unstable();
    (s[s.len() / 2], s[s.len() - 1])
}

/// The QEMU boards the firmware is built for (`firmware/build.sh BOARD`): a Cortex-M4F
/// (f64 in software) and a Cortex-M7 with a double-precision FPU.
pub const BOARDS: [&str; 2] = ["mps2-an386", "mps2-an500"];

/// Where `firmware/build.sh BOARD` puts the firmware, below the repository.
pub fn firmware_path(board: &str) -> PathBuf {
    Path::new("firmware/target")
        .join(board)
        .join("thumbv7em-none-eabihf/release/pendulab-firmware")
}

/// The firmware's ELF for `board`: `PENDULAB_FIRMWARE`, else where `firmware/build.sh`
/// puts it below the current folder or any folder above this program.
pub fn default_firmware(board: &str) -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("PENDULAB_FIRMWARE") {
        return Some(PathBuf::from(p));
    }
    let rel = firmware_path(board);
    let mut places = vec![std::env::current_dir().ok()?];
    if let Ok(exe) = std::env::current_exe() {
        places.extend(exe.ancestors().skip(1).map(Path::to_path_buf));
    }
    places
        .into_iter()
        .map(|d| d.join(&rel))
        .find(|p| p.is_file())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn qemu_pair() -> (Line, UnixStream) {
        let (a, b) = UnixStream::pair().unwrap();
        (Line::Qemu(a, None, Vec::new()), b)
    }

    #[test]
    fn the_multiplexers_escape_byte_is_sent_twice_and_nothing_else_changes() {
        let (mut line, mut far) = qemu_pair();
        let bytes: Vec<u8> = (0..=255u8).chain([1, 1, 0, 1]).collect();
        line.write_all(&bytes).unwrap();
        drop(line);
        let mut got = Vec::new();
        far.read_to_end(&mut got).unwrap();
        // Undo the doubling: what QEMU's multiplexer hands the board.
        let mut back = Vec::new();
        let mut i = 0;
        while i < got.len() {
            if got[i] == QEMU_ESCAPE {
                assert_eq!(got.get(i + 1), Some(&QEMU_ESCAPE), "a lone escape at {i}");
                i += 1;
            }
            back.push(got[i]);
            i += 1;
        }
        assert_eq!(back, bytes);
        assert_eq!(got.len(), bytes.len() + 4);
    }

    #[test]
    fn the_boot_byte_is_awaited_and_anything_else_is_a_clear_error() {
        let (mut line, mut far) = qemu_pair();
        far.write_all(&[BOOT, 0xA5]).unwrap();
        await_boot(&mut line, Instant::now() + Duration::from_secs(5)).unwrap();

        let (mut line, mut far) = qemu_pair();
        far.write_all(&[0xA5]).unwrap();
        let e = await_boot(&mut line, Instant::now() + Duration::from_secs(5)).unwrap_err();
        assert!(
            e.to_string().contains("byte 0xa5, not its boot byte 0x00"),
            "{e}"
        );

        let (mut line, far) = qemu_pair();
        drop(far);
        let e = await_boot(&mut line, Instant::now() + Duration::from_secs(5)).unwrap_err();
        assert!(e.to_string().contains("closed the serial line"), "{e}");

        let (mut line, _far) = qemu_pair();
        let start = Instant::now();
        let e = await_boot(&mut line, start + Duration::from_millis(200)).unwrap_err();
        assert!(
            e.to_string().contains("did not start within the wait"),
            "{e}"
        );
        let took = start.elapsed();
        assert!(
            took >= Duration::from_millis(200) && took < Duration::from_secs(3),
            "{took:?}"
        );
    }
}
