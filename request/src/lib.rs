//! # glory-request: requests as people write them, checked and keyed
//!
//! The one place where the request strings of the CLI and of the HTTP API become a canonical
//! [`glory_format::TableKey`] (expanded before it is hashed, so equal requests written differently
//! share one id), a cost estimate and an optics [`glory_optics::polydisperse::TableRequest`]; and
//! where the physics result becomes a [`glory_format::Table`]. Every check happens before any Mie
//! work, and every failure is one [`FieldError`] naming the field (a JSON pointer) and what is
//! allowed. The renderer's picture requests (`glory-render`'s `picture`) report through the same
//! error.
//!
//! This layer reads no files and opens no connections: the server shares it, so a request can never
//! make it touch the disk (`@FILE.json` is the CLI's to read).
//!
//! ```
//! use glory_request::{StrOr, TableSpec, prepare};
//!
//! let spec = TableSpec {
//!     distribution: StrOr::Str("gamma:reff_um=10,veff=0.1".into()),
//!     wavelengths_nm: StrOr::Str("500,600".into()),
//!     angles_deg: StrOr::Str("170:180:11".into()),
//!     index: StrOr::Str("water".into()),
//!     temperature_c: None,
//!     medium_index: None,
//!     tolerance: Some(1e-2),
//!     precision: None,
//! };
//! let plan = prepare(&spec).unwrap();
//! assert_eq!(plan.id, plan.key.id());
//! assert!(plan.estimate.core_seconds > 0.0);
//!
//! let bad = TableSpec { tolerance: Some(2.0), ..spec };
//! let e = prepare(&bad).unwrap_err();
//! assert_eq!(e.pointer, "/tolerance");
//! ```
//!
//! Modules: [`table`] (the request, its key, the build and the file-format table), [`distribution`]
//! (distribution strings), [`body`] (a JSON request body field by field), [`field_error`],
//! [`number`] (numbers in messages, printed short).

pub mod body;
pub mod distribution;
pub mod family;
pub mod field_error;
pub mod number;
pub mod table;

pub use body::{BODY_FIELDS, BodyError, key_body, parse_json};
pub use distribution::{parse_distribution, truncated};
pub use field_error::FieldError;
pub use number::{estimate, short, short_numbers};
pub use table::{
    DEFAULT_TEMPERATURE_C, StrOr, TAIL_SHARE, TablePlan, TableSpec, build, parse_complex, prepare,
    prepare_key, to_format,
};
