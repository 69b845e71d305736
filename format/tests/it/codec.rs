//! Round trips, and one test per [`DecodeError`] / [`EncodeError`] variant that the bytes can
//! reach. Files that must pass the checksum but fail later are re-sealed with a fresh SHA-256.

use glory_format::{
    CHECKSUM_LEN, DecodeError, DecodeLimits, EncodeError, EncodeOptions, HEADER_LEN, Precision,
    Table, ValidationError, decode, decode_with_limits, encode, encode_unvalidated, read_header,
    synthetic,
};
use sha2::{Digest, Sha256};

fn opts() -> EncodeOptions {
    EncodeOptions::default()
}

/// Recomputes the trailing checksum, so that an edit reaches the checks after it.
fn reseal(mut b: Vec<u8>) -> Vec<u8> {
    let n = b.len() - CHECKSUM_LEN;
    let sum = Sha256::digest(&b[8..n]);
    b[n..].copy_from_slice(&sum);
    b
}

/// Replaces the compressed body and fixes the header's lengths and the checksum.
fn with_body(file: &[u8], raw: &[u8]) -> Vec<u8> {
    let compressed = zstd::bulk::compress(raw, 3).unwrap();
    let mut out = file[..HEADER_LEN].to_vec();
    out[32..40].copy_from_slice(&(raw.len() as u64).to_le_bytes());
    out[40..48].copy_from_slice(&(compressed.len() as u64).to_le_bytes());
    out.extend_from_slice(&compressed);
    out.extend_from_slice(&[0; CHECKSUM_LEN]);
    reseal(out)
}

fn raw_body(file: &[u8]) -> Vec<u8> {
    zstd::bulk::decompress(&file[HEADER_LEN..file.len() - CHECKSUM_LEN], 1 << 26).unwrap()
}

fn sample(p: Precision) -> (Table, Vec<u8>) {
    let t = synthetic::table(5, 19, p);
    let b = encode(&t, &opts()).unwrap();
    (t, b)
}

#[test]
fn round_trip_f64_is_exact() {
    let (t, b) = sample(Precision::F64);
    assert_eq!(decode(&b).unwrap(), t);
}

#[test]
fn round_trip_f32_is_the_narrowed_table() {
    let (t, b) = sample(Precision::F32);
    let back = decode(&b).unwrap();
    assert_eq!(back, t.narrowed());
    assert_ne!(back, t, "narrowing should have changed something");
    // Round to nearest binary32: relative error at most 2^-24 for normal-range values.
    let pairs = [
        (&t.p11, &back.p11),
        (&t.dolp, &back.dolp),
        (&t.cext_um2, &back.cext_um2),
        (&t.csca_um2, &back.csca_um2),
        (&t.cabs_um2, &back.cabs_um2),
        (&t.ssa, &back.ssa),
        (&t.g, &back.g),
        (&t.cback_um2_sr, &back.cback_um2_sr),
    ];
    for (a, b) in pairs {
        for (x, y) in a.iter().zip(b) {
            if x.abs() >= f32::MIN_POSITIVE as f64 {
                assert!(((x - y) / x).abs() <= 2f64.powi(-24), "{x} -> {y}");
            }
        }
    }
    // And f32 storage is about half the size.
    let (_, b64) = sample(Precision::F64);
    assert!(b.len() < b64.len());
}

#[test]
fn round_trip_at_every_level() {
    let t = synthetic::table(3, 10, Precision::F64);
    for level in [1, 3, 9, 19] {
        let b = encode(&t, &EncodeOptions { zstd_level: level }).unwrap();
        assert_eq!(decode(&b).unwrap(), t);
    }
    assert!(matches!(
        encode(&t, &EncodeOptions { zstd_level: 0 }),
        Err(EncodeError::BadLevel(0))
    ));
    assert!(matches!(
        encode(&t, &EncodeOptions { zstd_level: 22 }),
        Err(EncodeError::BadLevel(22))
    ));
}

#[test]
fn header_fields_are_where_the_spec_says() {
    let (t, b) = sample(Precision::F32);
    assert_eq!(&b[..8], b"GLORYLUT");
    let h = read_header(&b).unwrap();
    assert_eq!((h.major, h.minor, h.header_len, h.flags), (1, 1, 48, 1));
    assert_eq!((h.n_wavelengths, h.n_angles), (5, 19));
    assert_eq!(h.compressed_len as usize, b.len() - 48 - 32);
    assert_eq!(h.body_len as usize, raw_body(&b).len());
    assert_eq!(&b[28..32], &[0; 4]);
    let _ = t;
}

