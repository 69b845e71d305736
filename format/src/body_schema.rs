//! The body's MessagePack schema (SPEC.md §6.3), checked on the bytes before any field is read.
//!
//! One pass over the bytes, building nothing: the body is one map and nothing after it; every
//! map is keyed by distinct strings; every string is valid UTF-8; there are no extension types
//! and at most [`MAX_BODY_DEPTH`] levels of arrays and maps; every field the format defines has
//! its type (a string, one of some strings, a number — integer or float —, a count, a `bin`, an
//! array, a map); every required field is there; `key` and the maps inside it hold no other
//! fields, while the body and `moments` may (later minor versions add fields there).
//!
//! What passes is then read with serde, which on its own would accept more (positional arrays
//! for maps, `bin` for strings, a one-entry map for a string enum, duplicate unknown fields).

/// The deepest nesting of arrays and maps a body may have; the body's own map is level 1.
pub const MAX_BODY_DEPTH: usize = 64;

/// What a value must be.
enum Shape {
    /// Any value (a field the format does not define), subject to the general rules only.
    Any,
    /// A string.
    Str,
    /// One of these strings.
    OneOf(&'static [&'static str]),
    /// An integer or a float 32/64 (read as f64).
    Number,
    /// A non-negative integer below 2³².
    Count,
    /// A `bin`.
    Bin,
    /// An array of values of one shape.
    ListOf(&'static Shape),
    /// A map with named fields.
    Fields(&'static Fields),
    /// A map tagged by its `kind` field.
    Kinds(&'static Kinds),
}

/// A map of named fields.
struct Fields {
    /// Each field, its shape, and whether it is required.
    fields: &'static [(&'static str, Shape, bool)],
    /// Whether other fields are allowed (and skipped).
    open: bool,
}

/// A map whose string field `kind` says which of its fields it has (all of them required, no
/// others allowed). A field's shape depends on its name only.
struct Kinds {
    fields: &'static [(&'static str, Shape)],
    kinds: &'static [(&'static str, &'static [&'static str])],
}

const REQUIRED: bool = true;

static BODY: Shape = Shape::Fields(&Fields {
    fields: &[
        ("format", Shape::OneOf(&["glory-lut"]), REQUIRED),
        ("key", Shape::Fields(&KEY), REQUIRED),
        ("id", Shape::Str, REQUIRED),
        ("precision", Shape::OneOf(&["f32", "f64"]), REQUIRED),
        ("n_wavelengths", Shape::Count, REQUIRED),
        ("n_angles", Shape::Count, REQUIRED),
        ("wavelengths_nm", Shape::Bin, REQUIRED),
        ("angles_deg", Shape::Bin, REQUIRED),
        ("cext_um2", Shape::Bin, REQUIRED),
        ("csca_um2", Shape::Bin, REQUIRED),
        ("cabs_um2", Shape::Bin, REQUIRED),
        ("ssa", Shape::Bin, REQUIRED),
        ("g", Shape::Bin, REQUIRED),
        ("cback_um2_sr", Shape::Bin, REQUIRED),
        ("p11", Shape::Bin, REQUIRED),
        ("dolp", Shape::Bin, REQUIRED),
        ("moments", Shape::Fields(&MOMENTS), REQUIRED),
        ("tolerance", Shape::Number, REQUIRED),
        ("error_estimate", Shape::Number, REQUIRED),
    ],
    open: true,
});

static MOMENTS: Fields = Fields {
    fields: &[
        ("mean_radius_um", Shape::Number, REQUIRED),
        ("reff_um", Shape::Number, REQUIRED),
        ("veff", Shape::Number, REQUIRED),
        ("mean_area_um2", Shape::Number, REQUIRED),
        ("volume_um3", Shape::Number, REQUIRED),
        ("water_mass_g", Shape::Number, !REQUIRED),
    ],
    open: true,
};

