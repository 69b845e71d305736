//! Encoding and decoding a [`Table`] to and from the `.glorylut` byte layout (SPEC.md §2–4):
//!
//! ```text
//! magic "GLORYLUT" | 40-byte little-endian header | zstd(MessagePack body) | SHA-256
//!                  '------------- covered by the SHA-256 ----------------'
//! ```
//!
//! Decoding trusts nothing: it checks length, magic, major version, the checksum, and the
//! declared sizes against [`DecodeLimits`] before it decompresses anything; it checks that the
//! compressed bytes are exactly one zstd frame whose header states the body length, decompresses
//! into a buffer that grows with the data actually produced (never with a declared size), checks
//! the body against its MessagePack schema (one map and nothing after it, SPEC.md §6.3), then
//! array lengths and values. It does not panic on any input.

use std::borrow::Cow;
use std::io::Read;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::body_schema::{self, MAX_BODY_DEPTH};
use crate::key::{Precision, TableId, TableKey};
use crate::table::{Moments, Table, ValidationError};

/// The eight bytes every file starts with.
pub const MAGIC: [u8; 8] = *b"GLORYLUT";
/// The format major version this crate writes and the newest it reads.
pub const FORMAT_MAJOR: u16 = 1;
/// The format minor version this crate writes.
pub const FORMAT_MINOR: u16 = 1;
/// Bytes from the start of the file to the body in format 1.0: magic plus header.
pub const HEADER_LEN: usize = 48;
/// Bytes of the trailing checksum.
pub const CHECKSUM_LEN: usize = 32;
/// The shortest possible file.
pub const MIN_FILE_LEN: usize = HEADER_LEN + CHECKSUM_LEN;
/// Header flag bit 0: data arrays are f32 (else f64).
pub const FLAG_F32: u32 = 1;
/// Largest zstd window a reader accepts, as log2 bytes (16 MiB); levels up to 19 stay below it.
pub const ZSTD_WINDOW_LOG_MAX: u32 = 24;
/// Default zstd level, chosen from the measurements in BENCHMARKS-format.md.
pub const DEFAULT_ZSTD_LEVEL: i32 = 3;
/// The first four bytes of a standard zstd frame (RFC 8878 §3.1.1: 0xFD2FB528, little-endian).
pub const ZSTD_FRAME_MAGIC: [u8; 4] = [0x28, 0xb5, 0x2f, 0xfd];

/// How to encode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncodeOptions {
    /// zstd compression level, 1 to 19.
    pub zstd_level: i32,
}

impl Default for EncodeOptions {
    fn default() -> Self {
        EncodeOptions {
            zstd_level: DEFAULT_ZSTD_LEVEL,
        }
    }
}

/// Bounds a decoder enforces before it allocates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DecodeLimits {
    /// Largest accepted uncompressed body, bytes.
    pub max_body_bytes: u64,
    /// Largest accepted n_wavelengths × n_angles.
    pub max_points: u64,
}

impl Default for DecodeLimits {
    /// 256 MiB of body and 2²⁴ (wavelength, angle) points: a 400 × 18001 f64 table fits.
    fn default() -> Self {
        DecodeLimits {
            max_body_bytes: 256 << 20,
            max_points: 1 << 24,
        }
    }
}

