//! The in-memory tier: a least-recently-used cache of tables and rendered pictures, bounded in
//! bytes (one budget for both).
//!
//! A table entry is a [`CachedTable`]: the encoded file as [`Bytes`] (served as is, without a
//! copy) and the decoded [`Table`] the JSON view is built from. Its weight is both together. A
//! picture entry is a [`CachedPicture`]: the PNG of `GET /v1/render.png`, keyed by the hash of its
//! canonical parameters. An entry heavier than the whole budget is not kept. Entries are
//! immutable, so a hit needs no revalidation.

use std::sync::{Arc, Mutex};

use axum::http::HeaderValue;
use bytes::Bytes;
use glory_format::{Table, TableId};
use lru::LruCache;

/// One table as the service holds it.
#[derive(Debug)]
pub struct CachedTable {
    /// The table's id.
    pub id: TableId,
    /// The `.glorylut` file.
    pub bytes: Bytes,
    /// The decoded table (arrays as stored: f32 precision already narrowed).
    pub table: Table,
    /// Whether the store holds it: false when this replica computed it and the store refused
    /// the write (responses then say `Glory-Stored: false`).
    pub stored: bool,
}

impl CachedTable {
    /// Approximate bytes held: the file plus the decoded arrays.
    pub fn weight(&self) -> usize {
        let t = &self.table;
        let per_wl = 6 * t.n_wavelengths();
        let per_point = 2 * t.n_wavelengths() * t.n_angles();
        let grids = t.n_wavelengths()
            + t.n_angles()
            + 2 * (t.key.wavelengths_nm.len() + t.key.angles_deg.len());
        self.bytes.len() + 8 * (per_wl + per_point + grids) + 1024
    }
}

/// One rendered picture as the service holds it.
#[derive(Debug)]
pub struct CachedPicture {
    /// SHA-256 (hex) of the picture's canonical parameters and table id: its `ETag`.
    pub key: String,
    /// The PNG file.
    pub png: Bytes,
    /// The ids of the picture's tables, `id` or `id+id` (the `Glory-Tables` header).
    pub tables: String,
    /// `ETag` and `Glory-Tables` of its responses, made once.
    pub etag: Option<HeaderValue>,
    pub tables_value: Option<HeaderValue>,
}

impl CachedPicture {
    /// The picture `png` of key `key`, rendered from the tables `tables` (ids joined by `+`).
    pub fn new(key: String, png: Bytes, tables: String) -> CachedPicture {
        CachedPicture {
            etag: HeaderValue::from_str(&format!("\"{key}\"")).ok(),
            tables_value: HeaderValue::from_str(&tables).ok(),
            key,
            png,
            tables,
        }
    }

    /// Approximate bytes held.
    pub fn weight(&self) -> usize {
        self.png.len() + self.key.len() + 256
    }
}

/// What an entry is found by.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum Key {
    Table(TableId),
    Picture(Arc<str>),
}

#[derive(Debug, Clone)]
enum Entry {
    Table(Arc<CachedTable>),
    Picture(Arc<CachedPicture>),
}

impl Entry {
    fn weight(&self) -> usize {
        match self {
            Entry::Table(t) => t.weight(),
            Entry::Picture(p) => p.weight(),
        }
    }
}

/// Normalised picture queries remembered with their picture's key (about 200 bytes each: a
/// few megabytes at most, outside the byte budget).
pub const MAX_QUERIES: usize = 16_384;

/// A byte-bounded LRU of tables and pictures.
pub struct MemoryCache {
    budget: usize,
    inner: Mutex<Inner>,
    /// Normalised `GET /v1/render.png` queries → the key of their picture.
    queries: Mutex<LruCache<String, Arc<str>>>,
}

struct Inner {
    lru: LruCache<Key, Entry>,
    used: usize,
}

