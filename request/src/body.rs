//! A table request as a JSON body (`POST /v1/luts`): read with every key at most once, then each
//! field checked on its own, so that an error names the field that is wrong rather than the whole
//! body.

use std::cell::RefCell;
use std::fmt;
use std::sync::LazyLock;

use glory_format::{DistributionSpec, IndexModel, TableKey};
use serde::de::{self, DeserializeOwned, DeserializeSeed, Deserializer, MapAccess, SeqAccess};
use serde_json::{Map, Value};

use crate::distribution::DIST_ALLOWED;
use crate::field_error::FieldError;
use crate::number::{short, short_numbers};
use crate::table::{StrOr, TableSpec};

/// The fields a table request body may have (openapi.yaml's `LutRequest`); others are refused.
pub const BODY_FIELDS: [&str; 8] = [
    "distribution",
    "wavelengths_nm",
    "angles_deg",
    "index",
    "temperature_c",
    "medium_index",
    "tolerance",
    "precision",
];

/// What a body's `distribution` may be: a string as the CLI writes it (no `@FILE.json`: the
/// service reads no files), or the key's own structured form (format/SPEC.md §7.1).
static BODY_DIST_ALLOWED: LazyLock<String> = LazyLock::new(|| {
    format!(
        "a string: {DIST_ALLOWED}; or an object: \
         {{\"kind\": \"gamma\", \"reff_um\", \"veff\", \"rmin_um\", \"rmax_um\"}} | \
         {{\"kind\": \"modified_gamma\", \"rc_um\", \"alpha\", \"gamma\", \"rmin_um\", \"rmax_um\"}} | \
         {{\"kind\": \"log_normal\", \"modes\": [{{\"weight\", \"rg_um\", \"sigma_g\"}}], \"rmin_um\", \"rmax_um\"}} | \
         {{\"kind\": \"mono\", \"r_um\"}} | \
         {{\"kind\": \"mixture\", \"components\": [{{\"weight\", \"distribution\"}}]}}"
    )
});

const GRID_ALLOWED: &str = "START:STOP:COUNT, A,B,C, or a list of numbers";
const INDEX_ALLOWED: &str = "\"water\", \"RE+IMi\", {\"kind\": \"constant\", \"re\": …, \"im\": …} or {\"kind\": \"water\", \"temperature_c\": …}";

/// Why a body is not a table request.
#[derive(Debug, Clone, PartialEq)]
pub enum BodyError {
    /// Not JSON (serde_json's message, with its line and column).
    NotJson(String),
    /// JSON, but a field is missing, unknown, given twice or wrong.
    Field(FieldError),
}

impl fmt::Display for BodyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BodyError::NotJson(m) => write!(f, "not JSON: {m}"),
            BodyError::Field(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for BodyError {}

/// Reads `bytes` as one JSON value, refusing an object that gives a key twice, at any depth:
/// serde_json's `Value` would keep the last one silently, and a request must mean one thing.
pub fn parse_json(bytes: &[u8]) -> Result<Value, BodyError> {
    let duplicate = RefCell::new(None);
    let seed = Unique {
        at: &Pointer::Root,
        duplicate: &duplicate,
    };
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let parsed = seed.deserialize(&mut de).and_then(|v| de.end().map(|()| v));
    match (parsed, duplicate.into_inner()) {
        (Ok(v), _) => Ok(v),
        (Err(_), Some((pointer, key))) => Err(BodyError::Field(
            FieldError::new(pointer, format!("{key:?} is given more than once"))
                .allowed("each key at most once in an object"),
        )),
        (Err(e), None) => Err(BodyError::NotJson(short_numbers(&e.to_string()))),
    }
}

/// Where a value sits in the body, built only when a message needs it.
enum Pointer<'a> {
    Root,
    Key(&'a Pointer<'a>, &'a str),
    Index(&'a Pointer<'a>, usize),
}

impl fmt::Display for Pointer<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Pointer::Root => Ok(()),
            // RFC 6901: `~` is written `~0` and `/` is written `~1`.
            Pointer::Key(up, k) => write!(f, "{up}/{}", k.replace('~', "~0").replace('/', "~1")),
            Pointer::Index(up, i) => write!(f, "{up}/{i}"),
        }
    }
}

/// A JSON value whose objects give each key once; records the first repeated key found.
struct Unique<'a> {
    at: &'a Pointer<'a>,
    duplicate: &'a RefCell<Option<(String, String)>>,
}

impl<'de> DeserializeSeed<'de> for Unique<'_> {
    type Value = Value;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> de::Visitor<'de> for Unique<'_> {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        // JSON has no NaN or infinity, so every number it reads is finite.
        Ok(Value::from(v))
    }

    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_owned()))
    }

    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut out = Vec::new();
        loop {
            let at = Pointer::Index(self.at, out.len());
            let seed = Unique {
                at: &at,
                duplicate: self.duplicate,
            };
            match seq.next_element_seed(seed)? {
                Some(v) => out.push(v),
                None => return Ok(Value::Array(out)),
            }
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            let at = Pointer::Key(self.at, &key);
            if out.contains_key(&key) {
                *self.duplicate.borrow_mut() = Some((at.to_string(), key.clone()));
                return Err(de::Error::custom(format!(
                    "{key:?} is given more than once"
                )));
            }
            let value = map.next_value_seed(Unique {
                at: &at,
                duplicate: self.duplicate,
            })?;
            out.insert(key, value);
        }
        Ok(Value::Object(out))
    }
}