/// Why a table could not be encoded.
#[derive(Debug, thiserror::Error)]
pub enum EncodeError {
    #[error("invalid table: {0}")]
    Invalid(#[from] ValidationError),
    #[error("{field}[{index}] = {value} overflows f32")]
    F32Overflow {
        field: &'static str,
        index: usize,
        value: f64,
    },
    #[error("grid too large for the format: {0} points")]
    TooLarge(usize),
    #[error("zstd level {0} is outside 1..=19")]
    BadLevel(i32),
    #[error("MessagePack encoding failed: {0}")]
    Msgpack(#[from] rmp_serde::encode::Error),
    #[error("zstd compression failed: {0}")]
    Compress(#[from] std::io::Error),
}

/// Why bytes are not a valid table. Each check has its own variant.
#[derive(Debug, thiserror::Error)]
pub enum DecodeError {
    #[error("{len} bytes is shorter than the {min}-byte minimum of a glory LUT file")]
    TooShort { len: usize, min: usize },
    #[error("not a glory LUT file: the first 8 bytes are not \"GLORYLUT\"")]
    BadMagic,
    #[error(
        "format version {major}.{minor} is newer than this reader, which reads major version {supported} only: \
         the file was written by a newer version of glory; upgrade the reader"
    )]
    UnsupportedVersion {
        major: u16,
        minor: u16,
        supported: u16,
    },
    #[error("bad header: {0}")]
    BadHeader(&'static str),
    #[error("file truncated: the header declares {expected} bytes, the file has {actual}")]
    Truncated { expected: u64, actual: u64 },
    #[error("{extra} unexpected bytes after the checksum")]
    TrailingBytes { extra: u64 },
    #[error("checksum mismatch: the file is corrupt")]
    ChecksumMismatch,
    #[error("declared {what} {declared} exceeds the limit {limit}")]
    TooLarge {
        what: &'static str,
        declared: u64,
        limit: u64,
    },
    #[error("zstd decompression failed: {0}")]
    Decompress(std::io::Error),
    #[error("the body's zstd frame does not state its content size in its header")]
    NoContentSize,
    #[error("{extra} bytes follow the body's zstd frame: the body must be exactly one frame")]
    DataAfterFrame { extra: u64 },
    #[error("body is {actual} bytes (by its zstd frame), the header declares {declared}")]
    BodyLength { declared: u64, actual: u64 },
    #[error("body is not a valid MessagePack table: {0}")]
    Msgpack(#[from] rmp_serde::decode::Error),
    #[error("{extra} bytes follow the body's MessagePack map: the body must be exactly one map")]
    DataAfterMap { extra: u64 },
    #[error("body {field} = {body} disagrees with the header's {header}")]
    HeaderMismatch {
        field: &'static str,
        header: u64,
        body: u64,
    },
    #[error("array {field} has {actual} bytes, expected {expected}")]
    BlobLength {
        field: &'static str,
        expected: u64,
        actual: u64,
    },
    #[error("invalid table: {0}")]
    Invalid(#[from] ValidationError),
}

impl DecodeError {
    /// The failure's name as SPEC.md §4 writes it in brackets: the variant's name (`"TooShort"`,
    /// …, `"Invalid"`). Another reader's failures can be compared with these.
    pub fn name(&self) -> &'static str {
        match self {
            DecodeError::TooShort { .. } => "TooShort",
            DecodeError::BadMagic => "BadMagic",
            DecodeError::UnsupportedVersion { .. } => "UnsupportedVersion",
            DecodeError::BadHeader(_) => "BadHeader",
            DecodeError::Truncated { .. } => "Truncated",
            DecodeError::TrailingBytes { .. } => "TrailingBytes",
            DecodeError::ChecksumMismatch => "ChecksumMismatch",
            DecodeError::TooLarge { .. } => "TooLarge",
            DecodeError::Decompress(_) => "Decompress",
            DecodeError::NoContentSize => "NoContentSize",
            DecodeError::DataAfterFrame { .. } => "DataAfterFrame",
            DecodeError::BodyLength { .. } => "BodyLength",
            DecodeError::Msgpack(_) => "Msgpack",
            DecodeError::DataAfterMap { .. } => "DataAfterMap",
            DecodeError::HeaderMismatch { .. } => "HeaderMismatch",
            DecodeError::BlobLength { .. } => "BlobLength",
            DecodeError::Invalid(_) => "Invalid",
        }
    }
}

/// Encodes a table. The table is validated first; with f32 precision every data array is
/// rounded to nearest f32 (a value that overflows is an error, not an infinity).
pub fn encode(table: &Table, options: &EncodeOptions) -> Result<Vec<u8>, EncodeError> {
    table.validate()?;
    encode_unvalidated(table, options)
}

/// [`encode`] without [`Table::validate`], so that tests can write invalid files for the
/// decoder to reject. Not part of the supported API.
#[doc(hidden)]
pub fn encode_unvalidated(table: &Table, options: &EncodeOptions) -> Result<Vec<u8>, EncodeError> {
    if !(1..=19).contains(&options.zstd_level) {
        return Err(EncodeError::BadLevel(options.zstd_level));
    }
    let nw = table.n_wavelengths();
    let na = table.n_angles();
    let nw32 = u32::try_from(nw).map_err(|_| EncodeError::TooLarge(nw))?;
    let na32 = u32::try_from(na).map_err(|_| EncodeError::TooLarge(na))?;
    let p = table.precision;
    let blob = |field: &'static str, a: &[f64]| -> Result<Blob<'static>, EncodeError> {
        Ok(Blob(Cow::Owned(to_le(field, a, p)?)))
    };
    let body = BodyOut {
        format: "glory-lut",
        key: &table.key,
        id: table.id.as_str(),
        precision: p,
        n_wavelengths: nw32,
        n_angles: na32,
        wavelengths_nm: Blob(Cow::Owned(to_le(
            "wavelengths_nm",
            &table.wavelengths_nm,
            Precision::F64,
        )?)),
        angles_deg: Blob(Cow::Owned(to_le(
            "angles_deg",
            &table.angles_deg,
            Precision::F64,
        )?)),
        cext_um2: blob("cext_um2", &table.cext_um2)?,
        csca_um2: blob("csca_um2", &table.csca_um2)?,
        cabs_um2: blob("cabs_um2", &table.cabs_um2)?,
        ssa: blob("ssa", &table.ssa)?,
        g: blob("g", &table.g)?,
        cback_um2_sr: blob("cback_um2_sr", &table.cback_um2_sr)?,
        p11: blob("p11", &table.p11)?,
        dolp: blob("dolp", &table.dolp)?,
        moments: table.moments,
        tolerance: table.tolerance,
        error_estimate: table.error_estimate,
    };
    let raw = rmp_serde::to_vec_named(&body)?;
    let compressed = zstd::bulk::compress(&raw, options.zstd_level)?;

    let mut out = Vec::with_capacity(HEADER_LEN + compressed.len() + CHECKSUM_LEN);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_MAJOR.to_le_bytes());
    out.extend_from_slice(&FORMAT_MINOR.to_le_bytes());
    out.extend_from_slice(&(HEADER_LEN as u32).to_le_bytes());
    let flags = if p == Precision::F32 { FLAG_F32 } else { 0 };
    out.extend_from_slice(&flags.to_le_bytes());
    out.extend_from_slice(&nw32.to_le_bytes());
    out.extend_from_slice(&na32.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes()); // reserved
    out.extend_from_slice(&(raw.len() as u64).to_le_bytes());
    out.extend_from_slice(&(compressed.len() as u64).to_le_bytes());
    debug_assert_eq!(out.len(), HEADER_LEN);
    out.extend_from_slice(&compressed);
    let sum = Sha256::digest(&out[MAGIC.len()..]);
    out.extend_from_slice(&sum);
    Ok(out)
}

/// Decodes a table with the default [`DecodeLimits`].
pub fn decode(bytes: &[u8]) -> Result<Table, DecodeError> {
    decode_with_limits(bytes, &DecodeLimits::default())
}

/// The fixed header fields of a file, as read by [`read_header`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    pub major: u16,
    pub minor: u16,
    pub header_len: u32,
    pub flags: u32,
    pub n_wavelengths: u32,
    pub n_angles: u32,
    pub body_len: u64,
    pub compressed_len: u64,
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}
fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}
fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(a)
}

