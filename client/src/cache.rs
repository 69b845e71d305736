//! The local on-disk table cache: one directory of `.glorylut` files, named by table id, that any
//! number of `glory` processes (and threads) share.
//!
//! **Content-addressed.** An entry's file name is its table id (64 hex digits, validated by
//! [`TableId::parse`], so no name can leave the directory), and the id is a hash of the table's
//! key. Two writers of one id therefore write the same table, and whichever rename lands last
//! leaves a correct entry.
//!
//! **Atomic writes, no locks.** [`TableCache::put`] writes the bytes to a temporary file in the
//! same directory (a name no reader looks at: `.<id>.<pid>.<n>.tmp`), flushes it to disk, and
//! renames it over `<id>.glorylut`. On POSIX file systems `rename(2)` within one directory is
//! atomic: a reader opens either the old file or the new one, never a partial one, and a reader
//! that already has a file open keeps reading the file it opened even if it is replaced or
//! removed. Because entries are immutable and every writer of a name writes the same content,
//! there is nothing a lock would protect: concurrent writers cost at most duplicate work, and a
//! temporary name unique to the process and call means writers never share a half-written file.
//!
//! **Verified reads.** [`TableCache::get`] decodes the entry, which checks its SHA-256 checksum
//! and structure (format/SPEC.md), and checks that it holds the table its name says. An entry
//! that fails is removed and reported as [`Lookup::Corrupt`], never returned; the caller
//! refetches or rebuilds it. (Between the check and the removal another process may have
//! replaced the bad entry with a good one, which is then removed too: the cost is one more fetch,
//! never a wrong table.)
//!
//! **Size bound.** With [`TableCache::with_max_bytes`], each `put` then removes the entries
//! least recently used (by modification time, which a hit refreshes) until the directory fits.
//! Temporary files that a killed process left behind are removed once they are an hour old.
//!
//! The location is [`default_dir`]: `$GLORY_CACHE_DIR`, else `$XDG_CACHE_HOME/glory/tables`,
//! else `~/.cache/glory/tables`.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, SystemTime};

use glory_format::{Table, TableId};

/// The file extension of an entry.
pub const EXTENSION: &str = "glorylut";

/// Temporary files older than this are a dead writer's and are removed by the size bound.
pub const STALE_TEMP_AGE: Duration = Duration::from_secs(3600);

/// The cache directory when none is given: `$GLORY_CACHE_DIR`, else `$XDG_CACHE_HOME/glory/tables`,
/// else `$HOME/.cache/glory/tables`; `None` when none of these is set.
pub fn default_dir() -> Option<PathBuf> {
    dir_from_env(|k| std::env::var_os(k))
}