/// What a JSON value is, for a message: `a string`, `the number 1e308`, `an object`, ….
fn what(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => match n.as_f64() {
            Some(x) => format!("the number {}", short(x)),
            None => format!("the number {n}"),
        },
        Value::String(s) => format!("the string {s:?}"),
        Value::Array(_) => "a list".into(),
        Value::Object(_) => "an object".into(),
    }
}

fn bad(name: &str, message: impl Into<String>, allowed: &str) -> FieldError {
    FieldError::new(format!("/{name}"), message).allowed(allowed)
}

/// A scalar field: absent or `null` is `None`.
fn scalar<T: DeserializeOwned>(
    obj: &Map<String, Value>,
    name: &str,
    expected: &str,
) -> Result<Option<T>, FieldError> {
    match obj.get(name) {
        None | Some(Value::Null) => Ok(None),
        Some(v) => serde_json::from_value(v.clone()).map(Some).map_err(|_| {
            bad(
                name,
                format!("must be {expected}, got {}", what(v)),
                expected,
            )
        }),
    }
}

/// A grid: a string, or a list of numbers (each element named when it is not one).
fn grid(obj: &Map<String, Value>, name: &str) -> Result<Option<StrOr<Vec<f64>>>, FieldError> {
    match obj.get(name) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::String(s)) => Ok(Some(StrOr::Str(s.clone()))),
        Some(Value::Array(items)) => items
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.as_f64().ok_or_else(|| {
                    FieldError::new(
                        format!("/{name}/{i}"),
                        format!("must be a number, got {}", what(v)),
                    )
                    .allowed(GRID_ALLOWED)
                })
            })
            .collect::<Result<Vec<f64>, _>>()
            .map(|list| Some(StrOr::Value(list))),
        Some(v) => Err(bad(
            name,
            format!("must be a string or a list of numbers, got {}", what(v)),
            GRID_ALLOWED,
        )),
    }
}

/// A string or a structured object: the object is read as `T` directly, so that serde's own
/// message (a missing field, an unknown `kind`) says what is wrong with it.
fn text_or_object<T: DeserializeOwned>(
    obj: &Map<String, Value>,
    name: &str,
    allowed: &str,
) -> Result<Option<StrOr<T>>, FieldError> {
    match obj.get(name) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::String(s)) => Ok(Some(StrOr::Str(s.clone()))),
        Some(v @ Value::Object(_)) => serde_json::from_value(v.clone())
            .map(|t| Some(StrOr::Value(t)))
            .map_err(|e| bad(name, short_numbers(&e.to_string()), allowed)),
        Some(v) => Err(bad(
            name,
            format!("must be a string or an object, got {}", what(v)),
            allowed,
        )),
    }
}

impl TableSpec {
    /// A JSON body as a request, naming the field of any error. `distribution`, `wavelengths_nm`
    /// and `angles_deg` are required; `index` defaults to `water`. Read the body with
    /// [`parse_json`] first, so that a key given twice is refused.
    pub fn from_body(body: &Value) -> Result<TableSpec, FieldError> {
        let obj = body
            .as_object()
            .ok_or_else(|| FieldError::new("", "the body must be a JSON object"))?;
        if let Some(k) = obj.keys().find(|k| !BODY_FIELDS.contains(&k.as_str())) {
            return Err(
                FieldError::new(format!("/{k}"), "unknown field").allowed(BODY_FIELDS.join(", "))
            );
        }
        let required = |name: &str, allowed: &str| bad(name, "missing", allowed);
        // A structured index names the member that is not a number.
        if let Some(Value::Object(m)) = obj.get("index")
            && let Some((k, v)) = m.iter().find(|(k, v)| {
                ["re", "im", "temperature_c"].contains(&k.as_str()) && !v.is_number()
            })
        {
            return Err(FieldError::new(
                format!("/index/{k}"),
                format!("must be a number, got {}", what(v)),
            )
            .allowed(INDEX_ALLOWED));
        }
        Ok(TableSpec {
            distribution: text_or_object::<DistributionSpec>(
                obj,
                "distribution",
                &BODY_DIST_ALLOWED,
            )?
            .ok_or_else(|| required("distribution", &BODY_DIST_ALLOWED))?,
            wavelengths_nm: grid(obj, "wavelengths_nm")?
                .ok_or_else(|| required("wavelengths_nm", GRID_ALLOWED))?,
            angles_deg: grid(obj, "angles_deg")?
                .ok_or_else(|| required("angles_deg", GRID_ALLOWED))?,
            index: text_or_object::<IndexModel>(obj, "index", INDEX_ALLOWED)?
                .unwrap_or(StrOr::Str("water".into())),
            temperature_c: scalar(obj, "temperature_c", "a number, °C")?,
            medium_index: scalar(obj, "medium_index", "a number")?,
            tolerance: scalar(obj, "tolerance", "a number")?,
            precision: scalar(obj, "precision", "\"f32\" or \"f64\"")?,
        })
    }
}

