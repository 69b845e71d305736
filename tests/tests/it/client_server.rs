//! The table client (`glory_client::{remote, cache, tables}`) against a real `glory-server` with
//! the real table builder, on loopback: fetches by parameters and by id, the 202 → job → table
//! path, a full pool's 503 with Retry-After, timeouts, the offline mode, a corrupted cache entry.
//! (Eight `glory` processes sharing one cache directory: the CLI's tests.)
//!
//! Tables are cheap (monodisperse 1 µm droplets, three wavelengths, a few angles) so that the file
//! runs in seconds; the one slow table occupies the pool in the 503 test.

use std::sync::Mutex;
use std::time::{Duration, Instant};

use glory_client::{
    Event, Lookup, Origin, Progress, RemoteError, Server, ServerOptions, TableCache, Tables,
    TablesError,
};
use glory_tests::{TestServer, file_names as names, local, mono_spec as spec};

fn server(url: &str, tweak: impl FnOnce(&mut ServerOptions)) -> Server {
    let mut o = ServerOptions::default();
    tweak(&mut o);
    Server::new(url, o).unwrap()
}

/// Collects progress events.
#[derive(Default)]
struct Log(Mutex<Vec<Progress>>);

impl Log {
    fn push(&self, p: Progress) {
        self.0.lock().unwrap().push(p);
    }
    fn events(&self) -> Vec<Progress> {
        self.0.lock().unwrap().clone()
    }
}

fn json_of(body: &mut ureq::Body) -> serde_json::Value {
    serde_json::from_slice(&body.read_to_vec().unwrap()).unwrap()
}

#[test]
fn a_fetch_by_parameters_is_the_local_build_byte_for_byte_and_a_fetch_by_id_too() {
    let srv = TestServer::start(|_| {});
    let s = spec("450,550,650");
    let (id, bytes) = local(&s);
    let tables = Tables::offline().with_server(server(&srv.url, |_| {}));
    let got = tables.get(&s, &|_| {}).unwrap();
    assert_eq!(got.origin, Origin::Server);
    assert_eq!(got.table.id, id);
    assert_eq!(got.bytes, bytes);

    let by_id = tables.get_id(&id, &|_| {}).unwrap();
    assert_eq!(by_id.origin, Origin::Server);
    assert_eq!(by_id.bytes, bytes);
    assert_eq!(srv.metric("glory_tables_computed_total"), 1.0);

    // An id the server does not hold: its 404 problem, in one line.
    let other = glory_format::TableId::parse(&"0".repeat(64)).unwrap();
    let e = tables.get_id(&other, &|_| {}).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(&e, TablesError::Remote(r) if matches!(**r, RemoteError::Problem { status: 404, .. })),
        "{msg}"
    );
    assert_eq!(msg.lines().count(), 1);
    assert!(
        msg.contains("404") && msg.contains(&"0".repeat(64)),
        "{msg}"
    );
}

#[test]
fn a_long_computation_is_followed_from_202_through_its_job_to_the_table() {
    // Every computation answers 202 with a job.
    let srv = TestServer::start(|c| c.inline_seconds = 0.0);
    let s = spec("400:700:3");
    let (id, bytes) = local(&s);
    let log = Log::default();
    let got = Tables::offline()
        .with_server(server(&srv.url, |_| {}))
        .get(&s, &|p| log.push(p))
        .unwrap();
    assert_eq!((got.table.id.clone(), got.bytes), (id, bytes));
    let jobs: Vec<_> = log
        .events()
        .into_iter()
        .filter_map(|p| match p {
            Progress::Server(Event::Job {
                state, fraction, ..
            }) => Some((state, fraction)),
            _ => None,
        })
        .collect();
    assert!(!jobs.is_empty(), "no job was polled: {:?}", log.events());
    assert!(jobs.iter().all(|(_, f)| (0.0..=1.0).contains(f)));
    assert_eq!(jobs.last().unwrap().0, "done");
}

