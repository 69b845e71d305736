//! What the test modules share: files edited behind a recomputed checksum, a small MessagePack
//! tree to edit bodies with, and the corrupted variants that glory and the Python reader must
//! both classify as SPEC.md says.

use glory_format::{
    CHECKSUM_LEN, DecodeError, EncodeOptions, HEADER_LEN, Precision, Table, decode,
    encode_unvalidated, synthetic,
};
use sha2::{Digest, Sha256};

/// Recomputes the trailing checksum, so that an edit reaches the checks after it.
pub fn reseal(mut b: Vec<u8>) -> Vec<u8> {
    if b.len() >= 8 + CHECKSUM_LEN {
        let n = b.len() - CHECKSUM_LEN;
        let sum = Sha256::digest(&b[8..n]);
        b[n..].copy_from_slice(&sum);
    }
    b
}

/// `file`'s header (48 bytes) with `compressed` as its body, declaring `body_len`; resealed.
pub fn with_frame(file: &[u8], compressed: &[u8], body_len: u64) -> Vec<u8> {
    let mut out = file[..HEADER_LEN].to_vec();
    out[32..40].copy_from_slice(&body_len.to_le_bytes());
    out[40..48].copy_from_slice(&(compressed.len() as u64).to_le_bytes());
    out.extend_from_slice(compressed);
    out.extend_from_slice(&[0; CHECKSUM_LEN]);
    reseal(out)
}

/// Replaces the body with `raw` (compressed as glory does) and fixes lengths and checksum.
pub fn with_body(file: &[u8], raw: &[u8]) -> Vec<u8> {
    with_frame(
        file,
        &zstd::bulk::compress(raw, 3).unwrap(),
        raw.len() as u64,
    )
}

/// The decompressed body of a file glory wrote.
pub fn raw_body(file: &[u8]) -> Vec<u8> {
    zstd::bulk::decompress(&file[HEADER_LEN..file.len() - CHECKSUM_LEN], 1 << 26).unwrap()
}

/// The body of a file glory wrote, as a tree.
pub fn body(file: &[u8]) -> Msg {
    Msg::parse(&raw_body(file))
}

/// `file` with its body replaced by `m`.
pub fn with_msg(file: &[u8], m: &Msg) -> Vec<u8> {
    with_body(file, &m.to_bytes())
}

pub fn opts() -> EncodeOptions {
    EncodeOptions::default()
}

/// A small synthetic table and its file.
pub fn sample(p: Precision) -> (Table, Vec<u8>) {
    let t = synthetic::table(3, 5, p);
    let b = encode_unvalidated(&t, &opts()).unwrap();
    (t, b)
}

/// The file of `t` after `edit`, with the id recomputed from the edited key.
pub fn edited(t: &Table, edit: impl FnOnce(&mut Table)) -> Vec<u8> {
    let mut t = t.clone();
    edit(&mut t);
    t.id = t.key.id();
    encode_unvalidated(&t, &opts()).unwrap()
}

/// How a decode ended, as SPEC.md names it: `ok`, a §4 name such as `Msgpack`, or for a table
/// that fails §8 `Invalid/` and the check's name.
pub fn class_of(r: &Result<Table, DecodeError>) -> String {
    match r {
        Ok(_) => "ok".into(),
        Err(DecodeError::Invalid(v)) => format!("Invalid/{}", v.name()),
        Err(e) => e.name().into(),
    }
}

/// A file and how SPEC.md says a reader must classify it.
pub struct Variant {
    pub name: String,
    pub bytes: Vec<u8>,
    pub class: &'static str,
}

pub fn variant(name: impl Into<String>, bytes: Vec<u8>, class: &'static str) -> Variant {
    Variant {
        name: name.into(),
        bytes,
        class,
    }
}

