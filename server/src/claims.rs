//! Claims: which replica computes a table, and the job's record that every replica can read.
//!
//! A table id's job lives in the shared store under `<prefix>/jobs/<id>/`:
//! - `g<generation>.json` — a **claim**, one per generation (zero-padded, so names sort by
//!   generation). The latest generation is the job's **record** ([`Record`]: state, fraction done,
//!   time left, the key, the owner, and when its lease expires). A generation is *made* with the
//!   store's atomic conditional create ([`Store::create`]: `If-None-Match: *` on S3, a hard link on
//!   a local directory), so of the replicas racing for generation `g`, exactly one owns it. Only its
//!   owner ever writes it again: it renews the lease by rewriting it (plain overwrite, every third of
//!   the lease) with the progress of the computation.
//! - `cancel-g<generation>` — someone asked to cancel that generation's computation.
//! - `interest` — rewritten by replicas that have clients waiting for or polling the job: the
//!   owner reads its change of modification time as interest (no clocks compared).
//!
//! **Taking over.** A claim whose lease has expired (its owner died, or lost the store for longer
//! than the lease) or whose job has ended (failed, cancelled) is superseded by creating the next
//! generation, again with a conditional create, so one replica wins. An owner that sees a newer
//! generation than its own has lost its claim and stops renewing it. Expiry compares the
//! owner's clock (written into the record) with the reader's: replicas' clocks must agree to well
//! within a lease (NTP does).
//!
//! **Done.** The owner writes the table to `luts/` *before* it removes the job's folder, so a
//! replica that finds no record finds the table; and a replica that creates a claim checks for the
//! table once more before computing.
//!
//! No consensus of our own: the one primitive is the store's conditional create, and the store
//! is the arbiter. On a store that does not honour it ([`Store::conditional_create_honoured`],
//! checked at start and logged), claims do not exclude each other: replicas may compute the same
//! table at once, and since tables are content-addressed the bytes they write are the same.

use std::time::{Duration, SystemTime, UNIX_EPOCH};

use bytes::Bytes;
use glory_format::{TableId, TableKey};
use object_store::path::Path;
use serde::{Deserialize, Serialize};

use crate::store::{Store, StoreError};

/// A job's record: the content of a claim.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Record {
    /// The table's id (the job's id too).
    pub id: String,
    /// The claim's generation (1, 2, …).
    pub generation: u64,
    /// The replica computing it.
    pub owner: String,
    /// `queued`, `running`, `done`, `failed` or `cancelled`.
    pub state: String,
    /// Fraction done, in [0, 1].
    pub fraction: f64,
    /// Seconds left, as the owner measures them.
    pub eta_seconds: f64,
    /// The source's estimate of the whole computation, seconds.
    pub estimated_seconds: f64,
    /// Why it failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// When the lease ends unless renewed, ms since the Unix epoch (the owner's clock).
    pub expires_unix_ms: u64,
    /// When the owner last wrote it, ms since the Unix epoch.
    pub updated_unix_ms: u64,
    /// The table's key, so that any replica can take the computation over.
    pub key: TableKey,
}

impl Record {
    /// Whether the job has ended (failed or cancelled; a done job's folder is removed).
    pub fn is_final(&self) -> bool {
        matches!(self.state.as_str(), "done" | "failed" | "cancelled")
    }

    /// Whether the claim still holds: not ended, and the lease not expired at `now_ms`.
    pub fn is_live(&self, now_ms: u64) -> bool {
        !self.is_final() && now_ms < self.expires_unix_ms
    }
}

/// Milliseconds since the Unix epoch, now.
pub fn now_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

/// A claim this replica owns.
#[derive(Debug, Clone)]
pub struct Claim {
    pub id: TableId,
    pub generation: u64,
}

/// What is in a job's folder.
#[derive(Debug, Default, Clone)]
pub struct Folder {
    /// The latest generation, if any.
    pub latest: Option<u64>,
    /// Generations someone asked to cancel.
    pub cancelled: Vec<u64>,
    /// The `interest` object's modification time and tag, if any.
    pub interest: Option<(i64, Option<String>)>,
}

fn claim_name(generation: u64) -> String {
    format!("g{generation:010}.json")
}

fn claim_key(store: &Store, id: &TableId, generation: u64) -> Path {
    store.job_dir(id).child(claim_name(generation))
}