#[test]
fn a_full_pool_answers_503_with_retry_after_and_the_client_waits_and_succeeds() {
    // One worker, no queue: while one table computes, a request for another is refused.
    let srv = TestServer::start(|c| {
        c.workers = 1;
        c.max_queue = 0;
        c.inline_seconds = 0.0;
    });
    // The slow table: 6 µm droplets at five wavelengths (about a second of work on an idle core;
    // it only has to outlast the next request).
    let slow = serde_json::json!({
        "distribution": "gamma:reff_um=6,veff=0.1",
        "wavelengths_nm": "400:700:5",
        "angles_deg": "175:180:11",
        "index": "water",
    });
    let mut r = ureq::post(format!("{}/v1/luts", srv.url))
        .content_type("application/json")
        .send(&serde_json::to_vec(&slow).unwrap()[..])
        .unwrap();
    assert_eq!(r.status(), 202);
    let job = json_of(r.body_mut());
    let job_url = format!("{}{}", srv.url, job["job"].as_str().unwrap());

    // The pool is full: the server itself says 503 with Retry-After (checked without the client).
    let s = spec("450,550,650");
    let (id, bytes) = local(&s);
    let mut busy = ureq::post(format!("{}/v1/luts", srv.url))
        .config()
        .http_status_as_error(false)
        .build()
        .content_type("application/json")
        .send(
            &serde_json::to_vec(&serde_json::json!({
                "distribution": "mono:r_um=1", "wavelengths_nm": "450,550,650",
                "angles_deg": "170:180:5", "index": "water"
            }))
            .unwrap()[..],
        )
        .unwrap();
    let state = json_of(ureq::get(&job_url).call().unwrap().body_mut());
    assert_ne!(
        state["state"], "done",
        "the slow table finished too soon for this test"
    );
    assert_eq!(busy.status(), 503);
    let retry_after: u64 = busy.headers()["retry-after"]
        .to_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!(retry_after >= 1);
    let _ = busy.body_mut().read_to_string();

    // The client retries, honouring Retry-After, and gets the table once the worker is free.
    let log = Log::default();
    let started = Instant::now();
    let got = Tables::offline()
        .with_server(server(&srv.url, |o| o.max_tries = 30))
        .get(&s, &|p| log.push(p))
        .unwrap();
    assert_eq!((got.table.id.clone(), got.bytes), (id, bytes));
    let waits: Vec<(Duration, String)> = log
        .events()
        .into_iter()
        .filter_map(|p| match p {
            Progress::Server(Event::Retrying { wait, reason, .. }) => Some((wait, reason)),
            _ => None,
        })
        .collect();
    assert!(!waits.is_empty(), "never retried: {:?}", log.events());
    for (wait, reason) in &waits {
        assert!(reason.starts_with("503"), "{reason}");
        // At least one second (the smallest Retry-After), and the jitter adds at most a fifth.
        assert!(*wait >= Duration::from_secs(1), "{wait:?}");
    }
    let waited: Duration = waits.iter().map(|w| w.0).sum();
    assert!(started.elapsed() >= waited);
    // The direct request and each of the client's refused tries.
    let refused = srv.metric("glory_refusals_total{reason=\"pool_full\"}");
    assert!(refused >= 1.0 + waits.len() as f64, "{refused}");
}

