//! # glory-client: the table client
//!
//! Where a program gets a glory table: [`Tables`] looks in the shared on-disk cache ([`cache`]) by
//! the table's id (computed here from the request, with no server needed), then asks a glory
//! server if one is configured ([`remote`]: blocking HTTP with retries, timeouts and jobs
//! followed), else builds the table on this machine (offline mode, the default `build` feature),
//! and keeps what it got in the cache. Every table it returns has been verified: checksum,
//! structure, and the id asked for.
//!
//! The crate is small on purpose: a renderer or an engine that only wants tables links the file
//! format, the request layer and the physics it keys requests with, and no plotting, command-line
//! or image crates. `examples/fetch_table.rs` is a whole program.
//!
//! ```
//! use glory_client::{Origin, TableCache, Tables};
//! use glory_request::{StrOr, TableSpec};
//!
//! let dir = std::env::temp_dir().join(format!("glory-doc-{}", std::process::id()));
//! let tables = Tables::offline().with_cache(TableCache::open(&dir)?);
//! let spec = TableSpec {
//!     distribution: StrOr::Str("mono:r_um=1".into()),
//!     wavelengths_nm: StrOr::Str("450,550,650".into()),
//!     angles_deg: StrOr::Str("170:180:5".into()),
//!     index: StrOr::Str("water".into()),
//!     temperature_c: None,
//!     medium_index: None,
//!     tolerance: None,
//!     precision: None,
//! };
//! let first = tables.get(&spec, &|_progress| {})?;
//! assert_eq!(first.origin, Origin::Built);
//! let again = tables.get(&spec, &|_progress| {})?;
//! assert_eq!(again.origin, Origin::Cache);
//! assert_eq!(again.bytes, first.bytes);
//! println!("{} P11(180°, 550 nm) = {}", again.table.id, again.table.p11_row(1)[4]);
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! With a server (`glory-server`, see server/README.md), the same call fetches what the cache
//! lacks, following a long computation's job and retrying while the server is busy:
//!
//! ```no_run
//! use glory_client::{Progress, Server, ServerOptions, TableCache, Tables};
//! # let spec: glory_request::TableSpec = serde_json::from_str(
//! #     r#"{"distribution": "gamma:reff_um=10,veff=0.1", "wavelengths_nm": "380:780:41",
//! #         "angles_deg": "150:180:601", "index": "water"}"#)?;
//!
//! let server = Server::new("http://127.0.0.1:8080", ServerOptions::default())?;
//! let tables = Tables::offline()
//!     .with_cache(TableCache::open_default()?)
//!     .with_server(server);
//! let got = tables.get(&spec, &|p| {
//!     if let Progress::Server(event) = p {
//!         eprintln!("{event:?}");
//!     }
//! })?;
//! println!("{} from the {}", got.table.id, got.origin.as_str());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
pub mod cache;
pub mod remote;
pub mod tables;

pub use cache::{CacheError, Lookup, TableCache};
pub use remote::{Event, Fetched, RemoteError, Server, ServerOptions};
pub use tables::{Obtained, Origin, Progress, Tables, TablesError};
