//! Corrupted and truncated files never panic and never decode to a different table.
//!
//! The checksum catches raw corruption; the `resealed` properties recompute it after the damage
//! so that the header, decompression, MessagePack and validation paths see hostile input too.

use std::sync::OnceLock;

use glory_format::{
    CHECKSUM_LEN, DecodeLimits, EncodeOptions, HEADER_LEN, Precision, Table, decode,
    decode_with_limits, encode, synthetic,
};
use proptest::prelude::*;
use sha2::{Digest, Sha256};

fn sample() -> &'static (Table, Vec<u8>) {
    static S: OnceLock<(Table, Vec<u8>)> = OnceLock::new();
    S.get_or_init(|| {
        let t = synthetic::table(4, 9, Precision::F32);
        let b = encode(&t, &EncodeOptions::default()).unwrap();
        (t.narrowed(), b)
    })
}

fn reseal(mut b: Vec<u8>) -> Vec<u8> {
    if b.len() >= 8 + CHECKSUM_LEN {
        let n = b.len() - CHECKSUM_LEN;
        let sum = Sha256::digest(&b[8..n]);
        b[n..].copy_from_slice(&sum);
    }
    b
}

/// A decode that succeeded must give the original table or, after resealing, a valid one.
fn check_ok_is_valid(r: Result<Table, glory_format::DecodeError>) {
    if let Ok(t) = r {
        t.validate().expect("decode returned an invalid table");
    }
}

proptest! {
    #[test]
    fn any_bit_flip_is_an_error(bit in 0usize..(1 << 20)) {
        let (_, b) = sample();
        let mut c = b.clone();
        let bit = bit % (c.len() * 8);
        c[bit / 8] ^= 1 << (bit % 8);
        prop_assert!(decode(&c).is_err());
    }

    #[test]
    fn any_truncation_is_an_error(len in 0usize..(1 << 20)) {
        let (_, b) = sample();
        let len = len % b.len();
        prop_assert!(decode(&b[..len]).is_err());
    }

    #[test]
    fn overwritten_bytes_never_give_different_content(
        edits in proptest::collection::vec((0usize..(1 << 20), any::<u8>()), 1..8)
    ) {
        let (t, b) = sample();
        let mut c = b.clone();
        for (at, v) in edits {
            let n = c.len();
            c[at % n] = v;
        }
        match decode(&c) {
            Ok(back) => prop_assert_eq!(&back, t),
            Err(_) => prop_assert!(c != *b),
        }
    }

    #[test]
    fn random_bytes_after_a_valid_prefix_never_panic(
        prefix in 0usize..64, tail in proptest::collection::vec(any::<u8>(), 0..512)
    ) {
        let (_, b) = sample();
        let mut c = b[..prefix.min(b.len())].to_vec();
        c.extend_from_slice(&tail);
        let _ = decode(&c);
        check_ok_is_valid(decode(&reseal(c)));
    }

    #[test]
    fn resealed_header_and_body_damage_never_panics(
        edits in proptest::collection::vec((0usize..(1 << 20), any::<u8>()), 1..6),
        cut in proptest::option::of(0usize..(1 << 20)),
    ) {
        let (_, b) = sample();
        let mut c = b.clone();
        for (at, v) in edits {
            let n = c.len() - CHECKSUM_LEN;
            c[at % n] = v;
        }
        if let Some(cut) = cut {
            c.truncate(cut % (c.len() + 1));
        }
        let limits = DecodeLimits { max_body_bytes: 1 << 20, max_points: 1 << 16 };
        check_ok_is_valid(decode_with_limits(&reseal(c), &limits));
    }

    #[test]
    fn damaged_msgpack_body_never_panics(
        edits in proptest::collection::vec((0usize..(1 << 20), any::<u8>()), 1..6),
        cut in proptest::option::of(0usize..(1 << 20)),
    ) {
        let (_, b) = sample();
        let mut raw = zstd::bulk::decompress(&b[HEADER_LEN..b.len() - CHECKSUM_LEN], 1 << 20).unwrap();
        for (at, v) in edits {
            let n = raw.len();
            raw[at % n] = v;
        }
        if let Some(cut) = cut {
            raw.truncate(cut % (raw.len() + 1));
        }
        let compressed = zstd::bulk::compress(&raw, 1).unwrap();
        let mut c = b[..HEADER_LEN].to_vec();
        c[32..40].copy_from_slice(&(raw.len() as u64).to_le_bytes());
        c[40..48].copy_from_slice(&(compressed.len() as u64).to_le_bytes());
        c.extend_from_slice(&compressed);
        c.extend_from_slice(&[0; CHECKSUM_LEN]);
        check_ok_is_valid(decode(&reseal(c)));
    }
}
