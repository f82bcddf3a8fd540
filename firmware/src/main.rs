//! pendulab's controller on a Cortex-M board: QEMU's `mps2-an386` (a Cortex-M4F) or
//! `mps2-an500` (a Cortex-M7 with a double-precision FPU). The CMSDK UART 0 is the serial
//! line, SysTick counts the time.
//!
//! The board holds no preset: the desktop sends the settings of a run, the board builds
//! the controller from them (`pendulab_core::onboard`, the code the desktop runs), then
//! answers every plant step's reading with the input, what it believes and what the
//! step cost. The link is `pendulab_core::link`'s frames; the README describes it.
//!
//! Memory: no heap and no allocator. The settings decode into fixed-capacity values;
//! the controller's objects and tables are placed once in a static region
//! (`pendulab_core::store`), which is sealed before the first step: a placement during
//! the run is a failure the desktop is told of, so the run's steps provably place nothing.

#![no_std]
#![no_main]

mod copy;
mod float;
mod uart;

use core::fmt::Write as _;
use core::mem::MaybeUninit;
use core::sync::atomic::{AtomicUsize, Ordering};

use cortex_m_rt::entry;
use pendulab_core::link::{Crc32, Decoder, BOOT, SYNC};
use pendulab_core::onboard::{self, FromBoard, Incoming, Onboard};
use pendulab_core::store;

/// Bytes of the region the controller took.
static REGION_USED: AtomicUsize = AtomicUsize::new(0);

/// The board's name, as the desktop reports it (`firmware/build.sh BOARD` sets it).
const BOARD: &str = match option_env!("PENDULAB_BOARD") {
    Some(b) => b,
    None => "mps2-an386",
};

// ---- Time: SysTick on the processor clock ----

const SYST_CSR: *mut u32 = 0xE000_E010 as *mut u32;
const SYST_RVR: *mut u32 = 0xE000_E014 as *mut u32;
const SYST_CVR: *mut u32 = 0xE000_E018 as *mut u32;
const SYST_MASK: u32 = 0x00FF_FFFF;

/// Instructions per SysTick tick: QEMU's `mps2-an386` clocks it at 25 MHz, and with
/// `-icount shift=0` one instruction is one nanosecond of virtual time.
const INSTRUCTIONS_PER_TICK: u64 = 40;

struct Clock {
    last: u32,
    total: u64,
}

fn systick_init() {
    // SAFETY: SysTick's registers (the core's).
    unsafe {
        SYST_RVR.write_volatile(SYST_MASK);
        SYST_CVR.write_volatile(0);
        SYST_CSR.write_volatile(0b101); // enabled, processor clock, no interrupt
    }
}

impl Clock {
    /// Ticks since the start (read at least once per 16.7 M ticks: every step does).
    fn now(&mut self) -> u64 {
        // SAFETY: as above.
        let c = unsafe { SYST_CVR.read_volatile() } & SYST_MASK;
        self.total += (self.last.wrapping_sub(c) & SYST_MASK) as u64;
        self.last = c;
        self.total
    }
}

// ---- The controller's region ----

/// The region the controller is placed in (`pendulab_core::store`): a target's
/// section-map linearisation takes 10.8 KB and the prediction's table of the family's
/// basis 15.5 KB, so one target keeps its table (with an estimator, up to 29 KB of the
/// 32) and the limit cycle's two compute it instead; the README's table gives each
/// preset's figure. The other 32 KiB of RAM hold the stack (28 KiB; the deepest, the
/// acrobot's, stays under 22 KB) and the rest of the static data. There is no heap.
const REGION_BYTES: usize = 32 * 1024;

static mut REGION: [MaybeUninit<u8>; REGION_BYTES] = [MaybeUninit::uninit(); REGION_BYTES];

// ---- Memory figures from the linker's symbols ----

extern "C" {
    static __sidata: u8;
    static __sdata: u8;
    static __edata: u8;
    static __ebss: u8;
    static _stack_end: u8;
    static _stack_start: u8;
}

const PAINT: u32 = 0x5A5A_A5A5;

fn addr(s: &u8) -> usize {
    s as *const u8 as usize
}

/// Paint the free stack below the current frame, so the high-water mark can be read.
#[inline(never)]
fn paint_stack() {
    let here = 0u32;
    let sp = &here as *const u32 as usize;
    // SAFETY: the stack's region below the live frame is unused.
    unsafe {
        let mut p = addr(&_stack_end);
        while p + 256 < sp {
            (p as *mut u32).write_volatile(PAINT);
            p += 4;
        }
    }
}

/// Bytes of stack ever used.
fn stack_high_water() -> u32 {
    // SAFETY: reads of the painted region.
    unsafe {
        let top = addr(&_stack_start);
        let mut p = addr(&_stack_end);
        while p < top && (p as *const u32).read_volatile() == PAINT {
            p += 4;
        }
        (top - p) as u32
    }
}

// ---- Messages ----

/// The largest answer a board sends (an `Act` with a decision is about 200 bytes).
const MAX_ANSWER: usize = 512;

static mut TX: [u8; MAX_ANSWER] = [0; MAX_ANSWER];

