//! SPEC.md §2–4 up to the body: damaged containers, each refused by the step that the spec names.

use glory_format::{CHECKSUM_LEN, HEADER_LEN, Precision};

use crate::common::{
    Variant, assert_glory_classifies, body, raw_body, reseal, sample, variant, with_body, with_msg,
};

pub fn variants() -> Vec<Variant> {
    let (_, b) = sample(Precision::F64);
    let set = |at: usize, bytes: &[u8]| {
        let mut c = b.clone();
        c[at..at + bytes.len()].copy_from_slice(bytes);
        c
    };
    let mut v = vec![
        variant("ok", b.clone(), "ok"),
        variant("empty", Vec::new(), "TooShort"),
        variant("79 bytes", b[..79].to_vec(), "TooShort"),
        variant("bad magic", set(0, b"GLORYLUX"), "BadMagic"),
        variant(
            "major 2",
            reseal(set(8, &2u16.to_le_bytes())),
            "UnsupportedVersion",
        ),
        variant("major 0", reseal(set(8, &0u16.to_le_bytes())), "BadHeader"),
        variant("minor 7", reseal(set(10, &7u16.to_le_bytes())), "ok"),
        variant(
            "header_len 40",
            reseal(set(12, &40u32.to_le_bytes())),
            "BadHeader",
        ),
        variant(
            "lengths overflow",
            set(40, &u64::MAX.to_le_bytes()),
            "BadHeader",
        ),
        variant("one byte short", b[..b.len() - 1].to_vec(), "Truncated"),
        variant("one byte more", [&b[..], &[0]].concat(), "TrailingBytes"),
        variant(
            "reserved flag bits",
            reseal(set(16, &0xffff_fffeu32.to_le_bytes())),
            "ok",
        ),
        variant("reserved field", reseal(set(28, &[1, 2, 3, 4])), "ok"),
        variant(
            "flipped header bit",
            set(21, &[b[21] ^ 0x10]),
            "ChecksumMismatch",
        ),
        variant(
            "flipped body bit",
            set(HEADER_LEN + 10, &[b[HEADER_LEN + 10] ^ 1]),
            "ChecksumMismatch",
        ),
        variant(
            "flipped checksum bit",
            set(b.len() - 1, &[b[b.len() - 1] ^ 0x80]),
            "ChecksumMismatch",
        ),
        variant(
            "body_len 2^40",
            reseal(set(32, &(1u64 << 40).to_le_bytes())),
            "TooLarge",
        ),
        variant(
            "flags say f32",
            reseal(set(16, &1u32.to_le_bytes())),
            "HeaderMismatch",
        ),
        variant(
            "n_angles 6 in the header",
            reseal(set(24, &6u32.to_le_bytes())),
            "HeaderMismatch",
        ),
    ];
    // NW·NA over the 2²⁴ limit: NW = 2¹³, NA = 2¹².
    let mut big = set(20, &(1u32 << 13).to_le_bytes());
    big[24..28].copy_from_slice(&(1u32 << 12).to_le_bytes());
    v.push(variant("2^25 points", reseal(big), "TooLarge"));
    // A longer header (a later minor version's) is skipped.
    let mut longer = b[..HEADER_LEN].to_vec();
    longer[10..12].copy_from_slice(&2u16.to_le_bytes());
    longer[12..16].copy_from_slice(&56u32.to_le_bytes());
    longer.extend_from_slice(&[0xab; 8]);
    longer.extend_from_slice(&b[HEADER_LEN..]);
    v.push(variant("header_len 56", reseal(longer), "ok"));
    // A blob one element short.
    let mut m = body(&b);
    if let crate::common::Msg::Bin(x) = m.at("dolp") {
        x.truncate(x.len() - 8);
    }
    v.push(variant("dolp one short", with_msg(&b, &m), "BlobLength"));
    let mut m = body(&b);
    if let crate::common::Msg::Bin(x) = m.at("wavelengths_nm") {
        x.push(0);
    }
    v.push(variant(
        "wavelengths_nm one byte long",
        with_msg(&b, &m),
        "BlobLength",
    ));
    // The body as glory wrote it, recompressed at another level: still fine.
    let raw = raw_body(&b);
    let mut again = with_body(&b, &raw);
    again.truncate(again.len() - CHECKSUM_LEN);
    again.extend_from_slice(&[0; CHECKSUM_LEN]);
    v.push(variant("recompressed", reseal(again), "ok"));
    v
}

#[test]
fn glory_classifies_damaged_containers_as_the_spec_says() {
    assert_glory_classifies(&variants());
}