/// Asserts that glory classifies every variant as expected.
pub fn assert_glory_classifies(variants: &[Variant]) {
    let mut wrong = Vec::new();
    for v in variants {
        let r = decode(&v.bytes);
        let got = class_of(&r);
        if got != v.class {
            wrong.push(format!(
                "{}: expected {}, glory says {got} ({:?})",
                v.name,
                v.class,
                r.err().map(|e| e.to_string())
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// A MessagePack value, enough to take glory's bodies apart and write them back byte for byte.
#[derive(Debug, Clone, PartialEq)]
pub enum Msg {
    Nil,
    Bool(bool),
    UInt(u64),
    Int(i64),
    F32(f32),
    F64(f64),
    Str(String),
    Bin(Vec<u8>),
    Arr(Vec<Msg>),
    Map(Vec<(Msg, Msg)>),
    /// Bytes written as they are, for what the other variants do not spell.
    Raw(Vec<u8>),
}

impl Msg {
    pub fn str(s: &str) -> Msg {
        Msg::Str(s.into())
    }

    /// Parses one well-formed value (glory's own bodies); panics on anything else.
    pub fn parse(b: &[u8]) -> Msg {
        let mut at = 0;
        let v = Msg::parse_at(b, &mut at);
        assert_eq!(at, b.len(), "bytes after the value");
        v
    }

    fn parse_at(b: &[u8], at: &mut usize) -> Msg {
        let mut take = |n: usize| {
            let s = &b[*at..*at + n];
            *at += n;
            s
        };
        let be = |s: &[u8]| s.iter().fold(0u64, |a, &x| (a << 8) | x as u64);
        let m = take(1)[0];
        let (kind, n) = match m {
            0x00..=0x7f => return Msg::UInt(m as u64),
            0xe0..=0xff => return Msg::Int(m as i8 as i64),
            0x80..=0x8f => ('m', (m & 0x0f) as u64),
            0x90..=0x9f => ('a', (m & 0x0f) as u64),
            0xa0..=0xbf => ('s', (m & 0x1f) as u64),
            0xc0 => return Msg::Nil,
            0xc2 => return Msg::Bool(false),
            0xc3 => return Msg::Bool(true),
            0xc4 => ('b', be(take(1))),
            0xc5 => ('b', be(take(2))),
            0xc6 => ('b', be(take(4))),
            0xca => return Msg::F32(f32::from_be_bytes(take(4).try_into().unwrap())),
            0xcb => return Msg::F64(f64::from_be_bytes(take(8).try_into().unwrap())),
            0xcc => return Msg::UInt(be(take(1))),
            0xcd => return Msg::UInt(be(take(2))),
            0xce => return Msg::UInt(be(take(4))),
            0xcf => return Msg::UInt(be(take(8))),
            0xd0 => return Msg::Int(take(1)[0] as i8 as i64),
            0xd1 => return Msg::Int(i16::from_be_bytes(take(2).try_into().unwrap()) as i64),
            0xd2 => return Msg::Int(i32::from_be_bytes(take(4).try_into().unwrap()) as i64),
            0xd3 => return Msg::Int(i64::from_be_bytes(take(8).try_into().unwrap())),
            0xd9 => ('s', be(take(1))),
            0xda => ('s', be(take(2))),
            0xdb => ('s', be(take(4))),
            0xdc => ('a', be(take(2))),
            0xdd => ('a', be(take(4))),
            0xde => ('m', be(take(2))),
            0xdf => ('m', be(take(4))),
            _ => panic!("marker {m:#04x} is not used in glory's bodies"),
        };
        let n = n as usize;
        match kind {
            's' => Msg::Str(String::from_utf8(take(n).to_vec()).unwrap()),
            'b' => Msg::Bin(take(n).to_vec()),
            'a' => Msg::Arr((0..n).map(|_| Msg::parse_at(b, at)).collect()),
            _ => Msg::Map(
                (0..n)
                    .map(|_| (Msg::parse_at(b, at), Msg::parse_at(b, at)))
                    .collect(),
            ),
        }
    }

    /// The value in its shortest spelling (as rmp-serde writes it).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        self.write(&mut out);
        out
    }

    fn write(&self, out: &mut Vec<u8>) {
        fn len(out: &mut Vec<u8>, n: usize, fix: Option<(u8, usize)>, markers: [u8; 3]) {
            match fix {
                Some((base, max)) if n < max => out.push(base | n as u8),
                _ if n < 256 && markers[0] != 0 => out.extend([markers[0], n as u8]),
                _ if n < 65536 => {
                    out.push(markers[1]);
                    out.extend((n as u16).to_be_bytes());
                }
                _ => {
                    out.push(markers[2]);
                    out.extend((n as u32).to_be_bytes());
                }
            }
        }
        match self {
            Msg::Nil => out.push(0xc0),
            Msg::Bool(b) => out.push(if *b { 0xc3 } else { 0xc2 }),
            Msg::UInt(v) => match *v {
                0..=0x7f => out.push(*v as u8),
                0x80..=0xff => out.extend([0xcc, *v as u8]),
                0x100..=0xffff => {
                    out.push(0xcd);
                    out.extend((*v as u16).to_be_bytes());
                }
                0x1_0000..=0xffff_ffff => {
                    out.push(0xce);
                    out.extend((*v as u32).to_be_bytes());
                }
                _ => {
                    out.push(0xcf);
                    out.extend(v.to_be_bytes());
                }
            },
            Msg::Int(v) => match *v {
                0.. => Msg::UInt(*v as u64).write(out),
                -32..=-1 => out.push(*v as i8 as u8),
                -128..=-33 => out.extend([0xd0, *v as i8 as u8]),
                -32768..=-129 => {
                    out.push(0xd1);
                    out.extend((*v as i16).to_be_bytes());
                }
                -2147483648..=-32769 => {
                    out.push(0xd2);
                    out.extend((*v as i32).to_be_bytes());
                }
                _ => {
                    out.push(0xd3);
                    out.extend(v.to_be_bytes());
                }
            },
            Msg::F32(x) => {
                out.push(0xca);
                out.extend(x.to_be_bytes());
            }
            Msg::F64(x) => {
                out.push(0xcb);
                out.extend(x.to_be_bytes());
            }
            Msg::Str(s) => {
                len(out, s.len(), Some((0xa0, 32)), [0xd9, 0xda, 0xdb]);
                out.extend(s.as_bytes());
            }
            Msg::Bin(b) => {
                len(out, b.len(), None, [0xc4, 0xc5, 0xc6]);
                out.extend(b);
            }
            Msg::Arr(v) => {
                len(out, v.len(), Some((0x90, 16)), [0, 0xdc, 0xdd]);
                v.iter().for_each(|x| x.write(out));
            }
            Msg::Map(v) => {
                len(out, v.len(), Some((0x80, 16)), [0, 0xde, 0xdf]);
                for (k, x) in v {
                    k.write(out);
                    x.write(out);
                }
            }
            Msg::Raw(b) => out.extend(b),
        }
    }

    fn entries(&mut self) -> &mut Vec<(Msg, Msg)> {
        match self {
            Msg::Map(v) => v,
            other => panic!("not a map: {other:?}"),
        }
    }

    /// The value under `key` in a map; panics if there is none.
    pub fn at(&mut self, key: &str) -> &mut Msg {
        let k = Msg::str(key);
        self.entries()
            .iter_mut()
            .find(|(kk, _)| *kk == k)
            .map(|(_, v)| v)
            .unwrap_or_else(|| panic!("no key {key}"))
    }

    /// The value at a path of map keys, such as `["key", "index", "re"]`.
    pub fn path(&mut self, keys: &[&str]) -> &mut Msg {
        keys.iter().fold(self, |m, k| m.at(k))
    }

    /// Appends an entry (a key already there stays: that makes a duplicate).
    pub fn push(&mut self, key: Msg, value: Msg) {
        self.entries().push((key, value));
    }

    /// Removes the entry under `key`.
    pub fn remove(&mut self, key: &str) {
        let k = Msg::str(key);
        let v = self.entries();
        let n = v.len();
        v.retain(|(kk, _)| *kk != k);
        assert_eq!(v.len() + 1, n, "no key {key}");
    }

    /// The first element of an array.
    pub fn first(&mut self) -> &mut Msg {
        match self {
            Msg::Arr(v) => &mut v[0],
            other => panic!("not an array: {other:?}"),
        }
    }
}

#[test]
fn the_tree_writes_glory_bodies_back_byte_for_byte() {
    for p in [Precision::F32, Precision::F64] {
        let (_, b) = sample(p);
        let raw = raw_body(&b);
        assert_eq!(Msg::parse(&raw).to_bytes(), raw);
    }
    let t = crate::golden::golden_table(Precision::F64);
    let raw = raw_body(&glory_format::encode(&t, &opts()).unwrap());
    assert_eq!(Msg::parse(&raw).to_bytes(), raw);
}