fn send_payload(payload: &[u8]) {
    let len = (payload.len() as u16).to_le_bytes();
    let mut crc = Crc32::default();
    crc.update(&len);
    crc.update(payload);
    uart::write(&SYNC);
    uart::write(&len);
    uart::write(payload);
    uart::write(&crc.finish().to_le_bytes());
}

fn send(message: &FromBoard) {
    // SAFETY: one thread; the buffer is used here only.
    let buf = unsafe { &mut *core::ptr::addr_of_mut!(TX) };
    match postcard::to_slice(message, buf) {
        Ok(bytes) => {
            let n = bytes.len();
            send_payload(&buf[..n]);
        }
        Err(_) => send_error("an answer did not fit a frame"),
    }
}

fn send_error(text: &str) {
    let mut buf = [0u8; 300];
    let n = onboard::encode_error(text, &mut buf);
    send_payload(&buf[..n]);
}

/// A panic's text, written into a fixed buffer (no allocation).
struct Text {
    buf: [u8; 256],
    len: usize,
}

impl core::fmt::Write for Text {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let room = self.buf.len() - self.len;
        let n = s.len().min(room);
        self.buf[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        Ok(())
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    let mut t = Text {
        buf: [0; 256],
        len: 0,
    };
    // A full region says how full (pendulab_core::store's message).
    let _ = write!(t, "the board stopped: {}", info.message());
    let text = core::str::from_utf8(&t.buf[..t.len]).unwrap_or("the board stopped");
    send_error(text);
    loop {
        core::hint::spin_loop();
    }
}

/// The frame decoder (its buffer out of the stack).
static mut DECODER: Decoder = Decoder::new();

#[entry]
fn main() -> ! {
    uart::init();
    // Listening now: say so (a desktop waits for it before its first frame).
    uart::write(&[BOOT]);
    systick_init();
    // SAFETY: the region is handed over once, here, and used through the store alone.
    store::provide(unsafe { &mut *core::ptr::addr_of_mut!(REGION) });
    paint_stack();
    let mut clock = Clock { last: 0, total: 0 };
    clock.now();
    // SAFETY: one thread; the decoder is used here only.
    let decoder = unsafe { &mut *core::ptr::addr_of_mut!(DECODER) };
    let mut board: Option<Onboard> = None;
    loop {
        let n = loop {
            match decoder.push(uart::read()) {
                Ok(Some(n)) => break n,
                Ok(None) => {}
                Err(_) => send_error("a frame from the desktop was corrupt"),
            }
        };
        handle(&decoder.payload()[..n], &mut board, &mut clock);
    }
}

/// Answer one message (its own frame: the messages' frames do not pile up in main's).
#[inline(never)]
fn handle(payload: &[u8], board: &mut Option<Onboard>, clock: &mut Clock) {
    let Ok(message) = onboard::incoming(payload) else {
        send_error("a message from the desktop did not decode");
        return;
    };
    match message {
        Incoming::Hello => send(&FromBoard::Hello {
            board: store::text_of(BOARD),
            version: onboard::VERSION,
        }),
        Incoming::Settings(bytes) => start(bytes, board),
        Incoming::Step(reading) => {
            let Some(b) = board.as_mut() else {
                send_error("a step before the settings");
                return;
            };
            step(b, &reading, clock);
        }
        Incoming::Finish => {
            // SAFETY: addresses of the linker's symbols.
            let (flash, ram) = unsafe {
                (
                    addr(&__sidata) + (addr(&__edata) - addr(&__sdata)),
                    addr(&__ebss) - addr(&__sdata),
                )
            };
            let stack = stack_high_water();
            send(&FromBoard::Done {
                stack_bytes: stack,
                flash_bytes: flash as u32,
                ram_bytes: ram as u32 + stack,
                region_bytes: REGION_USED.load(Ordering::Relaxed) as u32,
            });
        }
    }
}

/// Build the controller from the settings, then seal the region.
#[inline(never)]
fn start(bytes: &[u8], board: &mut Option<Onboard>) {
    if board.is_some() {
        send_error("the board runs one set of settings per start");
        return;
    }
    let Ok(settings) = onboard::decode_settings(bytes) else {
        send_error("a message from the desktop did not decode");
        return;
    };
    match settings.build() {
        Ok(mut b) => {
            // What the region has left holds the prediction's table where it fits.
            b.keep_prediction_table();
            *board = Some(b);
            REGION_USED.store(store::seal(), Ordering::Relaxed);
            send(&FromBoard::Ready);
        }
        Err(e) => {
            let mut t = Text {
                buf: [0; 256],
                len: 0,
            };
            let _ = write!(t, "{e}");
            send_error(core::str::from_utf8(&t.buf[..t.len]).unwrap_or("bad settings"));
        }
    }
}

/// One plant step, timed.
#[inline(never)]
fn step(b: &mut Onboard, reading: &onboard::Reading, clock: &mut Clock) {
    let start = clock.now();
    let (act, decision) = b.step(reading, &mut || clock.now());
    let ticks = clock.now() - start;
    send(&FromBoard::Act {
        act,
        instructions: ticks * INSTRUCTIONS_PER_TICK,
        decision_instructions: decision * INSTRUCTIONS_PER_TICK,
    });
}