/// [`default_dir`]'s rule over any environment (empty values count as unset).
pub fn dir_from_env(var: impl Fn(&str) -> Option<std::ffi::OsString>) -> Option<PathBuf> {
    let var = |k: &str| var(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    var("GLORY_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("glory").join("tables")))
        .or_else(|| var("HOME").map(|d| d.join(".cache").join("glory").join("tables")))
}

/// A cache directory.
#[derive(Debug, Clone)]
pub struct TableCache {
    dir: PathBuf,
    max_bytes: Option<u64>,
}

/// What a lookup found.
#[derive(Debug)]
pub enum Lookup {
    /// A verified entry: the table and the file's bytes.
    Hit { table: Box<Table>, bytes: Vec<u8> },
    /// No entry.
    Miss,
    /// An entry that failed verification; it has been removed (the reason says what was wrong).
    Corrupt { reason: String },
}

/// A cache operation that failed on the file system.
#[derive(Debug, thiserror::Error)]
#[error("table cache {}: {error}", .path.display())]
pub struct CacheError {
    pub path: PathBuf,
    #[source]
    pub error: std::io::Error,
}

fn err(path: &Path, error: std::io::Error) -> CacheError {
    CacheError {
        path: path.to_path_buf(),
        error,
    }
}

/// Makes every temporary name of this process unique.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

impl TableCache {
    /// Opens (creating if needed) the cache in `dir`, without a size bound.
    pub fn open(dir: impl Into<PathBuf>) -> Result<TableCache, CacheError> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|e| err(&dir, e))?;
        Ok(TableCache {
            dir,
            max_bytes: None,
        })
    }

    /// Opens the cache at [`default_dir`].
    pub fn open_default() -> Result<TableCache, CacheError> {
        let dir = default_dir().ok_or_else(|| {
            err(
                Path::new("~/.cache/glory/tables"),
                std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "no cache directory: set GLORY_CACHE_DIR, XDG_CACHE_HOME or HOME",
                ),
            )
        })?;
        TableCache::open(dir)
    }

    /// Bounds the entries' total size: each [`TableCache::put`] then evicts the least recently
    /// used entries (never the one it wrote) until the total is at most `max_bytes`.
    pub fn with_max_bytes(mut self, max_bytes: u64) -> TableCache {
        self.max_bytes = Some(max_bytes);
        self
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where the entry for `id` lives.
    pub fn path_of(&self, id: &TableId) -> PathBuf {
        self.dir.join(format!("{id}.{EXTENSION}"))
    }

    /// Looks up `id`, verifying the entry (checksum, structure, and that it holds table `id`).
    /// A bad entry is removed and reported as [`Lookup::Corrupt`]. `Err` only when the file
    /// exists but cannot be read.
    pub fn get(&self, id: &TableId) -> Result<Lookup, CacheError> {
        let path = self.path_of(id);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Lookup::Miss),
            Err(e) => return Err(err(&path, e)),
        };
        match verify(id, &bytes) {
            Ok(table) => {
                // Refresh the modification time: the size bound evicts the least recently used.
                if let Ok(f) = std::fs::File::options().append(true).open(&path) {
                    let _ = f.set_modified(SystemTime::now());
                }
                Ok(Lookup::Hit {
                    table: Box::new(table),
                    bytes,
                })
            }
            Err(reason) => {
                match std::fs::remove_file(&path) {
                    Ok(()) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(e) => return Err(err(&path, e)),
                }
                Ok(Lookup::Corrupt { reason })
            }
        }
    }

    /// Stores `bytes` (an encoded table) as the entry for `id`: a temporary file in the cache
    /// directory, flushed, then renamed over the entry. The bytes must already be verified to hold
    /// table `id` (as [`verify`] does); `put` does not decode them again.
    pub fn put(&self, id: &TableId, bytes: &[u8]) -> Result<PathBuf, CacheError> {
        let path = self.path_of(id);
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = self
            .dir
            .join(format!(".{id}.{}.{n}.tmp", std::process::id()));
        let written = (|| {
            let mut f = std::fs::File::create_new(&tmp)?;
            f.write_all(bytes)?;
            f.sync_all()?;
            std::fs::rename(&tmp, &path)
        })();
        if let Err(e) = written {
            let _ = std::fs::remove_file(&tmp);
            return Err(err(&path, e));
        }
        if let Some(max) = self.max_bytes {
            self.evict_to(max, Some(id))?;
        }
        Ok(path)
    }

    /// Removes the entry for `id`, if any.
    pub fn remove(&self, id: &TableId) -> Result<(), CacheError> {
        let path = self.path_of(id);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(err(&path, e)),
            _ => Ok(()),
        }
    }

    /// The ids of the entries present, with their sizes in bytes, sorted by id.
    pub fn entries(&self) -> Result<Vec<(TableId, u64)>, CacheError> {
        let mut out: Vec<(TableId, u64)> = self
            .scan()?
            .into_iter()
            .filter_map(|e| match e {
                DirEntry::Entry { id, len, .. } => Some((id, len)),
                DirEntry::Temp { .. } => None,
            })
            .collect();
        out.sort();
        Ok(out)
    }

    /// Removes least recently used entries (sparing `keep`) until their total is at most
    /// `max_bytes`, and temporary files older than [`STALE_TEMP_AGE`].
    pub fn evict_to(&self, max_bytes: u64, keep: Option<&TableId>) -> Result<(), CacheError> {
        let now = SystemTime::now();
        let mut entries = Vec::new();
        for e in self.scan()? {
            match e {
                DirEntry::Entry { id, len, modified } => entries.push((modified, id, len)),
                DirEntry::Temp { path, modified } => {
                    if now.duration_since(modified).unwrap_or_default() > STALE_TEMP_AGE {
                        let _ = std::fs::remove_file(path);
                    }
                }
            }
        }
        let mut total: u64 = entries.iter().map(|e| e.2).sum();
        entries.sort();
        for (_, id, len) in entries {
            if total <= max_bytes {
                break;
            }
            if Some(&id) == keep {
                continue;
            }
            // Another process may have removed it already; either way it is gone.
            let _ = std::fs::remove_file(self.path_of(&id));
            total = total.saturating_sub(len);
        }
        Ok(())
    }

    fn scan(&self) -> Result<Vec<DirEntry>, CacheError> {
        let rd = std::fs::read_dir(&self.dir).map_err(|e| err(&self.dir, e))?;
        let mut out = Vec::new();
        for e in rd.flatten() {
            let name = e.file_name();
            let Some(name) = name.to_str() else { continue };
            // Entries vanish under us when another process evicts them: skip those.
            let Ok(meta) = e.metadata() else { continue };
            let modified = meta.modified().unwrap_or(SystemTime::UNIX_EPOCH);
            if name.starts_with('.') && name.ends_with(".tmp") {
                out.push(DirEntry::Temp {
                    path: e.path(),
                    modified,
                });
            } else if let Some(stem) = name.strip_suffix(&format!(".{EXTENSION}"))
                && let Ok(id) = TableId::parse(stem)
            {
                out.push(DirEntry::Entry {
                    id,
                    len: meta.len(),
                    modified,
                });
            }
        }
        Ok(out)
    }
}