#[test]
fn a_server_that_never_answers_times_out_with_a_clear_error_and_a_closed_port_is_unreachable() {
    // A real socket that accepts and then says nothing.
    let silent = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = silent.local_addr().unwrap();
    let held = std::thread::spawn(move || {
        let conns: Vec<_> = silent.incoming().take(1).collect();
        std::thread::sleep(Duration::from_secs(3));
        drop(conns);
    });
    let s = spec("450,550,650");
    let p = glory_request::prepare(&s).unwrap();
    let started = Instant::now();
    let e = server(&format!("http://{addr}"), |o| {
        o.request_timeout = Duration::from_millis(300);
    })
    .fetch_key(&p.key, &p.id, &|_| {})
    .unwrap_err();
    assert!(started.elapsed() < Duration::from_secs(2), "{e}");
    assert!(matches!(e, RemoteError::Timeout { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("no answer in time") && msg.contains(&addr.to_string()),
        "{msg}"
    );
    held.join().unwrap();

    // Nothing listens on a port just freed: every try fails to connect, with backoff between.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let log = Log::default();
    let e = server(&format!("http://127.0.0.1:{port}"), |o| {
        o.max_tries = 3;
        o.backoff_base = Duration::from_millis(20);
    })
    .fetch_key(&p.key, &p.id, &|e| log.push(Progress::Server(e)))
    .unwrap_err();
    assert!(
        matches!(e, RemoteError::Unreachable { tries: 3, .. }),
        "{e}"
    );
    assert!(e.to_string().starts_with("cannot reach the server"), "{e}");
    assert_eq!(log.events().len(), 2, "{:?}", log.events());
}

#[test]
fn a_refusal_is_one_line_naming_the_problem() {
    // A compute budget below any table: 422 over-budget.
    let srv = TestServer::start(|c| c.compute_budget = 1.0);
    let e = Tables::offline()
        .with_server(server(&srv.url, |_| {}))
        .get(&spec("450,550,650"), &|_| {})
        .unwrap_err();
    let msg = e.to_string();
    assert_eq!(msg.lines().count(), 1);
    assert!(msg.contains("422") && msg.contains("limit"), "{msg}");
}

#[test]
fn offline_mode_builds_here_and_the_cache_serves_it_next() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec("450,550,650");
    let (id, bytes) = local(&s);
    let tables = Tables::offline().with_cache(TableCache::open(dir.path()).unwrap());
    let log = Log::default();
    let first = tables.get(&s, &|p| log.push(p)).unwrap();
    assert_eq!(first.origin, Origin::Built);
    assert_eq!(first.bytes, bytes);
    assert!(
        log.events()
            .iter()
            .any(|p| matches!(p, Progress::Building { .. }))
    );
    let again = tables.get(&s, &|_| {}).unwrap();
    assert_eq!(again.origin, Origin::Cache);
    assert_eq!(again.bytes, bytes);
    assert_eq!(names(dir.path()), vec![format!("{id}.glorylut")]);
    // By id: the cache has it; another id is unavailable offline.
    assert_eq!(tables.get_id(&id, &|_| {}).unwrap().origin, Origin::Cache);
    let other = glory_format::TableId::parse(&"1".repeat(64)).unwrap();
    assert!(matches!(
        tables.get_id(&other, &|_| {}),
        Err(TablesError::Unavailable(_))
    ));
}

#[test]
fn a_corrupted_cache_entry_is_detected_removed_and_replaced() {
    let srv = TestServer::start(|_| {});
    let dir = tempfile::tempdir().unwrap();
    let cache = TableCache::open(dir.path()).unwrap();
    let s = spec("450,550,650");
    let (id, bytes) = local(&s);
    let with_server = Tables::offline()
        .with_cache(cache.clone())
        .with_server(server(&srv.url, |_| {}));
    assert_eq!(with_server.get(&s, &|_| {}).unwrap().origin, Origin::Server);

    for (tables, origin) in [
        (with_server, Origin::Server),
        (Tables::offline().with_cache(cache.clone()), Origin::Built),
    ] {
        // One flipped bit in the compressed body.
        let path = cache.path_of(&id);
        let mut b = std::fs::read(&path).unwrap();
        let k = b.len() / 2;
        b[k] ^= 0x01;
        std::fs::write(&path, &b).unwrap();
        let log = Log::default();
        let got = tables.get(&s, &|p| log.push(p)).unwrap();
        assert_eq!(got.origin, origin);
        assert_eq!(got.bytes, bytes, "a corrupt entry was returned");
        let notes: Vec<_> = log
            .events()
            .into_iter()
            .filter_map(|p| match p {
                Progress::Note(n) => Some(n),
                _ => None,
            })
            .collect();
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(
            notes[0].contains("corrupt") && notes[0].contains("checksum"),
            "{notes:?}"
        );
        // The entry is whole again.
        assert!(matches!(cache.get(&id).unwrap(), Lookup::Hit { .. }));
        assert_eq!(std::fs::read(&path).unwrap(), bytes);
    }
}