impl MemoryCache {
    /// An empty cache that holds at most `budget` bytes.
    pub fn new(budget: usize) -> MemoryCache {
        MemoryCache {
            budget,
            inner: Mutex::new(Inner {
                lru: LruCache::unbounded(),
                used: 0,
            }),
            queries: Mutex::new(LruCache::new(
                std::num::NonZeroUsize::new(MAX_QUERIES).expect("not zero"),
            )),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        // A panic while holding the lock leaves the cache consistent (every operation below
        // updates `used` together with the map), so a poisoned lock is still usable.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The table `id`, marked as most recently used.
    pub fn get(&self, id: &TableId) -> Option<Arc<CachedTable>> {
        match self.lock().lru.get(&Key::Table(id.clone())) {
            Some(Entry::Table(t)) => Some(t.clone()),
            _ => None,
        }
    }

    /// Whether the table `id` is held, without touching its recency.
    pub fn contains(&self, id: &TableId) -> bool {
        self.lock().lru.contains(&Key::Table(id.clone()))
    }

    /// The first `n` tables held with an id after `after` (all when `None`), in id order,
    /// without touching their recency.
    pub fn tables_after(&self, after: Option<&TableId>, n: usize) -> Vec<Arc<CachedTable>> {
        let mut kept = std::collections::BTreeMap::new();
        for (_, entry) in self.lock().lru.iter() {
            let Entry::Table(t) = entry else { continue };
            if after.is_some_and(|a| &t.id <= a) {
                continue;
            }
            kept.insert(t.id.clone(), t.clone());
            if kept.len() > n {
                kept.pop_last();
            }
        }
        kept.into_values().collect()
    }

    /// Keeps the table `entry`, evicting least recently used entries until it fits. Returns false
    /// (and keeps nothing) when the entry alone is heavier than the budget.
    pub fn insert(&self, entry: Arc<CachedTable>) -> bool {
        self.put(Key::Table(entry.id.clone()), Entry::Table(entry))
    }

    /// The picture whose key is `key`, marked as most recently used.
    pub fn get_picture(&self, key: &str) -> Option<Arc<CachedPicture>> {
        self.picture(&Key::Picture(Arc::from(key)))
    }

    fn picture(&self, key: &Key) -> Option<Arc<CachedPicture>> {
        match self.lock().lru.get(key) {
            Some(Entry::Picture(p)) => Some(p.clone()),
            _ => None,
        }
    }

    /// The picture key a normalised picture query was last planned to, and the picture if it is
    /// kept (both marked as most recently used). Allocates nothing.
    pub fn picture_of_query(&self, query: &str) -> Option<(Arc<str>, Option<Arc<CachedPicture>>)> {
        let key = self
            .queries
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(query)
            .cloned()?;
        let key = Key::Picture(key);
        let picture = self.picture(&key);
        let Key::Picture(key) = key else {
            unreachable!("made a picture key above")
        };
        Some((key, picture))
    }

    /// Remembers that the normalised picture query `query` plans to the picture `key` (the
    /// table ids and the renderer's version in the key do not change while the process runs).
    pub fn remember_query(&self, query: String, key: &str) {
        self.queries
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .put(query, Arc::from(key));
    }

    /// Keeps a picture, as [`MemoryCache::insert`] keeps a table.
    pub fn insert_picture(&self, picture: Arc<CachedPicture>) -> bool {
        self.put(
            Key::Picture(Arc::from(picture.key.as_str())),
            Entry::Picture(picture),
        )
    }

    fn put(&self, key: Key, entry: Entry) -> bool {
        let w = entry.weight();
        if w > self.budget {
            return false;
        }
        let mut inner = self.lock();
        if let Some(old) = inner.lru.pop(&key) {
            inner.used -= old.weight();
        }
        while inner.used + w > self.budget {
            match inner.lru.pop_lru() {
                Some((_, old)) => inner.used -= old.weight(),
                None => break,
            }
        }
        inner.used += w;
        inner.lru.put(key, entry);
        true
    }

    /// Forgets the table `id`.
    pub fn remove(&self, id: &TableId) {
        let mut inner = self.lock();
        if let Some(old) = inner.lru.pop(&Key::Table(id.clone())) {
            inner.used -= old.weight();
        }
    }

    /// Bytes held.
    pub fn used_bytes(&self) -> usize {
        self.lock().used
    }

    /// Entries held.
    pub fn len(&self) -> usize {
        self.lock().lru.len()
    }

    /// True when nothing is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glory_format::{EncodeOptions, Precision, encode, synthetic};

    fn entry(nw: usize) -> Arc<CachedTable> {
        let table = synthetic::table(nw, 5, Precision::F32).narrowed();
        let bytes = Bytes::from(encode(&table, &EncodeOptions::default()).unwrap());
        Arc::new(CachedTable {
            id: table.id.clone(),
            bytes,
            table,
            stored: true,
        })
    }

    #[test]
    fn evicts_least_recently_used_to_stay_within_budget() {
        let (a, b, c) = (entry(2), entry(3), entry(4));
        let budget = a.weight() + b.weight() + c.weight() - 1;
        let cache = MemoryCache::new(budget);
        assert!(cache.insert(a.clone()));
        assert!(cache.insert(b.clone()));
        assert!(cache.get(&a.id).is_some()); // a is now more recent than b
        assert!(cache.insert(c.clone()));
        assert!(cache.contains(&a.id));
        assert!(!cache.contains(&b.id));
        assert!(cache.contains(&c.id));
        assert!(cache.used_bytes() <= budget);
        assert_eq!(cache.used_bytes(), a.weight() + c.weight());
    }

    #[test]
    fn an_entry_heavier_than_the_budget_is_not_kept() {
        let a = entry(3);
        let cache = MemoryCache::new(a.weight() - 1);
        assert!(!cache.insert(a.clone()));
        assert!(cache.is_empty());
        assert_eq!(cache.used_bytes(), 0);
    }

    #[test]
    fn pictures_share_the_budget_with_tables() {
        let a = entry(3);
        let pic = |k: &str| {
            Arc::new(CachedPicture::new(
                k.into(),
                Bytes::from(vec![0u8; 1000]),
                String::new(),
            ))
        };
        let budget = a.weight() + pic("p").weight();
        let cache = MemoryCache::new(budget);
        assert!(cache.insert(a.clone()));
        assert!(cache.insert_picture(pic("p")));
        assert_eq!(cache.used_bytes(), budget);
        assert_eq!(cache.get_picture("p").unwrap().png.len(), 1000);
        assert!(cache.get_picture("q").is_none());
        // A second picture evicts the least recently used entry: the table.
        assert!(cache.insert_picture(pic("q")));
        assert!(!cache.contains(&a.id));
        assert!(cache.get_picture("p").is_some() && cache.get_picture("q").is_some());
    }

    #[test]
    fn reinserting_does_not_double_count() {
        let a = entry(3);
        let cache = MemoryCache::new(10 * a.weight());
        cache.insert(a.clone());
        cache.insert(a.clone());
        assert_eq!(cache.used_bytes(), a.weight());
        cache.remove(&a.id);
        assert_eq!(cache.used_bytes(), 0);
    }
}