/// Checks length, magic, version, header length, total length and checksum, and returns the
/// header. Cheap: it reads the header and hashes the file, nothing else.
pub fn read_header(bytes: &[u8]) -> Result<Header, DecodeError> {
    if bytes.len() < MIN_FILE_LEN {
        return Err(DecodeError::TooShort {
            len: bytes.len(),
            min: MIN_FILE_LEN,
        });
    }
    if bytes[..8] != MAGIC {
        return Err(DecodeError::BadMagic);
    }
    let major = u16_at(bytes, 8);
    let minor = u16_at(bytes, 10);
    if major > FORMAT_MAJOR {
        return Err(DecodeError::UnsupportedVersion {
            major,
            minor,
            supported: FORMAT_MAJOR,
        });
    }
    if major == 0 {
        return Err(DecodeError::BadHeader("major version 0 does not exist"));
    }
    let h = Header {
        major,
        minor,
        header_len: u32_at(bytes, 12),
        flags: u32_at(bytes, 16),
        n_wavelengths: u32_at(bytes, 20),
        n_angles: u32_at(bytes, 24),
        body_len: u64_at(bytes, 32),
        compressed_len: u64_at(bytes, 40),
    };
    // Offsets 28..32 are reserved in 1.0 (written zero, ignored on reading).
    if (h.header_len as usize) < HEADER_LEN {
        return Err(DecodeError::BadHeader("header length below 48"));
    }
    let expected = (h.header_len as u64)
        .checked_add(h.compressed_len)
        .and_then(|x| x.checked_add(CHECKSUM_LEN as u64))
        .ok_or(DecodeError::BadHeader("declared lengths overflow"))?;
    let actual = bytes.len() as u64;
    if actual < expected {
        return Err(DecodeError::Truncated { expected, actual });
    }
    if actual > expected {
        return Err(DecodeError::TrailingBytes {
            extra: actual - expected,
        });
    }
    let split = bytes.len() - CHECKSUM_LEN;
    let sum = Sha256::digest(&bytes[MAGIC.len()..split]);
    if sum.as_slice() != &bytes[split..] {
        return Err(DecodeError::ChecksumMismatch);
    }
    Ok(h)
}

