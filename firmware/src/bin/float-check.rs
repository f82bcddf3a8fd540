//! The board's f64 arithmetic, for `tests/board_arithmetic.rs`: computes `a + b`, `a - b`
//! and `a * b` on `cases.rs`'s operands and writes, for each block of them, the hash of
//! each operation's results to UART 0 (24 bytes a block, little-endian), for ever.
//! The desktop computes the same hashes with its hardware and compares.

#![no_std]
#![no_main]

#[path = "../cases.rs"]
mod cases;
#[path = "../float.rs"]
mod float;

use core::hint::black_box;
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
    loop {
        let mut h = [cases::HASH_START; 3];
        for _ in 0..cases::BLOCK {
            let (a, b) = cases.next_pair();
            let (a, b) = (black_box(f64::from_bits(a)), black_box(f64::from_bits(b)));
            h[0] = cases::mix(h[0], black_box(a + b).to_bits());
            h[1] = cases::mix(h[1], black_box(a - b).to_bits());
            h[2] = cases::mix(h[2], black_box(a * b).to_bits());
        }
        for x in h {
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
