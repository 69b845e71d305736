//! SPEC.md §4 step 7 and §6.3: the compressed bytes are exactly one standard zstd frame with its
//! content size in its header, and the body is exactly one MessagePack map. Other framings are
//! refused with their own errors, and glory's encoder never writes them.

use std::io::Write;

use glory_format::{
    CHECKSUM_LEN, DecodeError, EncodeOptions, HEADER_LEN, Precision, ZSTD_FRAME_MAGIC, decode,
    encode, synthetic,
};

use crate::common::{
    Msg, Variant, assert_glory_classifies, raw_body, sample, variant, with_body, with_frame,
};

fn compress(raw: &[u8]) -> Vec<u8> {
    zstd::bulk::compress(raw, 3).unwrap()
}

/// A skippable frame (RFC 8878 §3.1.2) holding `data`.
fn skippable(data: &[u8]) -> Vec<u8> {
    let mut f = vec![0x50, 0x2a, 0x4d, 0x18];
    f.extend_from_slice(&(data.len() as u32).to_le_bytes());
    f.extend_from_slice(data);
    f
}

/// `frame` (single-segment, as zstd writes small frames) with its header rewritten: a window
/// descriptor byte `window` instead of the single-segment flag, and a 4-byte content size or
/// none. The blocks are unchanged.
fn reframed(frame: &[u8], window: u8, content_size: bool) -> Vec<u8> {
    let fhd = frame[4];
    assert_eq!(fhd & 0x20, 0x20, "expected a single-segment frame");
    assert_eq!(fhd & 0x03, 0, "expected no dictionary id");
    let fcs_len = [1, 2, 4, 8][(fhd >> 6) as usize];
    let fcs = &frame[5..5 + fcs_len];
    let mut size = fcs.iter().rev().fold(0u64, |a, &x| (a << 8) | x as u64);
    if fcs_len == 2 {
        size += 256;
    }
    let checksum = fhd & 0x04;
    let mut out = ZSTD_FRAME_MAGIC.to_vec();
    if content_size {
        out.push(0x80 | checksum);
        out.push(window);
        out.extend_from_slice(&(size as u32).to_le_bytes());
    } else {
        out.push(checksum);
        out.push(window);
    }
    out.extend_from_slice(&frame[5 + fcs_len..]);
    out
}

pub fn variants() -> Vec<Variant> {
    let (_, b) = sample(Precision::F64);
    let raw = raw_body(&b);
    let n = raw.len() as u64;
    let frame = compress(&raw);
    let half = raw.len() / 2;
    let mut v = vec![
        variant(
            "not zstd",
            with_frame(&b, &vec![0x55; frame.len()], n),
            "Decompress",
        ),
        variant("empty frame bytes", with_frame(&b, &[], n), "Decompress"),
        variant(
            "frame magic only",
            with_frame(&b, &ZSTD_FRAME_MAGIC, n),
            "Decompress",
        ),
        variant(
            "skippable frame first",
            with_frame(&b, &[skippable(b"x"), frame.clone()].concat(), n),
            "Decompress",
        ),
        variant(
            "frame cut by one byte",
            with_frame(&b, &frame[..frame.len() - 1], n),
            "Decompress",
        ),
        variant(
            "two frames",
            with_frame(
                &b,
                &[compress(&raw[..half]), compress(&raw[half..])].concat(),
                n,
            ),
            "DataAfterFrame",
        ),
        variant(
            "an empty frame after",
            with_frame(&b, &[frame.clone(), compress(b"")].concat(), n),
            "DataAfterFrame",
        ),
        variant(
            "a zero byte after",
            with_frame(&b, &[&frame[..], &[0]].concat(), n),
            "DataAfterFrame",
        ),
        variant(
            "skippable frame after",
            with_frame(&b, &[frame.clone(), skippable(b"")].concat(), n),
            "DataAfterFrame",
        ),
        variant(
            "no content size",
            with_frame(&b, &reframed(&frame, 0x70, false), n),
            "NoContentSize",
        ),
        variant(
            "content size one more than body_len",
            with_frame(&b, &frame, n - 1),
            "BodyLength",
        ),
        variant(
            "content size one less than body_len",
            with_frame(&b, &frame, n + 1),
            "BodyLength",
        ),
        variant(
            "window 2^24",
            with_frame(&b, &reframed(&frame, 0x70, true), n),
            "ok",
        ),
        variant(
            "window 2^25",
            with_frame(&b, &reframed(&frame, 0x78, true), n),
            "Decompress",
        ),
    ];
    // The same without a content size, as a streaming compressor writes it.
    let mut e = zstd::stream::write::Encoder::new(Vec::new(), 3).unwrap();
    e.include_contentsize(false).unwrap();
    e.write_all(&raw).unwrap();
    v.push(variant(
        "streamed without a content size",
        with_frame(&b, &e.finish().unwrap(), n),
        "NoContentSize",
    ));
    // A content checksum is allowed (glory does not write one).
    let mut e = zstd::stream::write::Encoder::new(Vec::new(), 3).unwrap();
    e.include_checksum(true).unwrap();
    e.include_contentsize(true).unwrap();
    e.set_pledged_src_size(Some(n)).unwrap();
    e.write_all(&raw).unwrap();
    let checked = e.finish().unwrap();
    assert_eq!(checked[4] & 0x04, 0x04, "the frame should carry a checksum");
    v.push(variant(
        "with a content checksum",
        with_frame(&b, &checked, n),
        "ok",
    ));
    let mut bad_sum = checked.clone();
    let last = bad_sum.len() - 1;
    bad_sum[last] ^= 1;
    v.push(variant(
        "with a wrong content checksum",
        with_frame(&b, &bad_sum, n),
        "Decompress",
    ));
    // One map and nothing after it.
    for (name, extra) in [
        ("a nil after the map", vec![0xc0]),
        ("a second map after the map", vec![0x80]),
        ("the body twice", raw.clone()),
    ] {
        v.push(variant(
            name,
            with_body(&b, &[&raw[..], &extra].concat()),
            "DataAfterMap",
        ));
    }
    v.push(variant(
        "a truncated map",
        with_body(&b, &raw[..raw.len() - 1]),
        "Msgpack",
    ));
    v.push(variant(
        "an array, not a map",
        with_body(&b, &Msg::Arr(vec![]).to_bytes()),
        "Msgpack",
    ));
    v.push(variant("an empty body", with_body(&b, &[]), "Msgpack"));
    v
}