/// Decodes a table, refusing anything larger than `limits`.
pub fn decode_with_limits(bytes: &[u8], limits: &DecodeLimits) -> Result<Table, DecodeError> {
    let h = read_header(bytes)?;
    let points = h.n_wavelengths as u64 * h.n_angles as u64;
    if points > limits.max_points {
        return Err(DecodeError::TooLarge {
            what: "grid points",
            declared: points,
            limit: limits.max_points,
        });
    }
    if h.body_len > limits.max_body_bytes {
        return Err(DecodeError::TooLarge {
            what: "body length",
            declared: h.body_len,
            limit: limits.max_body_bytes,
        });
    }
    let start = h.header_len as usize;
    let compressed = &bytes[start..bytes.len() - CHECKSUM_LEN];
    let raw = decompress_bounded(compressed, h.body_len)?;

    let end = body_schema::check(&raw)
        .map_err(|m| DecodeError::Msgpack(rmp_serde::decode::Error::Syntax(m)))?;
    if end < raw.len() {
        return Err(DecodeError::DataAfterMap {
            extra: (raw.len() - end) as u64,
        });
    }
    let mut de = rmp_serde::Deserializer::from_read_ref(&raw);
    // The schema check has bounded the nesting; this limit only backs it up.
    de.set_max_depth(MAX_BODY_DEPTH + 8);
    let body = BodyIn::deserialize(&mut de)?;

    let precision = body.precision;
    let flag_prec = if h.flags & FLAG_F32 != 0 {
        Precision::F32
    } else {
        Precision::F64
    };
    if precision != flag_prec {
        let code = |p: Precision| p.size() as u64;
        return Err(DecodeError::HeaderMismatch {
            field: "precision (bytes)",
            header: code(flag_prec),
            body: code(precision),
        });
    }
    for (field, header, body) in [
        ("n_wavelengths", h.n_wavelengths, body.n_wavelengths),
        ("n_angles", h.n_angles, body.n_angles),
    ] {
        if header != body {
            return Err(DecodeError::HeaderMismatch {
                field,
                header: header as u64,
                body: body as u64,
            });
        }
    }
    let nw = h.n_wavelengths as usize;
    let np = points as usize;
    let na = h.n_angles as usize;
    let f64s = |field, b: &Blob, n| from_le(field, b, n, Precision::F64);
    let data = |field, b: &Blob, n| from_le(field, b, n, precision);
    let table = Table {
        key: body.key,
        id: body.id,
        wavelengths_nm: f64s("wavelengths_nm", &body.wavelengths_nm, nw)?,
        angles_deg: f64s("angles_deg", &body.angles_deg, na)?,
        cext_um2: data("cext_um2", &body.cext_um2, nw)?,
        csca_um2: data("csca_um2", &body.csca_um2, nw)?,
        cabs_um2: data("cabs_um2", &body.cabs_um2, nw)?,
        ssa: data("ssa", &body.ssa, nw)?,
        g: data("g", &body.g, nw)?,
        cback_um2_sr: data("cback_um2_sr", &body.cback_um2_sr, nw)?,
        p11: data("p11", &body.p11, np)?,
        dolp: data("dolp", &body.dolp, np)?,
        moments: body.moments,
        tolerance: body.tolerance,
        error_estimate: body.error_estimate,
        precision,
    };
    table.validate()?;
    Ok(table)
}