/// Lists `id`'s job folder.
pub async fn scan(store: &Store, id: &TableId) -> Result<Folder, StoreError> {
    let mut f = Folder::default();
    for m in store.list(&store.job_dir(id)).await? {
        let Some(name) = m.location.filename() else {
            continue;
        };
        if let Some(g) = name
            .strip_prefix('g')
            .and_then(|n| n.strip_suffix(".json"))
            .and_then(|n| n.parse::<u64>().ok())
        {
            f.latest = Some(f.latest.map_or(g, |l: u64| l.max(g)));
        } else if let Some(g) = name
            .strip_prefix("cancel-g")
            .and_then(|n| n.parse::<u64>().ok())
        {
            f.cancelled.push(g);
        } else if name == "interest" {
            f.interest = Some((m.last_modified.timestamp_millis(), m.e_tag.clone()));
        }
    }
    Ok(f)
}

/// The record of generation `generation`, `None` if it is gone or unreadable (a record that does
/// not parse is treated as absent: the next generation supersedes it).
pub async fn read(
    store: &Store,
    id: &TableId,
    generation: u64,
) -> Result<Option<Record>, StoreError> {
    let Some(bytes) = store.read(&claim_key(store, id, generation)).await? else {
        return Ok(None);
    };
    Ok(serde_json::from_slice::<Record>(&bytes)
        .ok()
        .filter(|r| r.id == id.as_str() && r.generation == generation))
}

/// The job's record: its latest generation's.
pub async fn latest(store: &Store, id: &TableId) -> Result<Option<Record>, StoreError> {
    match scan(store, id).await?.latest {
        Some(g) => read(store, id, g).await,
        None => Ok(None),
    }
}

/// What [`acquire`] found.
#[derive(Debug)]
pub enum Acquired {
    /// This replica now owns the computation.
    Owned(Claim),
    /// Another replica's live claim: follow it.
    Live(Box<Record>),
    /// The table is stored already.
    Done,
}

/// Claims `id` for this replica unless a live claim exists or the table is stored: creates the
/// generation after the latest (the first if none), with `record(generation)` as its content.
pub async fn acquire(
    store: &Store,
    id: &TableId,
    record: impl Fn(u64) -> Record,
) -> Result<Acquired, StoreError> {
    // A few rounds: a create lost to a racer means reading the winner's record.
    for _ in 0..4 {
        let folder = scan(store, id).await?;
        let previous = match folder.latest {
            Some(g) => read(store, id, g).await?.map(|r| (g, r)),
            None => None,
        };
        if let Some((_, r)) = &previous
            && r.is_live(now_ms())
        {
            return Ok(Acquired::Live(Box::new(r.clone())));
        }
        if store.exists(id).await? {
            return Ok(Acquired::Done);
        }
        let generation = folder.latest.map_or(1, |g| g + 1);
        let body = serde_json::to_vec(&record(generation)).unwrap_or_default();
        if store
            .create(&claim_key(store, id, generation), Bytes::from(body))
            .await?
        {
            // The table may have been stored (and the folder removed) just before the create.
            if store.exists(id).await? {
                let _ = clear(store, id).await;
                return Ok(Acquired::Done);
            }
            return Ok(Acquired::Owned(Claim {
                id: id.clone(),
                generation,
            }));
        }
    }
    // Still racing after several rounds: whatever is there now.
    match latest(store, id).await? {
        Some(r) => Ok(Acquired::Live(Box::new(r))),
        None => Err(StoreError::Backend(object_store::Error::Generic {
            store: "claims",
            source: "could not create or read a claim".into(),
        })),
    }
}

/// Rewrites this replica's claim with `record` (the lease renewed to `record.expires_unix_ms`).
pub async fn write(store: &Store, claim: &Claim, record: &Record) -> Result<(), StoreError> {
    let body = serde_json::to_vec(record).unwrap_or_default();
    store
        .overwrite(
            &claim_key(store, &claim.id, claim.generation),
            Bytes::from(body),
        )
        .await
}

/// Asks the owner of generation `generation` to cancel.
pub async fn request_cancel(
    store: &Store,
    id: &TableId,
    generation: u64,
) -> Result<(), StoreError> {
    store
        .overwrite(
            &store.job_dir(id).child(format!("cancel-g{generation}")),
            Bytes::from_static(b"cancel"),
        )
        .await
}

