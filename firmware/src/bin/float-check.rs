//! The board's f64 arithmetic and copies, for `tests/board_arithmetic.rs`: computes `a + b`,
//! `a - b` and `a * b` on `cases.rs`'s operands, and copies (`memcpy`) of its choosing, and
//! writes, for each block of them, the hash of each operation's results and of the copies'
//! destinations to UART 0 (32 bytes a block, little-endian), for ever. The desktop
//! computes the same hashes and compares.

#![no_std]
#![no_main]

#[path = "../cases.rs"]
mod cases;
#[path = "../copy.rs"]
mod copy;
#[path = "../float.rs"]
mod float;
#[path = "../uart.rs"]
#[allow(dead_code)]
mod uart;

use cortex_m_rt::entry;

#[entry]
fn main() -> ! {
    uart::init();
    let mut cases = cases::Cases::new(cases::SEED);
    let source = cases::source();
    let mut destination = [0u64; cases::COPY_WORDS];
    loop {
        for x in cases::block(&mut cases, &source, &mut destination) {
            uart::write(&x.to_le_bytes());
        }
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