#[test]
fn glory_classifies_other_framings_as_the_spec_says() {
    assert_glory_classifies(&variants());
}

#[test]
fn the_new_errors_say_how_much_follows() {
    let (_, b) = sample(Precision::F64);
    let raw = raw_body(&b);
    let frame = compress(&raw);
    let c = with_frame(&b, &[&frame[..], &[1, 2, 3]].concat(), raw.len() as u64);
    assert!(matches!(
        decode(&c),
        Err(DecodeError::DataAfterFrame { extra: 3 })
    ));
    let c = with_body(&b, &[&raw[..], &[0xc0, 0xc0]].concat());
    assert!(matches!(
        decode(&c),
        Err(DecodeError::DataAfterMap { extra: 2 })
    ));
}

/// Every file glory writes has one frame, the content size in its header, and one map.
#[test]
fn glory_writes_one_frame_with_its_content_size_and_one_map() {
    let mut cases = Vec::new();
    for p in [Precision::F32, Precision::F64] {
        for (nw, na) in [(1, 1), (3, 5), (7, 37)] {
            for level in 1..=19 {
                cases.push((synthetic::table(nw, na, p), level));
            }
        }
        for level in [1, 3, 9, 19] {
            cases.push((synthetic::table(41, 601, p), level));
        }
    }
    for (t, level) in cases {
        let b = encode(&t, &EncodeOptions { zstd_level: level }).unwrap();
        let compressed = &b[HEADER_LEN..b.len() - CHECKSUM_LEN];
        let body_len = u64::from_le_bytes(b[32..40].try_into().unwrap());
        let what = format!(
            "{} x {} {:?} level {level}",
            t.n_wavelengths(),
            t.n_angles(),
            t.precision
        );
        assert_eq!(&compressed[..4], &ZSTD_FRAME_MAGIC, "{what}");
        assert_eq!(
            zstd::zstd_safe::get_frame_content_size(compressed).unwrap(),
            Some(body_len),
            "{what}"
        );
        assert_eq!(
            zstd::zstd_safe::find_frame_compressed_size(compressed).unwrap(),
            compressed.len(),
            "{what}"
        );
        // `Msg::parse` insists on exactly one value.
        let raw = raw_body(&b);
        assert_eq!(raw.len() as u64, body_len);
        assert!(matches!(Msg::parse(&raw), Msg::Map(_)), "{what}");
        assert_eq!(decode(&b).unwrap(), t.narrowed(), "{what}");
    }
}
