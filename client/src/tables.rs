//! Where a table comes from: the one front that the CLI (and any other program) asks for tables.
//!
//! [`Tables::get`] takes a [`TableSpec`], computes its id locally ([`glory_request::prepare`]: the id
//! is the hash of the canonical key, so no server is needed to know it), and then tries, in order:
//!
//! 1. the local cache ([`crate::cache`]), when one is configured: a verified entry is returned;
//!    a corrupt one is removed and reported through the progress callback;
//! 2. the server ([`crate::remote`]), when one is configured;
//! 3. otherwise (offline mode, the `build` feature) the exact builder in `glory-optics`, on this
//!    machine's cores.
//!
//! A table from 2 or 3 is stored in the cache. A cache that cannot be written costs only the
//! reuse: the table is still returned, with a note. A server that fails is an error, not a reason
//! to compute locally: a configured server is the user's choice of where tables come from.

use glory_format::{Table, TableId};

use glory_request::{FieldError, TablePlan, TableSpec};

use crate::cache::{Lookup, TableCache};
use crate::remote::{Event, RemoteError, Server};

/// Where tables come from: an optional cache, an optional server, else a local build.
#[derive(Debug, Clone, Default)]
pub struct Tables {
    cache: Option<TableCache>,
    server: Option<Server>,
}

/// Where a table was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    Cache,
    Server,
    Built,
}

impl Origin {
    /// `cache`, `server` or `built`.
    pub fn as_str(self) -> &'static str {
        match self {
            Origin::Cache => "cache",
            Origin::Server => "server",
            Origin::Built => "built",
        }
    }
}

/// A table, its encoded bytes (the `.glorylut` file), and where it came from.
#[derive(Debug, Clone)]
pub struct Obtained {
    pub table: Table,
    pub bytes: Vec<u8>,
    pub origin: Origin,
}

/// What is going on, for a progress display.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// Computing locally: fraction done, and the builder's estimate of the work in core-seconds.
    Building {
        fraction: f64,
        estimated_core_seconds: f64,
    },
    /// Waiting on the server.
    Server(Event),
    /// Something worth telling that does not stop the work (a corrupt cache entry, a cache that
    /// cannot be written).
    Note(String),
}

/// Why no table could be had. Each displays as one line.
#[derive(Debug, thiserror::Error)]
pub enum TablesError {
    /// The request is invalid (before any work).
    #[error(transparent)]
    Request(#[from] FieldError),
    /// The server failed or refused.
    #[error(transparent)]
    Remote(Box<RemoteError>),
    /// The local build failed.
    #[error(transparent)]
    Build(#[from] glory_optics::OpticsError),
    /// The built table does not encode (a bug).
    #[error("encoding the table: {0}")]
    Encode(#[from] glory_format::EncodeError),
    /// A table asked for by id is neither cached nor on a configured server.
    #[error(
        "table {0} is not in the cache and no server is configured; a table is built locally \
         from its parameters, not from its id"
    )]
    Unavailable(TableId),
    /// No server is configured and this build of the client cannot build tables (its `build`
    /// feature is off).
    #[error("no server is configured, and this client was built without local builds")]
    NoBuilder,
}

impl From<RemoteError> for TablesError {
    fn from(e: RemoteError) -> Self {
        TablesError::Remote(Box::new(e))
    }
}

impl Tables {
    /// No cache and no server: every table is built here.
    pub fn offline() -> Tables {
        Tables::default()
    }

    /// Uses `cache` first (and fills it).
    pub fn with_cache(mut self, cache: TableCache) -> Tables {
        self.cache = Some(cache);
        self
    }

    /// Fetches from `server` what the cache does not hold.
    pub fn with_server(mut self, server: Server) -> Tables {
        self.server = Some(server);
        self
    }

    /// The cache, if any.
    pub fn cache(&self) -> Option<&TableCache> {
        self.cache.as_ref()
    }

    /// The server, if any.
    pub fn server(&self) -> Option<&Server> {
        self.server.as_ref()
    }

    /// The table of `spec`: from the cache, else the server, else built here.
    pub fn get(
        &self,
        spec: &TableSpec,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Obtained, TablesError> {
        let prepared = glory_request::prepare(spec)?;
        self.get_prepared(&prepared, progress)
    }

    /// [`Tables::get`] for a request already prepared.
    pub fn get_prepared(
        &self,
        p: &TablePlan,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Obtained, TablesError> {
        if let Some(hit) = self.cached(&p.id, progress) {
            return Ok(hit);
        }
        let (table, bytes, origin) = match &self.server {
            Some(server) => {
                let f = server.fetch_key(&p.key, &p.id, &|e| progress(Progress::Server(e)))?;
                (f.table, f.bytes, Origin::Server)
            }
            None => {
                let (table, bytes) = build_here(p, progress)?;
                (table, bytes, Origin::Built)
            }
        };
        self.store(&p.id, &bytes, progress);
        Ok(Obtained {
            table,
            bytes,
            origin,
        })
    }

    /// The table `id`: from the cache, else the server. Without a server a table cannot be had
    /// from its id alone ([`TablesError::Unavailable`]).
    pub fn get_id(
        &self,
        id: &TableId,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Obtained, TablesError> {
        if let Some(hit) = self.cached(id, progress) {
            return Ok(hit);
        }
        let Some(server) = &self.server else {
            return Err(TablesError::Unavailable(id.clone()));
        };
        let f = server.fetch_id(id, &|e| progress(Progress::Server(e)))?;
        self.store(id, &f.bytes, progress);
        Ok(Obtained {
            table: f.table,
            bytes: f.bytes,
            origin: Origin::Server,
        })
    }

    fn cached(&self, id: &TableId, progress: &(dyn Fn(Progress) + Sync)) -> Option<Obtained> {
        let cache = self.cache.as_ref()?;
        match cache.get(id) {
            Ok(Lookup::Hit { table, bytes }) => Some(Obtained {
                table: *table,
                bytes,
                origin: Origin::Cache,
            }),
            Ok(Lookup::Miss) => None,
            Ok(Lookup::Corrupt { reason }) => {
                progress(Progress::Note(format!(
                    "the cached table {} was corrupt ({reason}); removed it, getting it again",
                    cache.path_of(id).display()
                )));
                None
            }
            Err(e) => {
                progress(Progress::Note(format!("{e}; going without the cache")));
                None
            }
        }
    }

    fn store(&self, id: &TableId, bytes: &[u8], progress: &(dyn Fn(Progress) + Sync)) {
        if let Some(cache) = &self.cache
            && let Err(e) = cache.put(id, bytes)
        {
            progress(Progress::Note(format!("{e}; the table is not cached")));
        }
    }
}

/// Build a table on this machine's cores, with its encoded bytes.
#[cfg(feature = "build")]
fn build_here(
    p: &TablePlan,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<(Table, Vec<u8>), TablesError> {
    let estimated_core_seconds = p.estimate.core_seconds;
    let table = glory_request::build(p, &|fraction| {
        progress(Progress::Building {
            fraction,
            estimated_core_seconds,
        })
    })?;
    let bytes = glory_format::encode(&table, &glory_format::EncodeOptions::default())?;
    Ok((table, bytes))
}

/// Without the `build` feature a table comes from the cache or a server only.
#[cfg(not(feature = "build"))]
fn build_here(
    _: &TablePlan,
    _: &(dyn Fn(Progress) + Sync),
) -> Result<(Table, Vec<u8>), TablesError> {
    Err(TablesError::NoBuilder)
}