/// Format 1.1's liquid water per droplet survives the round trip; a negative one is refused.
#[test]
fn water_mass_round_trips_and_must_not_be_negative() {
    let (t, b) = sample(Precision::F64);
    let w = t.moments.water_mass_g.expect("synthetic tables carry it");
    assert_eq!(decode(&b).unwrap().moments.water_mass_g, Some(w));
    let mut bad = t.clone();
    bad.moments.water_mass_g = Some(-1e-9);
    assert!(encode(&bad, &opts()).is_err());
    let mut none = t;
    none.moments.water_mass_g = None;
    let back = decode(&encode(&none, &opts()).unwrap()).unwrap();
    assert_eq!(back.moments.water_mass_g, None);
}

#[test]
fn too_short() {
    let (_, b) = sample(Precision::F64);
    assert!(matches!(
        decode(&b[..79]),
        Err(DecodeError::TooShort { len: 79, min: 80 })
    ));
    assert!(matches!(decode(&[]), Err(DecodeError::TooShort { .. })));
}

#[test]
fn bad_magic() {
    let (_, mut b) = sample(Precision::F64);
    b[0] = b'X';
    assert!(matches!(decode(&b), Err(DecodeError::BadMagic)));
}

#[test]
fn newer_major_is_refused_with_a_message_that_says_so() {
    let (_, mut b) = sample(Precision::F64);
    b[8..10].copy_from_slice(&2u16.to_le_bytes());
    b[10..12].copy_from_slice(&0u16.to_le_bytes());
    let err = decode(&reseal(b)).unwrap_err();
    assert!(matches!(
        err,
        DecodeError::UnsupportedVersion {
            major: 2,
            minor: 0,
            supported: 1
        }
    ));
    let msg = err.to_string();
    assert!(msg.contains("newer"), "{msg}");
    assert!(msg.contains("2.0"), "{msg}");
}

#[test]
fn newer_minor_is_read() {
    let (t, mut b) = sample(Precision::F64);
    b[10..12].copy_from_slice(&7u16.to_le_bytes());
    assert_eq!(decode(&reseal(b)).unwrap(), t);
}

#[test]
fn newer_minor_with_a_longer_header_and_extra_body_fields_is_read() {
    // A 1.1 writer may extend the header and add body fields; a 1.0 reader skips both.
    let (t, b) = sample(Precision::F64);
    let raw = raw_body(&b);
    // Append one map entry: bump the map16 count (0xde) and add "future": true.
    assert_eq!(raw[0], 0xde);
    let mut raw2 = raw.clone();
    let n = u16::from_be_bytes([raw[1], raw[2]]) + 1;
    raw2[1..3].copy_from_slice(&n.to_be_bytes());
    raw2.extend_from_slice(&[0xa6, b'f', b'u', b't', b'u', b'r', b'e', 0xc3]);
    let file = with_body(&b, &raw2);
    let mut longer = file[..HEADER_LEN].to_vec();
    longer[10..12].copy_from_slice(&1u16.to_le_bytes());
    longer[12..16].copy_from_slice(&56u32.to_le_bytes());
    longer.extend_from_slice(&[0xab; 8]);
    longer.extend_from_slice(&file[HEADER_LEN..]);
    assert_eq!(decode(&reseal(longer)).unwrap(), t);
}

#[test]
fn major_zero_and_short_header_are_bad_headers() {
    let (_, b) = sample(Precision::F64);
    let mut z = b.clone();
    z[8..10].copy_from_slice(&0u16.to_le_bytes());
    assert!(matches!(decode(&reseal(z)), Err(DecodeError::BadHeader(_))));
    let mut s = b.clone();
    s[12..16].copy_from_slice(&40u32.to_le_bytes());
    assert!(matches!(decode(&reseal(s)), Err(DecodeError::BadHeader(_))));
    let mut o = b;
    o[40..48].copy_from_slice(&u64::MAX.to_le_bytes());
    assert!(matches!(decode(&o), Err(DecodeError::BadHeader(_))));
}

#[test]
fn flipped_bit_is_a_checksum_mismatch() {
    let (_, b) = sample(Precision::F64);
    // One bit in the body, one in the header, one in the checksum itself.
    for at in [HEADER_LEN + 10, 21, b.len() - 1] {
        let mut c = b.clone();
        c[at] ^= 0x10;
        assert!(
            matches!(decode(&c), Err(DecodeError::ChecksumMismatch)),
            "byte {at}"
        );
    }
}

#[test]
fn truncated_and_trailing() {
    let (_, b) = sample(Precision::F64);
    let n = b.len() as u64;
    assert!(matches!(
        decode(&b[..b.len() - 1]),
        Err(DecodeError::Truncated { expected, actual }) if expected == n && actual == n - 1
    ));
    let mut longer = b.clone();
    longer.push(0);
    assert!(matches!(
        decode(&longer),
        Err(DecodeError::TrailingBytes { extra: 1 })
    ));
}

