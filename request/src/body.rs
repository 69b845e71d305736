//! A table request as a JSON body (`POST /v1/luts`): each field checked on its own, so that an
//! error names the field that is wrong rather than the whole body.

use serde::de::DeserializeOwned;

use crate::field_error::FieldError;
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

fn field<T: DeserializeOwned>(
    obj: &serde_json::Map<String, serde_json::Value>,
    name: &str,
    expected: &str,
) -> Result<Option<T>, FieldError> {
    match obj.get(name) {
        None | Some(serde_json::Value::Null) => Ok(None),
        Some(v) => serde_json::from_value(v.clone())
            .map(Some)
            .map_err(|e| FieldError::new(format!("/{name}"), e.to_string()).allowed(expected)),
    }
}

impl TableSpec {
    /// A JSON body as a request, naming the field of any error. `distribution`, `wavelengths_nm`
    /// and `angles_deg` are required; `index` defaults to `water`.
    pub fn from_body(body: &serde_json::Value) -> Result<TableSpec, FieldError> {
        let obj = body
            .as_object()
            .ok_or_else(|| FieldError::new("", "the body must be a JSON object"))?;
        if let Some(k) = obj.keys().find(|k| !BODY_FIELDS.contains(&k.as_str())) {
            return Err(
                FieldError::new(format!("/{k}"), "unknown field").allowed(BODY_FIELDS.join(", "))
            );
        }
        let grid = "START:STOP:COUNT, A,B,C, or a list of numbers";
        let distribution = "a distribution string or object";
        let index = "\"water\", \"RE+IMi\" or {\"kind\": \"constant\", \"re\": …, \"im\": …}";
        let required = |name: &str, allowed: &str| {
            FieldError::new(format!("/{name}"), "missing").allowed(allowed)
        };
        // A structured index names the member that is not a number.
        if let Some(serde_json::Value::Object(m)) = obj.get("index")
            && let Some((k, _)) = m.iter().find(|(k, v)| {
                ["re", "im", "temperature_c"].contains(&k.as_str()) && !v.is_number()
            })
        {
            return Err(FieldError::new(format!("/index/{k}"), "must be a number").allowed(index));
        }
        Ok(TableSpec {
            distribution: field(obj, "distribution", distribution)?
                .ok_or_else(|| required("distribution", distribution))?,
            wavelengths_nm: field(obj, "wavelengths_nm", grid)?
                .ok_or_else(|| required("wavelengths_nm", grid))?,
            angles_deg: field(obj, "angles_deg", grid)?
                .ok_or_else(|| required("angles_deg", grid))?,
            index: field(obj, "index", index)?.unwrap_or(StrOr::Str("water".into())),
            temperature_c: field(obj, "temperature_c", "a number, °C")?,
            medium_index: field(obj, "medium_index", "a number")?,
            tolerance: field(obj, "tolerance", "a number")?,
            precision: field(obj, "precision", "f32 or f64")?,
        })
    }
}