/// Tells the owner that clients here wait for the job.
pub async fn note_interest(store: &Store, id: &TableId) -> Result<(), StoreError> {
    store
        .overwrite(
            &store.job_dir(id).child("interest"),
            Bytes::from(now_ms().to_string()),
        )
        .await
}

/// Removes `id`'s job folder (after its table is stored).
pub async fn clear(store: &Store, id: &TableId) -> Result<(), StoreError> {
    for m in store.list(&store.job_dir(id)).await? {
        store.remove(&m.location).await?;
    }
    Ok(())
}

/// The lease's renewal period: a third of it (so two renewals may fail before it expires),
/// between 50 ms and 5 s.
pub fn renew_every(lease: Duration) -> Duration {
    (lease / 3).clamp(Duration::from_millis(50), Duration::from_secs(5))
}

/// How often a follower reads the record: a fifth of the lease, between 50 ms and 2 s.
pub fn poll_every(lease: Duration) -> Duration {
    (lease / 5).clamp(Duration::from_millis(50), Duration::from_secs(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key() -> TableKey {
        glory_format::synthetic::key(3, 4, glory_format::Precision::F32)
    }

    fn record(id: &TableId, generation: u64, lease_ms: u64, owner: &str) -> Record {
        Record {
            id: id.to_string(),
            generation,
            owner: owner.into(),
            state: "running".into(),
            fraction: 0.0,
            eta_seconds: 1.0,
            estimated_seconds: 1.0,
            error: None,
            expires_unix_ms: now_ms() + lease_ms,
            updated_unix_ms: now_ms(),
            key: key(),
        }
    }

    /// On a local directory: one of many racers owns the claim, the others see it live; after it
    /// expires, exactly one takes it over with the next generation, and the old owner sees that.
    #[tokio::test(flavor = "multi_thread", worker_threads = 4)]
    async fn one_owner_among_racers_and_one_after_expiry_on_a_local_store() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path().to_str().unwrap()).unwrap();
        assert!(store.conditional_create_honoured().await.unwrap());
        one_owner_then_one_taker(&store).await;
    }

    /// The same rules on any store (also run against SeaweedFS by the deploy tests).
    pub async fn one_owner_then_one_taker(store: &Store) {
        let id = key().id();
        let mut tasks = Vec::new();
        for i in 0..16 {
            let store = store.clone();
            let id = id.clone();
            tasks.push(tokio::spawn(async move {
                acquire(&store, &id, |g| record(&id, g, 300, &format!("r{i}")))
                    .await
                    .unwrap()
            }));
        }
        let mut owners = 0;
        for t in tasks {
            match t.await.unwrap() {
                Acquired::Owned(c) => {
                    owners += 1;
                    assert_eq!(c.generation, 1);
                }
                Acquired::Live(r) => assert_eq!(r.generation, 1),
                Acquired::Done => panic!("no table was stored"),
            }
        }
        assert_eq!(owners, 1, "exactly one racer owns generation 1");
        tokio::time::sleep(Duration::from_millis(350)).await;
        let mut tasks = Vec::new();
        for i in 0..8 {
            let store = store.clone();
            let id = id.clone();
            tasks.push(tokio::spawn(async move {
                acquire(&store, &id, |g| record(&id, g, 60_000, &format!("t{i}")))
                    .await
                    .unwrap()
            }));
        }
        let mut takers = 0;
        for t in tasks {
            if let Acquired::Owned(c) = t.await.unwrap() {
                takers += 1;
                assert_eq!(c.generation, 2);
            }
        }
        assert_eq!(
            takers, 1,
            "exactly one replica takes the expired claim over"
        );
        assert_eq!(scan(store, &id).await.unwrap().latest, Some(2));
        // Cancel and interest marks are seen; clearing removes everything.
        request_cancel(store, &id, 2).await.unwrap();
        note_interest(store, &id).await.unwrap();
        let f = scan(store, &id).await.unwrap();
        assert_eq!(f.cancelled, vec![2]);
        assert!(f.interest.is_some());
        clear(store, &id).await.unwrap();
        assert!(latest(store, &id).await.unwrap().is_none());
    }
}
