//! The operands `float-check` computes on the board and `tests/board_arithmetic.rs` on the
//! desktop: the same sequence on both, from a seed, so the two can compare results.
//!
//! Most are pairs the fast paths of `float.rs` take, built to hit what is hard to get
//! right there: cancellation, alignment shifts around 32 and past 53, exact ties, carries
//! out of rounding, results at the edge of the normal range; the rest are zeros,
//! subnormals, infinities and NaNs, which take compiler-builtins' path.

/// Operand pairs, deterministic from a seed (SplitMix64 underneath).
pub struct Cases {
    state: u64,
    index: u64,
}

/// The seed `float-check` and the desktop both start from.
pub const SEED: u64 = 0x5EED_F10A_7C4E_C4ED;

/// How many kinds of pair `Cases` cycles through.
pub const KINDS: u64 = 11;

impl Cases {
    /// The sequence that starts from `seed`.
    pub const fn new(seed: u64) -> Self {
        Cases {
            state: seed,
            index: 0,
        }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A double of this sign bit, biased exponent and 52 fraction bits.
    fn make(sign: u64, exponent: u64, fraction: u64) -> u64 {
        (sign << 63) | ((exponent & 0x7FF) << 52) | (fraction & ((1 << 52) - 1))
    }

    /// A normal exponent near `e`, within `spread` either way, kept in 1..=2046.
    fn near(&mut self, e: i64, spread: u64) -> u64 {
        let d = (self.next_u64() % (2 * spread + 1)) as i64 - spread as i64;
        (e + d).clamp(1, 2046) as u64
    }

    /// A zero, a subnormal, an infinity, a NaN or a normal, chosen by `t`, from `bits`.
    fn special(t: u64, bits: u64) -> u64 {
        let fraction = bits & ((1 << 52) - 1);
        match t % 7 {
            0 | 1 => 0,
            2 => fraction,
            3 => 0x7FF << 52,
            4 => (0x7FF << 52) | fraction | 1,
            5 => 1,
            _ => Self::make(0, 1 + (bits >> 53) % 2046, bits),
        }
    }

    /// The next pair, as bit patterns.
    pub fn next_pair(&mut self) -> (u64, u64) {
        let kind = self.index % KINDS;
        self.index += 1;
        let r = self.next_u64();
        let s = self.next_u64();
        let t = self.next_u64();
        let (sa, sb) = (r >> 63, s >> 63);
        match kind {
            // Any bits at all.
            0 => (r, s),
            // Normals with exponents a few apart: cancellation, carries.
            1 => {
                let e = self.near(1023, 600);
                let f = self.near(e as i64, 3);
                (Self::make(sa, e, r), Self::make(sb, f, s))
            }
            // Nearly equal magnitudes, opposite signs: massive cancellation.
            2 => {
                let e = self.near(1023, 900);
                let b = r ^ (t & (0xFFF >> (t >> 60)));
                (Self::make(0, e, r), Self::make(1, e, b))
            }
            // Alignment shifts around the word boundary and the significand's length.
            3 => {
                let e = self.near(1023, 500);
                let d = [31, 32, 33, 52, 53, 54, 55, 63, 64, 65][(t % 10) as usize];
                let f = (e as i64 - d as i64).max(1) as u64;
                (Self::make(sa, e, r), Self::make(sb, f, s))
            }
            // Short significands: exact results and exact ties, in sums and products.
            4 => {
                let keep = 1 + t % 30;
                let mask = !((1u64 << (52 - keep)) - 1);
                let e = self.near(1023, 40);
                let f = self.near(e as i64, 60);
                (Self::make(sa, e, r & mask), Self::make(sb, f, s & mask))
            }
            // All-ones significands: rounding carries out into the exponent.
            5 => {
                let low = (t % 12) as u32;
                let e = self.near(1023, 300);
                let f = self.near(e as i64, 2);
                let ones = (1u64 << 52) - 1;
                (
                    Self::make(sa, e, ones ^ (r & low as u64)),
                    Self::make(sb, f, s),
                )
            }
            // Products and sums at the top and bottom of the normal range.
            6 => {
                let (e, f) = if t & 1 == 0 {
                    let e = self.near(1500, 300);
                    (e, self.near(2046 + 1023 - e as i64, 2))
                } else {
                    let e = self.near(500, 300);
                    (e, self.near(1 + 1023 - e as i64, 3))
                };
                (Self::make(sa, e, r), Self::make(sb, f, s))
            }
            // The biggest and smallest normals against each other.
            7 => {
                let e = [1, 2, 2045, 2046][(t % 4) as usize];
                let f = self.near(e as i64, 2);
                (Self::make(sa, e, r), Self::make(sb, f, s))
            }
            // Zeros, subnormals, infinities and NaNs against normals.
            8 => {
                let e = self.near(1023, 1022);
                (Self::special(t, r) | (sa << 63), Self::make(sb, e, s))
            }
            // ... and against each other.
            9 => (
                Self::special(t, r) | (sa << 63),
                Self::special(t >> 8, s) | (sb << 63),
            ),
            // Small integers and binary fractions, as a model's constants are.
            _ => {
                let a = (r % 2001) as f64 / 8.0 - 125.0;
                let b = (s % 2001) as f64 / 16.0 - 62.5;
                (a.to_bits(), b.to_bits())
            }
        }
    }
}

/// A result as the hash takes it: every NaN counts as one, since the desktop's hardware
/// and compiler-builtins choose different NaN bits (and a NaN is not a number to compare).
pub fn result(x: f64) -> u64 {
    let bits = x.to_bits();
    let nan = bits & 0x7FF0_0000_0000_0000 == 0x7FF0_0000_0000_0000 && bits << 12 != 0;
    if nan {
        0x7FF8_0000_0000_0000
    } else {
        bits
    }
}

/// One word into a hash (FNV-1a over its bytes).
pub fn mix(hash: u64, bits: u64) -> u64 {
    let mut h = hash;
    for byte in bits.to_le_bytes() {
        h = (h ^ byte as u64).wrapping_mul(0x0000_0100_0000_01B3);
    }
    h
}

/// A block's hash before its first result.
pub const HASH_START: u64 = 0xCBF2_9CE4_8422_2325;

/// Results per block: the board sends one hash per block and operation.
pub const BLOCK: u64 = 256;

/// Copies checked per block: `memcpy` of 1-, 4- and 8-byte elements.
pub const COPIES: u64 = 8;

/// The copies' buffers, in 8-byte words: room for 7 + 24 elements of 8 bytes, and more.
pub const COPY_WORDS: usize = 40;

/// The words copies read from.
pub fn source() -> [u64; COPY_WORDS] {
    core::array::from_fn(|i| (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// The words a copy's destination holds before it.
pub const FILL: u64 = 0xEEEE_EEEE_EEEE_EEEE;

/// One copy, from the pair's bits: the element size (1, 4 or 8 bytes), the source's and
/// the destination's offset in elements (0..8) and the number of elements (0..=24).
pub fn copy_of(a: u64, b: u64) -> (usize, usize, usize, usize) {
    let size = [1, 4, 8][(a % 3) as usize];
    (
        size,
        (a >> 8) as usize % 8,
        (a >> 16) as usize % 8,
        (b % 25) as usize,
    )
}

/// The destination's words a copy may change, and one past them (a copy that runs long
/// shows in it).
pub fn words_touched(size: usize, to: usize, n: usize) -> usize {
    ((to + n) * size).div_ceil(8) + 1
}

/// One block: `COPIES` copies, then `BLOCK` pairs added, subtracted and multiplied, with
/// the arithmetic and `memcpy` of whatever this is compiled for. The hashes of the sums,
/// the differences, the products and the copies' destinations.
pub fn block(
    cases: &mut Cases,
    source: &[u64; COPY_WORDS],
    destination: &mut [u64; COPY_WORDS],
) -> [u64; 4] {
    use core::hint::black_box;
    let mut h = [HASH_START; 4];
    for _ in 0..COPIES {
        let (a, b) = cases.next_pair();
        let (size, from, to, n) = copy_of(a, b);
        destination.fill(FILL);
        // SAFETY: `copy_of` keeps both ranges inside the buffers, aligned to `size`.
        unsafe {
            let s = (source.as_ptr() as *const u8).add(from * size);
            let d = (destination.as_mut_ptr() as *mut u8).add(to * size);
            copy(size, s, d, black_box(n));
        }
        for &w in &destination[..words_touched(size, to, n)] {
            h[3] = mix(h[3], w);
        }
    }
    for _ in 0..BLOCK {
        let (a, b) = cases.next_pair();
        let (a, b) = (black_box(f64::from_bits(a)), black_box(f64::from_bits(b)));
        h[0] = mix(h[0], result(black_box(a + b)));
        h[1] = mix(h[1], result(black_box(a - b)));
        h[2] = mix(h[2], result(black_box(a * b)));
    }
    h
}

/// `n` elements of `size` bytes from `s` to `d`, as the compiler calls `memcpy` for them
/// (on the board: `__aeabi_memcpy`, `__aeabi_memcpy4`, `__aeabi_memcpy8`).
///
/// # Safety
/// Both ranges lie in their buffers, do not overlap and are aligned to `size`.
#[inline(never)]
unsafe fn copy(size: usize, s: *const u8, d: *mut u8, n: usize) {
    unsafe {
        match size {
            8 => core::ptr::copy_nonoverlapping(s as *const u64, d as *mut u64, n),
            4 => core::ptr::copy_nonoverlapping(s as *const u32, d as *mut u32, n),
            _ => core::ptr::copy_nonoverlapping(s, d, n),
        }
    }
}