#[test]
fn oversize_declared_length_is_refused_before_decompressing() {
    let (_, b) = sample(Precision::F64);
    let mut c = b.clone();
    c[32..40].copy_from_slice(&(1u64 << 40).to_le_bytes());
    assert!(matches!(
        decode(&reseal(c)),
        Err(DecodeError::TooLarge { what: "body length", declared, .. }) if declared == 1 << 40
    ));
    let small = DecodeLimits {
        max_body_bytes: 100,
        ..DecodeLimits::default()
    };
    assert!(matches!(
        decode_with_limits(&b, &small),
        Err(DecodeError::TooLarge { .. })
    ));
    let few = DecodeLimits {
        max_points: 10,
        ..DecodeLimits::default()
    };
    assert!(matches!(
        decode_with_limits(&b, &few),
        Err(DecodeError::TooLarge {
            what: "grid points",
            declared: 95,
            limit: 10
        })
    ));
}

#[test]
fn understated_or_overstated_body_length() {
    let (_, b) = sample(Precision::F64);
    let real = raw_body(&b).len() as u64;
    for declared in [real - 1, real + 1, 0] {
        let mut c = b.clone();
        c[32..40].copy_from_slice(&declared.to_le_bytes());
        assert!(
            matches!(decode(&reseal(c)), Err(DecodeError::BodyLength { declared: d, .. }) if d == declared),
            "declared {declared}"
        );
    }
}

#[test]
fn body_that_is_not_zstd() {
    let (_, b) = sample(Precision::F64);
    let mut c = b.clone();
    for x in &mut c[HEADER_LEN..b.len() - CHECKSUM_LEN] {
        *x = 0x55;
    }
    assert!(matches!(
        decode(&reseal(c)),
        Err(DecodeError::Decompress(_))
    ));
}

#[test]
fn body_that_is_not_a_table() {
    let (_, b) = sample(Precision::F64);
    for raw in [&b"\x93\x01\x02\x03"[..], b"\xc1", b"\x81\xa3key\xc0", b""] {
        let c = with_body(&b, raw);
        assert!(
            matches!(decode(&c), Err(DecodeError::Msgpack(_))),
            "{raw:?}"
        );
    }
}

#[test]
fn header_disagreeing_with_body() {
    let (_, b) = sample(Precision::F64);
    let mut c = b.clone();
    c[24..28].copy_from_slice(&20u32.to_le_bytes());
    assert!(matches!(
        decode(&reseal(c)),
        Err(DecodeError::HeaderMismatch {
            field: "n_angles",
            header: 20,
            body: 19
        })
    ));
    let mut f = b;
    f[16] = 1; // claims f32
    assert!(matches!(
        decode(&reseal(f)),
        Err(DecodeError::HeaderMismatch { .. })
    ));
}

#[test]
fn nan_in_arrays_is_refused() {
    for p in [Precision::F32, Precision::F64] {
        let (mut t, _) = sample(p);
        t.p11[7] = f64::NAN;
        assert!(matches!(
            encode(&t, &opts()),
            Err(EncodeError::Invalid(ValidationError::NonFinite {
                field: "p11",
                index: 7,
                ..
            }))
        ));
        let b = encode_unvalidated(&t, &opts()).unwrap();
        assert!(matches!(
            decode(&b),
            Err(DecodeError::Invalid(ValidationError::NonFinite {
                field: "p11",
                index: 7,
                ..
            }))
        ));
        let (mut t, _) = sample(p);
        t.g[2] = f64::INFINITY;
        assert!(matches!(
            encode(&t, &opts()),
            Err(EncodeError::Invalid(ValidationError::NonFinite {
                field: "g",
                index: 2,
                ..
            }))
        ));
    }
}

#[test]
fn f32_overflow_is_an_encode_error() {
    let (mut t, _) = sample(Precision::F32);
    t.cback_um2_sr[1] = 1e300;
    assert!(matches!(
        encode(&t, &opts()),
        Err(EncodeError::F32Overflow {
            field: "cback_um2_sr",
            index: 1,
            ..
        })
    ));
}

