//! The serial link between the desktop (the plant) and a board (the controller): framed
//! messages with a CRC, read by one decoder on both sides.
//!
//! A frame is `A5 5A`, the payload's length (`u16`, little-endian), the payload, and the
//! CRC-32 (IEEE 802.3, reflected, the zip/Ethernet one) of the length and the payload
//! (`u32`, little-endian). A payload is one message in `postcard`'s encoding (see
//! [`crate::onboard`] for the messages). The decoder skips bytes until a sync pair, so a
//! reader may join a stream mid-frame; a frame whose length passes [`MAX_PAYLOAD`] or
//! whose CRC differs is an error, never a panic.
//!
//! A board writes one [`BOOT`] byte when its UART listens, before any frame; a reader
//! may wait for it or ignore it (the decoder skips it like any byte outside a frame).

#[allow(unused_imports)]
use crate::prelude::*;

/// The two bytes that open a frame.
pub const SYNC: [u8; 2] = [0xA5, 0x5A];

/// The byte a board writes once when it starts listening (not a sync byte).
pub const BOOT: u8 = 0x00;

/// The largest payload a frame may carry (bytes).
pub const MAX_PAYLOAD: usize = 2048;

/// Bytes a frame adds to its payload (sync, length, CRC).
pub const OVERHEAD: usize = 8;

const CRC_TABLE: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// A running CRC-32 (IEEE).
#[derive(Clone, Copy, Debug)]
pub struct Crc32(u32);

impl Default for Crc32 {
    fn default() -> Self {
        Self(0xFFFF_FFFF)
    }
}

impl Crc32 {
    /// Feed bytes.
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = CRC_TABLE[((self.0 ^ b as u32) & 0xFF) as usize] ^ (self.0 >> 8);
        }
    }

    /// The CRC of what was fed.
    pub fn finish(self) -> u32 {
        !self.0
    }

    /// The CRC of `bytes`.
    pub fn of(bytes: &[u8]) -> u32 {
        let mut c = Self::default();
        c.update(bytes);
        c.finish()
    }
}

/// What is wrong with a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Its length field passes [`MAX_PAYLOAD`].
    #[error("a frame announced {0} bytes, more than the {MAX_PAYLOAD} a frame may carry")]
    TooLong(usize),
    /// Its CRC differs from its content's.
    #[error("a frame's CRC is {got:08x}, its content's {want:08x}: the line corrupted it")]
    Crc {
        /// The CRC the frame carried.
        got: u32,
        /// The CRC of what arrived.
        want: u32,
    },
}

#[cfg(feature = "std")]
/// `payload` framed, appended to `out` (`Err` if it is too long).
pub fn encode_into(payload: &[u8], out: &mut Vec<u8>) -> Result<(), FrameError> {
    if payload.len() > MAX_PAYLOAD {
        return Err(FrameError::TooLong(payload.len()));
    }
    let len = (payload.len() as u16).to_le_bytes();
    out.extend_from_slice(&SYNC);
    out.extend_from_slice(&len);
    out.extend_from_slice(payload);
    let mut crc = Crc32::default();
    crc.update(&len);
    crc.update(payload);
    out.extend_from_slice(&crc.finish().to_le_bytes());
    Ok(())
}

/// Where the decoder is in a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Sync0,
    Sync1,
    Len0,
    Len1,
    Payload,
    Crc,
}

/// A frame decoder over a fixed buffer: bytes in, whole payloads out.
pub struct Decoder {
    buf: [u8; MAX_PAYLOAD],
    phase: Phase,
    len: usize,
    at: usize,
    crc: [u8; 4],
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    /// A decoder waiting for a frame.
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_PAYLOAD],
            phase: Phase::Sync0,
            len: 0,
            at: 0,
            crc: [0; 4],
        }
    }

    /// Is the decoder between frames (nothing of one read yet)?
    pub fn is_idle(&self) -> bool {
        self.phase == Phase::Sync0
    }

    /// Feed one byte: `Ok(Some(len))` when a whole frame arrived (its payload is
    /// [`Decoder::payload`]`[..len]` until the next call), `Err` for a bad frame (the
    /// decoder then waits for the next one).
    pub fn push(&mut self, b: u8) -> Result<Option<usize>, FrameError> {
        match self.phase {
            Phase::Sync0 => {
                if b == SYNC[0] {
                    self.phase = Phase::Sync1;
                }
            }
            Phase::Sync1 => {
                self.phase = match b {
                    _ if b == SYNC[1] => Phase::Len0,
                    _ if b == SYNC[0] => Phase::Sync1,
                    _ => Phase::Sync0,
                };
            }
            Phase::Len0 => {
                self.len = b as usize;
                self.phase = Phase::Len1;
            }
            Phase::Len1 => {
                self.len |= (b as usize) << 8;
                if self.len > MAX_PAYLOAD {
                    self.phase = Phase::Sync0;
                    return Err(FrameError::TooLong(self.len));
                }
                self.at = 0;
                self.phase = if self.len == 0 {
                    Phase::Crc
                } else {
                    Phase::Payload
                };
            }
            Phase::Payload => {
                self.buf[self.at] = b;
                self.at += 1;
                if self.at == self.len {
                    self.at = 0;
                    self.phase = Phase::Crc;
                }
            }
            Phase::Crc => {
                self.crc[self.at] = b;
                self.at += 1;
                if self.at == 4 {
                    self.phase = Phase::Sync0;
                    let got = u32::from_le_bytes(self.crc);
                    let mut crc = Crc32::default();
                    crc.update(&(self.len as u16).to_le_bytes());
                    crc.update(&self.buf[..self.len]);
                    let want = crc.finish();
                    if got != want {
                        return Err(FrameError::Crc { got, want });
                    }
                    return Ok(Some(self.len));
                }
            }
        }
        Ok(None)
    }

    /// The last whole frame's payload (the first `len` bytes).
    pub fn payload(&self) -> &[u8] {
        &self.buf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_crc_is_the_ieee_one() {
        // The check value of CRC-32/ISO-HDLC.
        assert_eq!(Crc32::of(b"123456789"), 0xCBF4_3926);
        assert_eq!(Crc32::of(b""), 0);
    }

    #[test]
    fn a_frame_reads_back_after_noise_and_a_flipped_bit_is_caught() {
        let mut bytes = vec![0x00, 0xA5, 0x13, 0xA5];
        encode_into(b"hello", &mut bytes).unwrap();
        let mut d = Decoder::new();
        let mut got = None;
        for &b in &bytes {
            if let Some(n) = d.push(b).unwrap() {
                got = Some(d.payload()[..n].to_vec());
            }
        }
        assert_eq!(got.as_deref(), Some(&b"hello"[..]));
        assert!(d.is_idle());
        let mut frame = Vec::new();
        encode_into(b"hello", &mut frame).unwrap();
        frame[6] ^= 0x04;
        let errors: Vec<_> = frame.iter().filter_map(|&b| d.push(b).err()).collect();
        assert!(matches!(errors[..], [FrameError::Crc { .. }]));
    }
}
