//! pendulab's controller on a Cortex-M board: QEMU's `mps2-an386` (a Cortex-M4F) or
//! `mps2-an500` (a Cortex-M7 with a double-precision FPU). The CMSDK UART 0 is the serial
//! line, SysTick counts the time.
//!
//! The board holds no preset: the desktop sends the settings of a run, the board builds
//! the controller from them (`pendulab_core::onboard`, the code the desktop runs), then
//! answers every plant step's reading with the input, what it believes and what the
//! step cost. The link is `pendulab_core::link`'s frames; the README describes it.
//!
//! Memory: the controller is built in a small arena (the settings' tables), which is
//! frozen once it is built: an allocation during the run is a failure the desktop is
//! told of, so the run's steps provably allocate nothing.

#![no_std]
#![no_main]

extern crate alloc;

mod copy;
mod float;
mod uart;

use core::alloc::{GlobalAlloc, Layout};
use core::cell::UnsafeCell;
use core::fmt::Write as _;
use core::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use cortex_m_rt::entry;
use pendulab_core::link::{Crc32, Decoder, BOOT, SYNC};
use pendulab_core::onboard::{self, FromBoard, Onboard, ToBoard};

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

// ---- The setup arena ----

/// The arena's size: a target's section-map linearisation takes 10.8 KB and the
/// prediction's table of the family's basis 15.5 KB, so one target keeps its table
/// (with an estimator, up to 29 KB of the 32) and the limit cycle's two compute it
/// instead; the README's table gives each preset's figure. The other 32 KiB of RAM hold
/// the stack (28 KiB; the double cart-pole's, the deepest, stays under 22 KB) and the
/// rest of the static data.
const ARENA_BYTES: usize = 32 * 1024;

/// Blocks given back that were not the last one, kept for reuse (best fit, whole).
const FREE_SLOTS: usize = 64;

struct Arena {
    bytes: UnsafeCell<[u8; ARENA_BYTES]>,
    top: AtomicUsize,
    frozen: AtomicBool,
    free: UnsafeCell<[(usize, usize); FREE_SLOTS]>,
}

// SAFETY: one core, no interrupts use it.
unsafe impl Sync for Arena {}

impl Arena {
    /// A free block of at least `size` bytes aligned to `align`, taken off the list.
    fn reuse(&self, size: usize, align: usize) -> Option<*mut u8> {
        // SAFETY: one thread uses the list.
        let free = unsafe { &mut *self.free.get() };
        let mut best: Option<usize> = None;
        for (i, &(p, n)) in free.iter().enumerate() {
            if n >= size && p % align == 0 && best.is_none_or(|b| free[b].1 > n) {
                best = Some(i);
            }
        }
        best.map(|i| {
            let p = free[i].0;
            free[i] = (0, 0);
            p as *mut u8
        })
    }

    fn give_back(&self, ptr: usize, size: usize) {
        let base = self.bytes.get() as usize;
        // SAFETY: one thread uses the list.
        let free = unsafe { &mut *self.free.get() };
        let mut end = ptr + size;
        if end == base + self.top.load(Ordering::Relaxed) {
            // The last block: lower the top, and past any free blocks that end there.
            let mut top = ptr;
            while let Some(i) = free.iter().position(|&(p, n)| n > 0 && p + n == top) {
                top = free[i].0;
                free[i] = (0, 0);
            }
            self.top.store(top - base, Ordering::Relaxed);
            end = 0;
        }
        if end != 0 {
            if let Some(slot) = free.iter_mut().find(|s| s.1 == 0) {
                *slot = (ptr, size);
            }
        }
    }
}

// SAFETY: blocks are disjoint slices of the arena, aligned as asked; a block given back
// is the top's again or kept whole for a later block that fits it.
unsafe impl GlobalAlloc for Arena {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if self.frozen.load(Ordering::Relaxed) {
            return core::ptr::null_mut();
        }
        if let Some(p) = self.reuse(layout.size(), layout.align()) {
            return p;
        }
        let base = self.bytes.get() as usize;
        let top = self.top.load(Ordering::Relaxed);
        let start = (base + top + layout.align() - 1) & !(layout.align() - 1);
        let end = start + layout.size();
        if end > base + ARENA_BYTES {
            return core::ptr::null_mut();
        }
        self.top.store(end - base, Ordering::Relaxed);
        let peak = ARENA_PEAK.load(Ordering::Relaxed).max(end - base);
        ARENA_PEAK.store(peak, Ordering::Relaxed);
        start as *mut u8
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // The last block grows (or shrinks) in place: a growing vector wastes nothing.
        let base = self.bytes.get() as usize;
        let top = self.top.load(Ordering::Relaxed);
        if !self.frozen.load(Ordering::Relaxed)
            && ptr as usize + layout.size() == base + top
            && ptr as usize + new_size <= base + ARENA_BYTES
        {
            let end = ptr as usize + new_size - base;
            self.top.store(end, Ordering::Relaxed);
            ARENA_PEAK.store(
                ARENA_PEAK.load(Ordering::Relaxed).max(end),
                Ordering::Relaxed,
            );
            return ptr;
        }
        // SAFETY: the layout is valid for `new_size` (GlobalAlloc's contract).
        let new =
            unsafe { self.alloc(Layout::from_size_align_unchecked(new_size, layout.align())) };
        if !new.is_null() {
            // SAFETY: both blocks are live and at least this long.
            unsafe { core::ptr::copy_nonoverlapping(ptr, new, layout.size().min(new_size)) };
            unsafe { self.dealloc(ptr, layout) };
        }
        new
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        self.give_back(ptr as usize, layout.size());
    }
}

#[global_allocator]
static ARENA: Arena = Arena {
    bytes: UnsafeCell::new([0; ARENA_BYTES]),
    top: AtomicUsize::new(0),
    frozen: AtomicBool::new(false),
    free: UnsafeCell::new([(0, 0); FREE_SLOTS]),
};

/// The most the arena held.
static ARENA_PEAK: AtomicUsize = AtomicUsize::new(0);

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
    let _ = write!(
        t,
        "the board stopped: {} (setup arena: {} of {ARENA_BYTES} bytes at most)",
        info.message(),
        ARENA_PEAK.load(Ordering::Relaxed)
    );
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
    let message: ToBoard = match postcard::from_bytes(payload) {
        Ok(m) => m,
        Err(_) => {
            send_error("a message from the desktop did not decode");
            return;
        }
    };
    match message {
        ToBoard::Hello => send(&FromBoard::Hello {
            board: BOARD.into(),
            version: onboard::VERSION,
        }),
        ToBoard::Settings(settings) => start(settings, board),
        ToBoard::Step(reading) => {
            let Some(b) = board.as_mut() else {
                send_error("a step before the settings");
                return;
            };
            step(b, &reading, clock);
        }
        ToBoard::Finish => {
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
                heap_bytes: ARENA_PEAK.load(Ordering::Relaxed) as u32,
            });
        }
    }
}

/// Build the controller from the settings, then freeze the arena.
#[inline(never)]
fn start(settings: onboard::Settings, board: &mut Option<Onboard>) {
    if board.is_some() {
        send_error("the board runs one set of settings per start");
        return;
    }
    match settings.build() {
        Ok(mut b) => {
            drop(settings);
            // What the arena has left holds the prediction's table where it fits.
            b.keep_prediction_table();
            *board = Some(b);
            ARENA.frozen.store(true, Ordering::Relaxed);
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
