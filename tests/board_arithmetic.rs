//! The Cortex-M4F's f64 arithmetic (`firmware/src/float.rs`: `+`, `-` and `*` in Thumb-2
//! assembly, compiler-builtins' code for what they do not handle) gives the desktop
//! hardware's IEEE 754 results bit for bit.
//!
//! The board runs `float-check` in QEMU, over the pairs of `firmware/src/cases.rs`
//! (random bits, cancellation, alignment shifts, exact ties, rounding carries, the edges
//! of the normal range, zeros, subnormals, infinities, NaNs), and sends a hash of each
//! operation's results per block; the desktop computes the same pairs with its own
//! hardware. Needs `qemu-system-arm` and the `thumbv7em-none-eabihf` standard library.

mod common;

#[path = "../firmware/src/cases.rs"]
#[allow(dead_code)]
mod cases;

use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

/// Blocks compared: 4,000 x 256 pairs, each added, subtracted and multiplied.
const BLOCKS: usize = 4_000;

fn float_check() -> PathBuf {
    common::firmware_binary("mps2-an386", "float-check")
}

/// The desktop's hashes of the first `blocks` blocks.
fn desktop(blocks: usize) -> Vec<[u64; 4]> {
    let mut c = cases::Cases::new(cases::SEED);
    let source = cases::source();
    let mut destination = [0u64; cases::COPY_WORDS];
    (0..blocks)
        .map(|_| cases::block(&mut c, &source, &mut destination))
        .collect()
}

#[test]
fn the_boards_f64_sums_differences_products_and_copies_are_the_desktops() {
    let mut qemu = Command::new("qemu-system-arm")
        .args(["-M", "mps2-an386", "-display", "none", "-monitor", "none"])
        .args(["-serial", "stdio", "-icount", "shift=0", "-kernel"])
        .arg(float_check())
        .stdout(Stdio::piped())
        .stdin(Stdio::null())
        .spawn()
        .expect("qemu-system-arm runs (apt-get install qemu-system-arm)");
    // Read on a thread, so that a board which stops (a copy that runs wild) fails the
    // test within the wait instead of hanging it.
    let mut out = qemu.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut bytes = vec![0u8; BLOCKS * 32];
        let _ = tx.send(out.read_exact(&mut bytes).map(|()| bytes));
    });
    let got = rx.recv_timeout(Duration::from_secs(120));
    let _ = qemu.kill();
    let _ = qemu.wait();
    let bytes = match got {
        Ok(Ok(b)) => b,
        Ok(Err(e)) => panic!("the board's line ended early: {e}"),
        Err(_) => panic!("the board sent fewer than {BLOCKS} blocks within 120 s"),
    };
    let want = desktop(BLOCKS);
    let names = ["a + b", "a - b", "a * b", "memcpy"];
    let mut wrong = Vec::new();
    for (i, w) in want.iter().enumerate() {
        for (k, name) in names.iter().enumerate() {
            let at = (i * 4 + k) * 8;
            let got = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
            if got != w[k] {
                wrong.push(format!("block {i}, {name}"));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of {} blocks differ: {}",
        wrong.len(),
        BLOCKS * 4,
        wrong[..wrong.len().min(12)].join("; ")
    );
}

/// The check can fail: a desktop that rounds one kind of pair differently is caught.
#[test]
fn a_one_ulp_difference_changes_the_blocks_hash() {
    let mut c = cases::Cases::new(cases::SEED);
    let (a, b) = c.next_pair();
    let r = (f64::from_bits(a) * f64::from_bits(b)).to_bits();
    assert_ne!(
        cases::mix(cases::HASH_START, r),
        cases::mix(cases::HASH_START, r ^ 1)
    );
    // NaNs of different bits count the same; a NaN is not a number.
    let nan = f64::NAN;
    let other = f64::from_bits(nan.to_bits() | 1 | (1 << 63));
    assert_eq!(cases::result(nan), cases::result(other));
    assert_ne!(cases::result(nan), cases::result(f64::INFINITY));
    // A copy one element short or long changes the words it hashes.
    let (size, to, n) = (4, 3, 5);
    assert!(cases::words_touched(size, to, n) * 8 > (to + n) * size);
}