/// Checks that `compressed` is exactly one standard zstd frame whose header states `declared` as
/// its content size (SPEC.md §4 step 7), in this order: a frame header [`Decompress`], nothing
/// after the frame [`DataAfterFrame`], a content size [`NoContentSize`] equal to `declared`
/// [`BodyLength`]. Reads the frame and block headers only.
///
/// [`Decompress`]: DecodeError::Decompress
/// [`DataAfterFrame`]: DecodeError::DataAfterFrame
/// [`NoContentSize`]: DecodeError::NoContentSize
/// [`BodyLength`]: DecodeError::BodyLength
fn check_frame(compressed: &[u8], declared: u64) -> Result<(), DecodeError> {
    let bad = |what: &str| {
        DecodeError::Decompress(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            what.to_string(),
        ))
    };
    if !compressed.starts_with(&ZSTD_FRAME_MAGIC) {
        return Err(bad(
            "the body does not start with a zstd frame (28 b5 2f fd)",
        ));
    }
    let content_size = zstd::zstd_safe::get_frame_content_size(compressed)
        .map_err(|_| bad("bad zstd frame header"))?;
    let frame = zstd::zstd_safe::find_frame_compressed_size(compressed)
        .map_err(|code| bad(zstd::zstd_safe::get_error_name(code)))?;
    if frame < compressed.len() {
        return Err(DecodeError::DataAfterFrame {
            extra: (compressed.len() - frame) as u64,
        });
    }
    match content_size {
        None => Err(DecodeError::NoContentSize),
        Some(actual) if actual != declared => Err(DecodeError::BodyLength { declared, actual }),
        Some(_) => Ok(()),
    }
}

/// Decompresses the body: [`check_frame`], then at most `declared` bytes; the buffer grows with
/// the output, so a false declared length cannot make it allocate more than the data really
/// holds (plus one read).
fn decompress_bounded(compressed: &[u8], declared: u64) -> Result<Vec<u8>, DecodeError> {
    check_frame(compressed, declared)?;
    let mut decoder =
        zstd::stream::read::Decoder::with_buffer(compressed).map_err(DecodeError::Decompress)?;
    decoder
        .window_log_max(ZSTD_WINDOW_LOG_MAX)
        .map_err(DecodeError::Decompress)?;
    let mut raw = Vec::new();
    decoder
        .take(declared.saturating_add(1))
        .read_to_end(&mut raw)
        .map_err(DecodeError::Decompress)?;
    if raw.len() as u64 != declared {
        return Err(DecodeError::BodyLength {
            declared,
            actual: raw.len() as u64,
        });
    }
    Ok(raw)
}