static KEY: Fields = Fields {
    fields: &[
        ("distribution", Shape::Kinds(&DISTRIBUTION), REQUIRED),
        ("wavelengths_nm", Shape::ListOf(&Shape::Number), REQUIRED),
        ("index", Shape::Kinds(&INDEX), REQUIRED),
        ("medium_index", Shape::Number, REQUIRED),
        ("angles_deg", Shape::ListOf(&Shape::Number), REQUIRED),
        ("tolerance", Shape::Number, REQUIRED),
        ("precision", Shape::OneOf(&["f32", "f64"]), REQUIRED),
        ("engine_version", Shape::Str, REQUIRED),
    ],
    open: false,
};

static DISTRIBUTION: Kinds = Kinds {
    fields: &[
        ("reff_um", Shape::Number),
        ("veff", Shape::Number),
        ("rc_um", Shape::Number),
        ("alpha", Shape::Number),
        ("gamma", Shape::Number),
        ("rmin_um", Shape::Number),
        ("rmax_um", Shape::Number),
        ("modes", Shape::ListOf(&MODE)),
        ("r_um", Shape::Number),
        ("components", Shape::ListOf(&COMPONENT)),
    ],
    kinds: &[
        ("gamma", &["reff_um", "veff", "rmin_um", "rmax_um"]),
        (
            "modified_gamma",
            &["rc_um", "alpha", "gamma", "rmin_um", "rmax_um"],
        ),
        ("log_normal", &["modes", "rmin_um", "rmax_um"]),
        ("mono", &["r_um"]),
        ("mixture", &["components"]),
    ],
};

static MODE: Shape = Shape::Fields(&Fields {
    fields: &[
        ("weight", Shape::Number, REQUIRED),
        ("rg_um", Shape::Number, REQUIRED),
        ("sigma_g", Shape::Number, REQUIRED),
    ],
    open: false,
});

static COMPONENT: Shape = Shape::Fields(&Fields {
    fields: &[
        ("weight", Shape::Number, REQUIRED),
        ("distribution", Shape::Kinds(&DISTRIBUTION), REQUIRED),
    ],
    open: false,
});

static INDEX: Kinds = Kinds {
    fields: &[
        ("re", Shape::Number),
        ("im", Shape::Number),
        ("temperature_c", Shape::Number),
    ],
    kinds: &[("constant", &["re", "im"]), ("water", &["temperature_c"])],
};

/// Checks the body at the start of `bytes` against the schema and returns the length of its map
/// in bytes; what follows the map is the caller's business. Never panics; allocates one list of
/// keys per open map.
pub(crate) fn check(bytes: &[u8]) -> Result<usize, String> {
    let mut r = Reader { bytes, at: 0 };
    r.value(&BODY, 1, "body")?;
    Ok(r.at)
}

