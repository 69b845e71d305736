//! # glory-format: the LUT file format
//!
//! What goes in: a [`Table`] of Lorenz–Mie scattering quantities computed elsewhere, keyed by
//! the [`TableKey`] that describes the request. What comes out: a `.glorylut` byte string
//! ([`encode`]) that any language can read from `SPEC.md` alone, the table back from those bytes
//! ([`decode`]), a content address [`TableId`] derived from the canonical form of the key
//! ([`TableKey::id`]), and interpolation inside the table's grid ([`Table::p11_at`] and friends).
//!
//! **Architecture invariant:** this crate knows nothing of Mie theory and depends on no other
//! glory crate; it stores, checks and content-addresses tables that others compute.
//!
//! **Architecture invariant:** decoding never panics and never allocates more than
//! [`DecodeLimits`] allow, whatever the input; every failure is its own [`DecodeError`] variant.
//!
//! ```
//! use glory_format::{decode, encode, synthetic, EncodeOptions, Precision};
//! let table = synthetic::table(3, 7, Precision::F32);
//! let bytes = encode(&table, &EncodeOptions::default()).unwrap();
//! let back = decode(&bytes).unwrap();
//! assert_eq!(back, table.narrowed());
//! assert!(back.p11_at(500.0, 90.0).is_ok());
//! ```

mod body_schema;
pub mod canonical;
mod codec;
mod grid;
mod interp;
pub mod json;
mod key;
pub mod synthetic;
mod table;

pub use body_schema::MAX_BODY_DEPTH;
pub use codec::{
    CHECKSUM_LEN, DEFAULT_ZSTD_LEVEL, DecodeError, DecodeLimits, EncodeError, EncodeOptions,
    FLAG_F32, FORMAT_MAJOR, FORMAT_MINOR, HEADER_LEN, Header, MAGIC, MIN_FILE_LEN,
    ZSTD_FRAME_MAGIC, ZSTD_WINDOW_LOG_MAX, decode, decode_with_limits, encode, encode_unvalidated,
    read_header,
};
pub use grid::{Grid, GridError, MAX_GRID_POINTS};
pub use interp::OutOfGrid;
pub use key::{
    BadTableId, DistributionSpec, IndexModel, KEY_SCHEMA, KeyError, LogNormalMode,
    MAX_ENGINE_VERSION_LEN, MAX_MIXTURE_DEPTH, MixtureComponent, Precision, TableId, TableKey,
};
pub use table::{Allowance, Moments, RANGE_SLACK, Table, ValidationError};