/// The body of `POST /v1/luts` for an expanded key: its canonical fields (everything but the
/// engine version, which the server adds), so that the server keys it to the same id and no
/// local-only shorthand (`@FILE.json`) leaves the machine that expanded it.
pub fn key_body(key: &TableKey) -> Value {
    serde_json::json!({
        "distribution": key.distribution,
        "wavelengths_nm": key.wavelengths_nm,
        "angles_deg": key.angles_deg,
        "index": key.index,
        "medium_index": key.medium_index,
        "tolerance": key.tolerance,
        "precision": key.precision,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn field_error(body: &str) -> FieldError {
        match parse_json(body.as_bytes()).map(|v| TableSpec::from_body(&v)) {
            Err(BodyError::Field(e)) | Ok(Err(e)) => e,
            other => panic!("{body}: {other:?}"),
        }
    }

    const BASE: &str = r#""wavelengths_nm": "550", "angles_deg": "180""#;

    #[test]
    fn a_key_given_twice_is_refused_and_named() {
        for (body, pointer) in [
            (
                r#"{"tolerance": 0.1, "tolerance": 0.01}"#.to_string(),
                "/tolerance",
            ),
            (
                format!(r#"{{"distribution": {{"kind": "mono", "r_um": 1, "r_um": 2}}, {BASE}}}"#),
                "/distribution/r_um",
            ),
            (
                r#"{"a": [{"x": 1}, {"y/z~": 1, "y/z~": 2}]}"#.to_string(),
                "/a/1/y~1z~0",
            ),
        ] {
            let e = field_error(&body);
            assert_eq!(e.pointer, pointer, "{body}: {e}");
            assert!(e.message.contains("more than once"), "{e}");
            assert!(e.allowed.is_some());
        }
        // The same key in different objects is fine, and so is every JSON value.
        let v =
            parse_json(br#"{"a": {"k": 1}, "b": {"k": [1, -2, 2.5, "s", true, null]}}"#).unwrap();
        assert_eq!(
            v,
            json!({"a": {"k": 1}, "b": {"k": [1, -2, 2.5, "s", true, null]}})
        );
        assert_eq!(
            parse_json(b"1e308").unwrap().as_f64(),
            Some(1e308),
            "numbers read as serde_json reads them"
        );
        for bad in [&b"{not json"[..], b"{} {}", b"", b"[1,]"] {
            assert!(matches!(parse_json(bad), Err(BodyError::NotJson(_))));
        }
    }

    #[test]
    fn a_structured_distribution_says_what_is_wrong_with_it() {
        let e = field_error(&format!(
            r#"{{"distribution": {{"kind": "gamma", "reff_um": 10, "veff": 0.02}}, {BASE}}}"#
        ));
        assert_eq!(e.pointer, "/distribution");
        assert!(e.message.contains("rmin_um"), "{e}");
        assert!(!e.message.contains("untagged"), "{e}");
        let e = field_error(&format!(
            r#"{{"distribution": {{"kind": "gama", "reff_um": 10}}, {BASE}}}"#
        ));
        assert_eq!(e.pointer, "/distribution");
        assert!(
            e.message.contains("gama") && e.message.contains("gamma"),
            "{e}"
        );
        let e = field_error(&format!(r#"{{"distribution": 7, {BASE}}}"#));
        assert_eq!(e.pointer, "/distribution");
        assert!(e.message.contains("the number 7"), "{e}");
        let allowed = e.allowed.unwrap();
        assert!(
            allowed.contains("mixture") && !allowed.contains('@'),
            "{allowed}"
        );

        let ok = parse_json(
            format!(
                r#"{{"distribution": {{"kind": "gamma", "reff_um": 10, "veff": 0.02, "rmin_um": 1, "rmax_um": 30}}, {BASE}}}"#
            )
            .as_bytes(),
        )
        .unwrap();
        let spec = TableSpec::from_body(&ok).unwrap();
        assert!(matches!(
            spec.distribution,
            StrOr::Value(DistributionSpec::Gamma { rmax_um: 30.0, .. })
        ));
    }

    #[test]
    fn grids_and_scalars_name_what_they_got() {
        let e = field_error(
            r#"{"distribution": "mono:r_um=1", "wavelengths_nm": [500, "x"], "angles_deg": "180"}"#,
        );
        assert_eq!(e.pointer, "/wavelengths_nm/1");
        let e = field_error(
            r#"{"distribution": "mono:r_um=1", "wavelengths_nm": {}, "angles_deg": "180"}"#,
        );
        assert_eq!(e.pointer, "/wavelengths_nm");
        let e = field_error(&format!(
            r#"{{"distribution": "mono:r_um=1", "precision": 1e308, {BASE}}}"#
        ));
        assert_eq!(e.pointer, "/precision");
        assert!(e.message.contains("the number 1e308"), "{e}");
        assert!(e.message.len() < 80, "{e}");
    }
}
