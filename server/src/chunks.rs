//! Big tables split into wavelength chunks, computed by whichever replicas have free workers.
//!
//! A table estimated to take longer than `--chunk-s` (from a source whose wavelengths are
//! computed independently, [`TableSource::splits_by_wavelength`]) is not computed by its owner
//! alone. The owner writes a **chunk plan**, `<prefix>/chunkplans/<id>.json`: the keys of its
//! chunks, each the table's key restricted to `--chunk-wavelengths` consecutive wavelengths at
//! f64 precision. A chunk is a table of its own (its own id, stored in `luts/`), so it is claimed,
//! computed, followed and taken over by the same machinery as any table (`jobs.rs`,
//! `claims.rs`): every replica's **scout** ([`scout`]) lists the plans once a second while it has
//! a free worker, and starts the first chunk that is neither stored nor claimed. The owner
//! waits until every chunk is stored, then **assembles** the table: the chunks' arrays in order
//! ([`assemble`]), encoded at the table's precision — bit for bit the table one replica builds,
//! since the builder integrates each wavelength on its own and a chunk holds its numbers at f64
//! (the test `a_chunked_table_equals_the_unchunked_one`). Then it removes the plan and the chunks.
//!
//! If the owner dies, its claim expires and another replica takes the table over: the plan is
//! written again (the same), the chunks stored already are used, and the rest are computed.
//!
//! [`TableSource::splits_by_wavelength`]: crate::TableSource::splits_by_wavelength

use std::collections::{HashMap, HashSet};
use std::time::{Duration, Instant};

use bytes::Bytes;
use glory_format::{Precision, Table, TableId, TableKey};
use serde::{Deserialize, Serialize};

use crate::AppState;
use crate::claims;

/// A chunk plan: the table's id and its chunks' keys.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Plan {
    pub id: String,
    pub chunks: Vec<TableKey>,
}

/// The keys of `key`'s chunks of `per_chunk` wavelengths (the last may hold fewer).
pub fn chunk_keys(key: &TableKey, per_chunk: usize) -> Vec<TableKey> {
    let per_chunk = per_chunk.max(1);
    key.wavelengths_nm
        .chunks(per_chunk)
        .map(|w| TableKey {
            wavelengths_nm: w.to_vec(),
            precision: Precision::F64,
            ..key.clone()
        })
        .collect()
}

/// The table of `key` from its chunks' tables, in order.
pub fn assemble(key: &TableKey, parts: &[Table]) -> Table {
    let cat =
        |f: fn(&Table) -> &Vec<f64>| parts.iter().flat_map(|t| f(t).iter().copied()).collect();
    Table {
        key: key.clone(),
        id: key.id(),
        wavelengths_nm: cat(|t| &t.wavelengths_nm),
        angles_deg: key.angles_deg.clone(),
        cext_um2: cat(|t| &t.cext_um2),
        csca_um2: cat(|t| &t.csca_um2),
        cabs_um2: cat(|t| &t.cabs_um2),
        ssa: cat(|t| &t.ssa),
        g: cat(|t| &t.g),
        cback_um2_sr: cat(|t| &t.cback_um2_sr),
        p11: cat(|t| &t.p11),
        dolp: cat(|t| &t.dolp),
        moments: parts[0].moments,
        tolerance: key.tolerance,
        error_estimate: parts.iter().map(|t| t.error_estimate).fold(0.0, f64::max),
        precision: key.precision,
    }
}

fn plan_key(state: &AppState, id: &TableId) -> object_store::path::Path {
    state.store().chunk_plans().child(format!("{id}.json"))
}

/// Writes the plan of `id`.
pub async fn write_plan(
    state: &AppState,
    id: &TableId,
    plan: &Plan,
) -> Result<(), crate::StoreError> {
    let body = serde_json::to_vec(plan).unwrap_or_default();
    state
        .store()
        .overwrite(&plan_key(state, id), Bytes::from(body))
        .await
}

/// Removes the plan of `id`.
pub async fn remove_plan(state: &AppState, id: &TableId) {
    let _ = state.store().remove(&plan_key(state, id)).await;
}

/// The prepared key of a chunk (as this replica's source prepares it).
pub fn prepare(state: &AppState, key: &TableKey) -> Option<crate::CostedKey> {
    let body = glory_request::key_body(key);
    let spec = glory_request::TableSpec::from_body(&body).ok()?;
    let p = state.source().prepare(&spec).ok()?;
    (p.id == key.id()).then_some(p)
}

