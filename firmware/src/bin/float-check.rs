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

use cortex_m_rt::entry;

const UART_DATA: *mut u32 = 0x4000_4000 as *mut u32;
const UART_STATE: *mut u32 = 0x4000_4004 as *mut u32;
const UART_CTRL: *mut u32 = 0x4000_4008 as *mut u32;
const UART_BAUDDIV: *mut u32 = 0x4000_4010 as *mut u32;

fn write(bytes: &[u8]) {
    for &b in bytes {
        // SAFETY: the CMSDK UART's registers, this board's fixed addresses.
        unsafe {
            while UART_STATE.read_volatile() & 1 != 0 {}
            UART_DATA.write_volatile(b as u32);
        }
    }
}

/// The seed both sides start from.
const SEED: u64 = 0x5EED_F10A_7C4E_C4ED;

#[entry]
fn main() -> ! {
    // SAFETY: as above.
    unsafe {
        UART_BAUDDIV.write_volatile(16);
        UART_CTRL.write_volatile(0b01); // TX
    }
    let mut cases = cases::Cases::new(SEED);
    let source = cases::source();
    let mut destination = [0u64; cases::COPY_WORDS];
    loop {
        for x in cases::block(&mut cases, &source, &mut destination) {
            write(&x.to_le_bytes());
        }
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
