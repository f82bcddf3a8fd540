//! The serial link's frame decoder against random, truncated and corrupt input: an
//! error or nothing, never a panic and never a wrong payload; a good frame after any of
//! them reads back.

use pendulab_core::link::{encode_into, Decoder, FrameError, MAX_PAYLOAD};
use proptest::prelude::*;

/// Every frame `bytes` give, in order (payloads and errors).
fn decode(d: &mut Decoder, bytes: &[u8]) -> Vec<Result<Vec<u8>, FrameError>> {
    let mut out = Vec::new();
    for &b in bytes {
        match d.push(b) {
            Ok(Some(n)) => out.push(Ok(d.payload()[..n].to_vec())),
            Ok(None) => {}
            Err(e) => out.push(Err(e)),
        }
    }
    out
}

fn frame(payload: &[u8]) -> Vec<u8> {
    let mut v = Vec::new();
    encode_into(payload, &mut v).unwrap();
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn random_bytes_give_errors_or_nothing_never_a_panic(bytes in proptest::collection::vec(any::<u8>(), 0..5000)) {
        let mut d = Decoder::new();
        for p in decode(&mut d, &bytes).into_iter().flatten() {
            prop_assert!(p.len() <= MAX_PAYLOAD);
        }
    }

    #[test]
    fn a_frame_after_noise_reads_back_once(
        noise in proptest::collection::vec(any::<u8>(), 0..64),
        payload in proptest::collection::vec(any::<u8>(), 0..600),
    ) {
        // Noise that ends inside a frame's header may swallow the frame's first bytes;
        // two copies: the second one always reads back.
        let mut d = Decoder::new();
        let mut bytes = noise.clone();
        bytes.extend(frame(&payload));
        bytes.extend(frame(&payload));
        let good: Vec<_> = decode(&mut d, &bytes).into_iter().filter_map(Result::ok).collect();
        prop_assert!(good.last() == Some(&payload), "{:?}", good.last().map(|p| p.len()));
        // Random noise that passes for a frame (a CRC-32 match) is not expected.
        prop_assert!(good.iter().all(|p| *p == payload));
    }

    #[test]
    fn a_truncated_frame_gives_nothing_and_the_next_reads_back(
        payload in proptest::collection::vec(any::<u8>(), 1..300),
        cut in 0usize..1000,
    ) {
        let f = frame(&payload);
        let cut = cut % f.len();
        let mut d = Decoder::new();
        let got = decode(&mut d, &f[..cut]);
        prop_assert!(got.iter().all(|r| r.is_err()), "a frame from {cut} of {} bytes", f.len());
        // The decoder waits for the length the cut frame announced, taking the next
        // frames' bytes; past that (a CRC error), it finds the next whole frame.
        let copies = (payload.len() + 4) / frame(b"next").len() + 2;
        let after: Vec<u8> = (0..copies).flat_map(|_| frame(b"next")).collect();
        let next: Vec<_> = decode(&mut d, &after).into_iter().filter_map(Result::ok).collect();
        prop_assert!(next.last().map(Vec::as_slice) == Some(&b"next"[..]));
        // The cut frame itself reads back when the next frame's first byte happens to be
        // the one cut off (its CRC's last byte is 0xA5): then it is whole and right.
        prop_assert!(
            next.iter().all(|p| p == b"next" || *p == payload),
            "a wrong payload was accepted"
        );
    }

    #[test]
    fn a_flipped_bit_is_never_a_frame(
        payload in proptest::collection::vec(any::<u8>(), 0..300),
        at in any::<usize>(),
        bit in 0u8..8,
    ) {
        let mut f = frame(&payload);
        let at = at % f.len();
        f[at] ^= 1 << bit;
        let mut d = Decoder::new();
        let got = decode(&mut d, &f);
        prop_assert!(got.iter().all(|r| r.is_err()), "byte {at} bit {bit}: {got:?}");
    }
}

#[test]
fn a_length_past_the_limit_is_refused_at_once() {
    let mut d = Decoder::new();
    let n = (MAX_PAYLOAD + 1) as u16;
    let bytes = [0xA5, 0x5A, n as u8, (n >> 8) as u8];
    let got = decode(&mut d, &bytes);
    assert_eq!(got, vec![Err(FrameError::TooLong(MAX_PAYLOAD + 1))]);
    assert!(d.is_idle());
    let mut v = Vec::new();
    assert_eq!(
        encode_into(&vec![0; MAX_PAYLOAD + 1], &mut v),
        Err(FrameError::TooLong(MAX_PAYLOAD + 1))
    );
}