/// Waits for a chunk started here; if it was stored after its plan was removed (the table
/// assembled meanwhile from a copy computed elsewhere), removes it, so that only tables stay in
/// the store. Stored before the plan's removal, it is the owner's to remove.
async fn remove_if_orphaned(
    state: AppState,
    flight: crate::jobs::Flight,
    plan: object_store::path::Path,
    id: TableId,
) {
    let stored = matches!(flight.wait().await, Ok(entry) if entry.stored);
    if stored && matches!(state.store().read(&plan).await, Ok(None)) {
        tracing::info!(table = %id, "removing a chunk stored after its table was assembled");
        let _ = state.store().delete(&id).await;
        let _ = claims::clear(state.store(), &id).await;
    }
}

/// Every second, and whenever a computation here finishes, while this replica has a free
/// worker: starts the first chunk of any plan in the store that is neither stored, nor computed
/// here, nor claimed by a live claim (one chunk at a time, so that a replica does not claim more
/// than it can compute now).
///
/// What it learnt stays in [`Seen`] between rounds, so that an idle replica's round costs one
/// listing of the plans rather than a read of each plan and two requests per chunk: a plan is
/// read once (it never changes while it exists), a chunk found stored is not looked at again
/// while its plan exists, and one found claimed not until its claim's next renewal is due.
pub async fn scout(state: AppState) {
    let mut seen = Seen::default();
    loop {
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_secs(1)) => {}
            _ = state.jobs().finished() => {}
        }
        if state.shutting_down() {
            return;
        }
        if state.jobs().free_workers() == 0 {
            continue;
        }
        let _ = take_one(&state, &mut seen).await;
    }
}

/// What a scout learnt in its earlier rounds.
#[derive(Default)]
pub struct Seen {
    /// Plans read, by their path in the store and modification time.
    plans: HashMap<object_store::path::Path, (i64, Plan)>,
    /// Chunks found stored (a chunk is removed only with its plan, after the assembly).
    stored: HashSet<TableId>,
    /// Chunks found claimed by a live claim, and when to look at them again.
    claimed: HashMap<TableId, Instant>,
}

impl Seen {
    /// Forgets plans no longer listed (and a plan written again since), with their chunks.
    fn keep_only(&mut self, listed: &[(object_store::path::Path, i64)]) {
        let before = self.plans.len();
        self.plans
            .retain(|path, (modified, _)| listed.iter().any(|(p, m)| p == path && m == modified));
        if self.plans.len() != before {
            let wanted: HashSet<TableId> = self
                .plans
                .values()
                .flat_map(|(_, plan)| plan.chunks.iter().map(TableKey::id))
                .collect();
            self.stored.retain(|id| wanted.contains(id));
            self.claimed.retain(|id, _| wanted.contains(id));
        }
    }
}

/// One round of [`scout`]: starts at most one chunk.
pub async fn take_one(state: &AppState, seen: &mut Seen) -> Result<(), crate::StoreError> {
    let store = state.store();
    let listed: Vec<(object_store::path::Path, i64)> = store
        .list(&store.chunk_plans())
        .await?
        .into_iter()
        .map(|m| (m.location, m.last_modified.timestamp_millis()))
        .collect();
    seen.keep_only(&listed);
    let recheck = claims::renew_every(state.jobs().lease());
    for (path, modified) in &listed {
        if !seen.plans.contains_key(path) {
            let Some(bytes) = store.read(path).await? else {
                continue;
            };
            let Ok(plan) = serde_json::from_slice::<Plan>(&bytes) else {
                continue;
            };
            seen.plans.insert(path.clone(), (*modified, plan));
        }
        let keys = seen.plans[path].1.chunks.clone();
        for key in &keys {
            let id = key.id();
            if seen.stored.contains(&id) || state.jobs().in_flight_any(&id) {
                continue;
            }
            if seen.claimed.get(&id).is_some_and(|t| Instant::now() < *t) {
                continue;
            }
            if store.exists(&id).await? {
                seen.stored.insert(id);
                continue;
            }
            if let Some(r) = claims::latest(store, &id).await?
                && r.is_live(claims::now_ms())
            {
                seen.claimed.insert(id, Instant::now() + recheck);
                continue;
            }
            // The plan may have gone since it was listed: its table assembled (and then its
            // chunks removed, so a chunk found missing above may be one removed) or cancelled.
            // The owner removes the plan before the chunks, so a plan still here now means the
            // chunk was not yet removed when it was found missing.
            if store.read(path).await?.is_none() {
                break;
            }
            let Some(prepared) = prepare(state, key) else {
                continue;
            };
            if let Ok(Ok(flight)) = state.jobs().join_or_start(state, prepared) {
                flight.job.mark_chunk();
                if flight.started_here {
                    tokio::spawn(remove_if_orphaned(state.clone(), flight, path.clone(), id));
                }
                return Ok(());
            }
        }
    }
    Ok(())
}