enum DirEntry {
    Entry {
        id: TableId,
        len: u64,
        modified: SystemTime,
    },
    Temp {
        path: PathBuf,
        modified: SystemTime,
    },
}

/// Decodes `bytes` — which checks the format's SHA-256 checksum, the structure, and that the stored
/// id is the hash of the stored key — and checks that they hold table `id`; the reason when not.
pub fn verify(id: &TableId, bytes: &[u8]) -> Result<Table, String> {
    let table = glory_format::decode(bytes).map_err(|e| e.to_string())?;
    if &table.id != id {
        return Err(format!("it holds table {}, not {id}", table.id));
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmpdir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "glory-cache-unit-{name}-{}-{}",
            std::process::id(),
            TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn encoded(nw: usize) -> (TableId, Vec<u8>) {
        let t = glory_format::synthetic::table(nw, 5, glory_format::Precision::F32);
        let b = glory_format::encode(&t, &Default::default()).unwrap();
        (t.id, b)
    }

    #[test]
    fn put_then_get_round_trips_and_a_flipped_byte_is_removed() {
        let dir = tmpdir("roundtrip");
        let c = TableCache::open(&dir).unwrap();
        let (id, bytes) = encoded(3);
        assert!(matches!(c.get(&id).unwrap(), Lookup::Miss));
        c.put(&id, &bytes).unwrap();
        match c.get(&id).unwrap() {
            Lookup::Hit { table, bytes: b } => {
                assert_eq!(table.id, id);
                assert_eq!(b, bytes);
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(c.entries().unwrap(), vec![(id.clone(), bytes.len() as u64)]);
        let mut bad = bytes.clone();
        let mid = bad.len() / 2;
        bad[mid] ^= 0x40;
        std::fs::write(c.path_of(&id), &bad).unwrap();
        let Lookup::Corrupt { reason } = c.get(&id).unwrap() else {
            panic!("corrupt entry returned")
        };
        assert!(reason.contains("checksum"), "{reason}");
        assert!(!c.path_of(&id).exists());
        assert!(matches!(c.get(&id).unwrap(), Lookup::Miss));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_entry_under_another_tables_name_is_corrupt() {
        let dir = tmpdir("misnamed");
        let c = TableCache::open(&dir).unwrap();
        let (a, _) = encoded(3);
        let (_, b_bytes) = encoded(4);
        std::fs::write(c.path_of(&a), &b_bytes).unwrap();
        assert!(matches!(c.get(&a).unwrap(), Lookup::Corrupt { .. }));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_size_bound_evicts_the_least_recently_used_and_stale_temps() {
        let dir = tmpdir("bound");
        let c = TableCache::open(&dir).unwrap();
        let tables: Vec<_> = (2..6).map(encoded).collect();
        for (i, (id, b)) in tables.iter().enumerate() {
            c.put(id, b).unwrap();
            // Distinct, increasing modification times.
            let f = std::fs::File::options()
                .append(true)
                .open(c.path_of(id))
                .unwrap();
            f.set_modified(SystemTime::UNIX_EPOCH + Duration::from_secs(1000 + i as u64))
                .unwrap();
        }
        let stale = dir.join(".dead.1.0.tmp");
        std::fs::write(&stale, b"partial").unwrap();
        std::fs::File::options()
            .append(true)
            .open(&stale)
            .unwrap()
            .set_modified(SystemTime::UNIX_EPOCH)
            .unwrap();
        // A hit refreshes the oldest one.
        assert!(matches!(c.get(&tables[0].0).unwrap(), Lookup::Hit { .. }));
        let last = tables[3].1.len() as u64 + tables[0].1.len() as u64;
        c.evict_to(last, None).unwrap();
        let left: Vec<TableId> = c.entries().unwrap().into_iter().map(|e| e.0).collect();
        let mut want = vec![tables[0].0.clone(), tables[3].0.clone()];
        want.sort();
        assert_eq!(left, want);
        assert!(!stale.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_directory_comes_from_glory_cache_dir_then_xdg_then_home() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|p| p.0 == k)
                    .map(|p| std::ffi::OsString::from(p.1))
            }
        };
        const ALL: &[(&str, &str)] = &[
            ("GLORY_CACHE_DIR", "/g"),
            ("XDG_CACHE_HOME", "/x"),
            ("HOME", "/h"),
        ];
        assert_eq!(dir_from_env(env(ALL)), Some(PathBuf::from("/g")));
        assert_eq!(
            dir_from_env(env(&[
                ("GLORY_CACHE_DIR", ""),
                ("XDG_CACHE_HOME", "/x"),
                ("HOME", "/h")
            ])),
            Some(PathBuf::from("/x/glory/tables"))
        );
        assert_eq!(
            dir_from_env(env(&[("HOME", "/h")])),
            Some(PathBuf::from("/h/.cache/glory/tables"))
        );
        assert_eq!(dir_from_env(env(&[])), None);
    }
}