fn to_le(field: &'static str, a: &[f64], p: Precision) -> Result<Vec<u8>, EncodeError> {
    let mut out = Vec::with_capacity(a.len() * p.size());
    match p {
        Precision::F64 => {
            for x in a {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        Precision::F32 => {
            for (index, &x) in a.iter().enumerate() {
                let y = x as f32;
                if x.is_finite() && !y.is_finite() {
                    return Err(EncodeError::F32Overflow {
                        field,
                        index,
                        value: x,
                    });
                }
                out.extend_from_slice(&y.to_le_bytes());
            }
        }
    }
    Ok(out)
}

fn from_le(field: &'static str, b: &Blob, n: usize, p: Precision) -> Result<Vec<f64>, DecodeError> {
    let expected = n as u64 * p.size() as u64;
    if b.0.len() as u64 != expected {
        return Err(DecodeError::BlobLength {
            field,
            expected,
            actual: b.0.len() as u64,
        });
    }
    Ok(match p {
        Precision::F64 => {
            b.0.chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8-byte chunk")))
                .collect()
        }
        Precision::F32 => {
            b.0.chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().expect("4-byte chunk")) as f64)
                .collect()
        }
    })
}

/// A MessagePack `bin` value: raw little-endian numbers.
struct Blob<'a>(Cow<'a, [u8]>);

impl Serialize for Blob<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(&self.0)
    }
}

impl<'de: 'a, 'a> Deserialize<'de> for Blob<'a> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<'a>(std::marker::PhantomData<&'a ()>);
        impl<'de: 'a, 'a> serde::de::Visitor<'de> for V<'a> {
            type Value = Blob<'a>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a MessagePack bin of little-endian numbers")
            }
            fn visit_borrowed_bytes<E>(self, v: &'de [u8]) -> Result<Self::Value, E> {
                Ok(Blob(Cow::Borrowed(v)))
            }
            fn visit_bytes<E>(self, v: &[u8]) -> Result<Self::Value, E> {
                Ok(Blob(Cow::Owned(v.to_vec())))
            }
            fn visit_byte_buf<E>(self, v: Vec<u8>) -> Result<Self::Value, E> {
                Ok(Blob(Cow::Owned(v)))
            }
        }
        d.deserialize_bytes(V(std::marker::PhantomData))
    }
}

/// The body as written (SPEC.md §6). Field names are the MessagePack map keys.
#[derive(Serialize)]
struct BodyOut<'a> {
    format: &'static str,
    key: &'a TableKey,
    id: &'a str,
    precision: Precision,
    n_wavelengths: u32,
    n_angles: u32,
    wavelengths_nm: Blob<'static>,
    angles_deg: Blob<'static>,
    cext_um2: Blob<'static>,
    csca_um2: Blob<'static>,
    cabs_um2: Blob<'static>,
    ssa: Blob<'static>,
    g: Blob<'static>,
    cback_um2_sr: Blob<'static>,
    p11: Blob<'static>,
    dolp: Blob<'static>,
    moments: Moments,
    tolerance: f64,
    error_estimate: f64,
}

/// The body as read (SPEC.md §6): every field is required except `moments.water_mass_g`; unknown
/// fields (added by later minor versions) are ignored here, inside `moments` too, but never inside
/// `key`.
#[derive(Deserialize)]
struct BodyIn<'a> {
    #[allow(dead_code)]
    format: FormatTag,
    key: TableKey,
    id: TableId,
    precision: Precision,
    n_wavelengths: u32,
    n_angles: u32,
    #[serde(borrow)]
    wavelengths_nm: Blob<'a>,
    #[serde(borrow)]
    angles_deg: Blob<'a>,
    #[serde(borrow)]
    cext_um2: Blob<'a>,
    #[serde(borrow)]
    csca_um2: Blob<'a>,
    #[serde(borrow)]
    cabs_um2: Blob<'a>,
    #[serde(borrow)]
    ssa: Blob<'a>,
    #[serde(borrow)]
    g: Blob<'a>,
    #[serde(borrow)]
    cback_um2_sr: Blob<'a>,
    #[serde(borrow)]
    p11: Blob<'a>,
    #[serde(borrow)]
    dolp: Blob<'a>,
    moments: Moments,
    tolerance: f64,
    error_estimate: f64,
}

/// The body's `format` field, which must be the string `"glory-lut"`.
#[derive(Deserialize)]
enum FormatTag {
    #[serde(rename = "glory-lut")]
    GloryLut,
}