#[test]
fn array_length_mismatch_is_refused() {
    let (mut t, _) = sample(Precision::F64);
    t.dolp.pop();
    assert!(matches!(
        encode(&t, &opts()),
        Err(EncodeError::Invalid(ValidationError::ArrayLength {
            field: "dolp",
            expected: 95,
            actual: 94
        }))
    ));
    let b = encode_unvalidated(&t, &opts()).unwrap();
    assert!(matches!(
        decode(&b),
        Err(DecodeError::BlobLength {
            field: "dolp",
            expected: 760,
            actual: 752
        })
    ));
    let (mut t, _) = sample(Precision::F32);
    t.ssa.push(0.5);
    let b = encode_unvalidated(&t, &opts()).unwrap();
    assert!(matches!(
        decode(&b),
        Err(DecodeError::BlobLength {
            field: "ssa",
            expected: 20,
            actual: 24
        })
    ));
}

#[test]
fn semantic_checks_on_decode() {
    type Case = (Box<dyn Fn(&mut Table)>, fn(&ValidationError) -> bool);
    let cases: Vec<Case> = vec![
        (
            Box::new(|t| t.id = synthetic::key(2, 2, Precision::F64).id()),
            |e| matches!(e, ValidationError::IdMismatch { .. }),
        ),
        (Box::new(|t| t.ssa[0] = 1.5), |e| {
            matches!(e, ValidationError::OutOfRange { field: "ssa", .. })
        }),
        (Box::new(|t| t.p11[3] = -1.0), |e| {
            matches!(e, ValidationError::OutOfRange { field: "p11", .. })
        }),
        (Box::new(|t| t.dolp[3] = 1.1), |e| {
            matches!(e, ValidationError::OutOfRange { field: "dolp", .. })
        }),
        (Box::new(|t| t.cabs_um2[0] = -1.0), |e| {
            matches!(
                e,
                ValidationError::OutOfRange {
                    field: "cabs_um2",
                    ..
                }
            )
        }),
        (Box::new(|t| t.moments.veff = f64::NAN), |e| {
            matches!(e, ValidationError::NonFinite { .. })
        }),
        (Box::new(|t| t.tolerance = 1e-3), |e| {
            matches!(e, ValidationError::ToleranceMismatch { .. })
        }),
        (Box::new(|t| t.precision = Precision::F32), |e| {
            matches!(e, ValidationError::PrecisionMismatch { .. })
        }),
        (Box::new(|t| t.wavelengths_nm[1] += 1.0), |e| {
            matches!(
                e,
                ValidationError::GridMismatch {
                    field: "wavelengths_nm"
                }
            )
        }),
        (
            Box::new(|t| {
                t.key.angles_deg.swap(0, 1);
                t.angles_deg = t.key.angles_deg.clone();
                t.id = t.key.id();
            }),
            |e| matches!(e, ValidationError::Key(_)),
        ),
    ];
    for (i, (edit, want)) in cases.iter().enumerate() {
        let (mut t, _) = sample(Precision::F64);
        edit(&mut t);
        let e = t.validate().unwrap_err();
        assert!(want(&e), "case {i}: {e}");
        assert!(
            matches!(encode(&t, &opts()), Err(EncodeError::Invalid(_))),
            "case {i}"
        );
        let b = encode_unvalidated(&t, &opts()).unwrap();
        match decode(&b) {
            Err(DecodeError::Invalid(e)) => assert!(want(&e), "case {i}: {e}"),
            // A precision flip also makes the header disagree with the body's arrays.
            Err(DecodeError::BlobLength { .. }) if i == 7 => {}
            other => panic!("case {i}: {other:?}"),
        }
    }
}

#[test]
fn deeply_nested_mixtures_are_refused_without_deep_recursion() {
    use glory_format::{DistributionSpec, KeyError, MixtureComponent};
    let nest = |depth: usize| {
        let mut d = DistributionSpec::Mono { r_um: 5.0 };
        for _ in 0..depth {
            d = DistributionSpec::Mixture {
                components: vec![MixtureComponent {
                    weight: 1.0,
                    distribution: d,
                }],
            };
        }
        d
    };
    // Deeper than the MessagePack depth limit: refused while parsing.
    let (mut t, _) = sample(Precision::F64);
    t.key.distribution = nest(100);
    let b = encode_unvalidated(&t, &opts()).unwrap();
    assert!(matches!(decode(&b), Err(DecodeError::Msgpack(_))));
    // Parsable but deeper than MAX_MIXTURE_DEPTH: refused by validation, before the id.
    let (mut t, _) = sample(Precision::F64);
    t.key.distribution = nest(20);
    let b = encode_unvalidated(&t, &opts()).unwrap();
    assert!(matches!(
        decode(&b),
        Err(DecodeError::Invalid(ValidationError::Key(
            KeyError::Invalid { .. }
        )))
    ));
    // Within the limit: fine.
    let (mut t, _) = sample(Precision::F64);
    t.key.distribution = nest(3);
    t.id = t.key.id();
    assert_eq!(decode(&encode(&t, &opts()).unwrap()).unwrap(), t);
}