/// The MessagePack type of a marker byte, as far as the schema cares.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Nil,
    Bool,
    UInt,
    Int,
    Float,
    Str,
    Bin,
    Array,
    Map,
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if self.bytes.len() - self.at < n {
            return Err(format!(
                "MessagePack value truncated at byte {} (needs {n} more)",
                self.at
            ));
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    /// A big-endian unsigned number of `n` bytes (1, 2, 4 or 8).
    fn uint(&mut self, n: usize) -> Result<u64, String> {
        Ok(self
            .take(n)?
            .iter()
            .fold(0u64, |acc, &x| (acc << 8) | x as u64))
    }

    /// Reads a marker and what follows it up to the contents of a string, `bin`, array or map;
    /// returns the kind, the length (of a string or `bin` in bytes, of an array or map in
    /// entries) or for an integer its value's sign and magnitude.
    fn head(&mut self, path: &str) -> Result<(Kind, u64, bool), String> {
        let at = self.at;
        let m = self.take(1)?[0];
        let (kind, n) = match m {
            0x00..=0x7f => (Kind::UInt, m as u64),
            0x80..=0x8f => (Kind::Map, (m & 0x0f) as u64),
            0x90..=0x9f => (Kind::Array, (m & 0x0f) as u64),
            0xa0..=0xbf => (Kind::Str, (m & 0x1f) as u64),
            0xc0 => (Kind::Nil, 0),
            0xc2 | 0xc3 => (Kind::Bool, 0),
            0xc4 => (Kind::Bin, self.uint(1)?),
            0xc5 => (Kind::Bin, self.uint(2)?),
            0xc6 => (Kind::Bin, self.uint(4)?),
            0xca => {
                self.take(4)?;
                (Kind::Float, 0)
            }
            0xcb => {
                self.take(8)?;
                (Kind::Float, 0)
            }
            0xcc => (Kind::UInt, self.uint(1)?),
            0xcd => (Kind::UInt, self.uint(2)?),
            0xce => (Kind::UInt, self.uint(4)?),
            0xcf => (Kind::UInt, self.uint(8)?),
            0xd0..=0xd3 => {
                let width = 1usize << (m - 0xd0);
                let v = self.uint(width)?;
                let bits = 8 * width as u32;
                let negative = v >> (bits - 1) == 1;
                return Ok((Kind::Int, v, negative));
            }
            0xe0..=0xff => return Ok((Kind::Int, m as u64, true)),
            0xd9 => (Kind::Str, self.uint(1)?),
            0xda => (Kind::Str, self.uint(2)?),
            0xdb => (Kind::Str, self.uint(4)?),
            0xdc => (Kind::Array, self.uint(2)?),
            0xdd => (Kind::Array, self.uint(4)?),
            0xde => (Kind::Map, self.uint(2)?),
            0xdf => (Kind::Map, self.uint(4)?),
            0xc7..=0xc9 | 0xd4..=0xd8 => {
                return Err(format!(
                    "{path}: extension types are not allowed in a body (byte {at})"
                ));
            }
            0xc1 => return Err(format!("{path}: marker 0xc1 is never used (byte {at})")),
        };
        Ok((kind, n, false))
    }

    fn string(&mut self, n: u64, path: &str) -> Result<&'a str, String> {
        let at = self.at;
        let s = self.take(usize::try_from(n).unwrap_or(usize::MAX))?;
        std::str::from_utf8(s)
            .map_err(|_| format!("{path}: string at byte {at} is not valid UTF-8"))
    }

    fn value(&mut self, shape: &Shape, depth: usize, path: &str) -> Result<(), String> {
        let at = self.at;
        let (kind, n, negative) = self.head(path)?;
        let len = usize::try_from(n).unwrap_or(usize::MAX);
        let wrong = |what: &str| {
            Err(format!(
                "{path}: expected {what}, found {kind:?} (byte {at})"
            ))
        };
        if matches!(kind, Kind::Array | Kind::Map) && depth > MAX_BODY_DEPTH {
            return Err(format!(
                "{path}: arrays and maps nested deeper than {MAX_BODY_DEPTH} levels (byte {at})"
            ));
        }
        match (shape, kind) {
            (Shape::Any, Kind::Str) => {
                self.string(n, path)?;
            }
            (Shape::Any, Kind::Bin) | (Shape::Bin, Kind::Bin) => {
                self.take(len)?;
            }
            (Shape::Any, Kind::Array) => {
                // Every element takes at least one byte: a false count ends at the end of the bytes.
                for _ in 0..n {
                    self.value(&Shape::Any, depth + 1, path)?;
                }
            }
            (Shape::Any, Kind::Map) => self.open_map(n, &[], true, depth, path)?,
            (Shape::Any, _) => {}
            (Shape::Str, Kind::Str) => {
                self.string(n, path)?;
            }
            (Shape::Str, _) => return wrong("a string"),
            (Shape::OneOf(names), Kind::Str) => {
                let s = self.string(n, path)?;
                if !names.contains(&s) {
                    return Err(format!("{path}: {s:?} is not one of {names:?}"));
                }
            }
            (Shape::OneOf(names), _) => return wrong(&format!("one of the strings {names:?}")),
            (Shape::Number, Kind::UInt | Kind::Int | Kind::Float) => {}
            (Shape::Number, _) => return wrong("a number"),
            (Shape::Count, Kind::UInt | Kind::Int) if !negative && n < 1 << 32 => {}
            (Shape::Count, _) => return wrong("an integer from 0 to 2^32 - 1"),
            (Shape::Bin, _) => return wrong("a bin"),
            (Shape::ListOf(item), Kind::Array) => {
                for i in 0..n {
                    let item_path;
                    let p = if matches!(item, Shape::Fields(_) | Shape::Kinds(_)) {
                        item_path = format!("{path}[{i}]");
                        &item_path
                    } else {
                        path
                    };
                    self.value(item, depth + 1, p)?;
                }
            }
            (Shape::ListOf(_), _) => return wrong("an array"),
            (Shape::Fields(f), Kind::Map) => self.open_map(n, f.fields, f.open, depth, path)?,
            (Shape::Kinds(k), Kind::Map) => self.kinds_map(n, k, depth, path)?,
            (Shape::Fields(_) | Shape::Kinds(_), _) => return wrong("a map"),
        }
        Ok(())
    }

    /// A map key: a string.
    fn key(&mut self, path: &str) -> Result<&'a str, String> {
        let at = self.at;
        match self.head(path)? {
            (Kind::Str, n, _) => self.string(n, path),
            (kind, ..) => Err(format!(
                "{path}: map key at byte {at} is {kind:?}, not a string"
            )),
        }
    }

    /// A map of named fields; unknown ones are refused unless `open`.
    fn open_map(
        &mut self,
        n: u64,
        fields: &[(&'static str, Shape, bool)],
        open: bool,
        depth: usize,
        path: &str,
    ) -> Result<(), String> {
        let mut seen = vec![false; fields.len()];
        let mut unknown: Vec<&str> = Vec::new();
        for _ in 0..n {
            let k = self.key(path)?;
            match fields.iter().position(|(name, ..)| *name == k) {
                Some(i) => {
                    if seen[i] {
                        return Err(format!("{path}: field {k:?} appears twice"));
                    }
                    seen[i] = true;
                    self.value(&fields[i].1, depth + 1, &format!("{path}.{k}"))?;
                }
                None if open => {
                    unknown.push(k);
                    self.value(&Shape::Any, depth + 1, path)?;
                }
                None => return Err(format!("{path}: unknown field {k:?}")),
            }
        }
        if let Some(i) = (0..fields.len()).find(|&i| fields[i].2 && !seen[i]) {
            return Err(format!("{path}: missing field {:?}", fields[i].0));
        }
        unknown.sort_unstable();
        if let Some(w) = unknown.windows(2).find(|w| w[0] == w[1]) {
            return Err(format!("{path}: field {:?} appears twice", w[0]));
        }
        Ok(())
    }

    /// A map tagged by `kind`: the kind's fields, all of them, and no others.
    fn kinds_map(&mut self, n: u64, k: &Kinds, depth: usize, path: &str) -> Result<(), String> {
        let mut seen = vec![false; k.fields.len()];
        let mut kind: Option<&str> = None;
        let names: Vec<&str> = k.kinds.iter().map(|(name, _)| *name).collect();
        for _ in 0..n {
            let key = self.key(path)?;
            if key == "kind" {
                if kind.is_some() {
                    return Err(format!("{path}: field \"kind\" appears twice"));
                }
                let at = self.at;
                let (t, len, _) = self.head(path)?;
                if t != Kind::Str {
                    return Err(format!(
                        "{path}.kind: expected a string, found {t:?} (byte {at})"
                    ));
                }
                let s = self.string(len, path)?;
                if !names.contains(&s) {
                    return Err(format!("{path}.kind: {s:?} is not one of {names:?}"));
                }
                kind = Some(s);
                continue;
            }
            match k.fields.iter().position(|(name, _)| *name == key) {
                Some(i) => {
                    if seen[i] {
                        return Err(format!("{path}: field {key:?} appears twice"));
                    }
                    seen[i] = true;
                    self.value(&k.fields[i].1, depth + 1, &format!("{path}.{key}"))?;
                }
                None => return Err(format!("{path}: unknown field {key:?}")),
            }
        }
        let Some(kind) = kind else {
            return Err(format!("{path}: missing field \"kind\""));
        };
        let allowed = k
            .kinds
            .iter()
            .find(|(name, _)| *name == kind)
            .map(|(_, f)| *f)
            .unwrap_or(&[]);
        for (i, (name, _)) in k.fields.iter().enumerate() {
            match (seen[i], allowed.contains(name)) {
                (true, false) => {
                    return Err(format!("{path}: kind {kind:?} has no field {name:?}"));
                }
                (false, true) => return Err(format!("{path}: missing field {name:?}")),
                _ => {}
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn any(bytes: &[u8]) -> Result<usize, String> {
        let mut r = Reader { bytes, at: 0 };
        r.value(&Shape::Any, 1, "x")?;
        Ok(r.at)
    }

    #[test]
    fn values_have_their_lengths() {
        assert_eq!(any(&[0x05, 0xff]), Ok(1));
        assert_eq!(any(&[0xcb, 0, 0, 0, 0, 0, 0, 0, 0]), Ok(9));
        assert_eq!(any(&[0x92, 0xa1, b'a', 0xc4, 1, 9]), Ok(6));
        assert_eq!(any(&[0x81, 0xa1, b'k', 0xc0, 0xc0]), Ok(4));
        assert_eq!(any(&[0xd1, 0xff, 0xfe]), Ok(3));
    }

    #[test]
    fn general_rules_hold_everywhere() {
        for bad in [
            &[0x82, 0xa1, b'k', 0x01, 0xa1, b'k', 0x02][..], // duplicate key
            &[0x81, 0x01, 0x01],                             // integer key
            &[0x81, 0xc4, 1, b'k', 0x01],                    // bin key
            &[0xa1, 0xff],                                   // invalid UTF-8
            &[0xd4, 0x01, 0x00],                             // fixext
            &[0xc7, 0x00, 0x01],                             // ext8
            &[0xc1],                                         // never used
            &[0x92, 0x01],                                   // truncated
            &[0xdd, 0xff, 0xff, 0xff, 0xff],                 // false count
        ] {
            assert!(any(bad).is_err(), "{bad:x?}");
        }
    }

    #[test]
    fn depth_is_limited() {
        let nest = |levels: usize| {
            let mut v = vec![0x91; levels - 1];
            v.push(0x90);
            v
        };
        assert!(any(&nest(MAX_BODY_DEPTH)).is_ok());
        assert!(any(&nest(MAX_BODY_DEPTH + 1)).is_err());
    }

    #[test]
    fn counts_and_numbers() {
        let count = |bytes: &[u8]| {
            let mut r = Reader { bytes, at: 0 };
            r.value(&Shape::Count, 1, "n")
        };
        assert!(count(&[0x05]).is_ok());
        assert!(count(&[0xd0, 0x05]).is_ok());
        assert!(count(&[0xce, 0xff, 0xff, 0xff, 0xff]).is_ok());
        assert!(count(&[0xcf, 0, 0, 0, 1, 0, 0, 0, 0]).is_err());
        assert!(count(&[0xff]).is_err());
        assert!(count(&[0xd0, 0xfb]).is_err());
        assert!(count(&[0xcb, 0x40, 0x14, 0, 0, 0, 0, 0, 0]).is_err());
        assert!(count(&[0xc3]).is_err());
    }
}
