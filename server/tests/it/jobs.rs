//! Jobs: cancellation (`DELETE /v1/jobs/{id}`, and a job nobody asks about after the grace
//! period) stops the real builder, and the token guards it; two servers on one local store share
//! one computation and answer for each other's jobs.

use std::sync::Arc;
use std::time::{Duration, Instant};

use glory_server::lut_source::LutSource;
use serde_json::{Value, json};

use crate::support::{TestServer, problem};

/// A real table that takes tens of seconds on this machine (41 wavelengths, r_eff = 10 µm, 301
/// angles): cancelled long before it could finish.
fn heavy() -> Value {
    json!({
        "distribution": "gamma:reff_um=10,veff=0.1",
        "wavelengths_nm": "380:780:41",
        "angles_deg": "150:180:301",
        "index": "water",
        "tolerance": 1e-3,
    })
}

async fn start(
    store: &std::path::Path,
    tweak: impl FnOnce(&mut glory_server::Config),
) -> TestServer {
    TestServer::start_with_source(store, Arc::new(LutSource), |c| {
        c.inline_seconds = 0.0;
        c.auth_token = None;
        tweak(c)
    })
    .await
}

/// Waits until `cond` holds for `sample` on `s`.
async fn wait_for(s: &TestServer, sample: &str, cond: impl Fn(f64) -> bool, within: Duration) {
    let t = Instant::now();
    loop {
        let v = s.metric(sample).await;
        if cond(v) {
            return;
        }
        assert!(t.elapsed() < within, "{sample} stuck at {v}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

async fn job_state(s: &TestServer, job: &str) -> Value {
    s.client
        .get(s.url(job))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn delete_cancels_a_running_job_and_the_builder_stops() {
    let dir = tempfile::tempdir().unwrap();
    let s = start(dir.path(), |c| c.auth_token = Some("tok".into())).await;
    let r = s
        .client
        .post(s.url("/v1/luts"))
        .bearer_auth("tok")
        .json(&heavy())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let job = r.headers()["location"].to_str().unwrap().to_string();
    wait_for(
        &s,
        "glory_compute_running",
        |v| v == 1.0,
        Duration::from_secs(30),
    )
    .await;
    // Whoever may start a job may cancel it: not without the token.
    problem(s.client.delete(s.url(&job)).send().await.unwrap(), 401).await;
    let r = s
        .client
        .delete(s.url(&job))
        .bearer_auth("tok")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["cancel_requested"], true);
    // The builder stops at its next progress report: the worker is free long before the table
    // could have been built, and no table was made.
    wait_for(
        &s,
        "glory_compute_running",
        |v| v == 0.0,
        Duration::from_secs(15),
    )
    .await;
    assert_eq!(s.metric("glory_tables_computed_total").await, 0.0);
    assert_eq!(s.metric("glory_jobs_cancelled_total").await, 1.0);
    let v = job_state(&s, &job).await;
    assert_eq!(v["state"], "cancelled", "{v}");
    assert!(v["error"].as_str().unwrap().contains("DELETE"), "{v}");
    // A finished job cannot be cancelled again; an unknown one is 404.
    problem(
        s.client
            .delete(s.url(&job))
            .bearer_auth("tok")
            .send()
            .await
            .unwrap(),
        409,
    )
    .await;
    let unknown = format!("/v1/jobs/{}", "0".repeat(64));
    problem(
        s.client
            .delete(s.url(&unknown))
            .bearer_auth("tok")
            .send()
            .await
            .unwrap(),
        404,
    )
    .await;
    // Nothing was stored, and asking again starts it again.
    assert!(std::fs::read_dir(dir.path().join("luts")).map_or(true, |d| d.count() == 0));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_job_nobody_asks_about_is_cancelled_after_the_grace_period() {
    let dir = tempfile::tempdir().unwrap();
    let s = start(dir.path(), |c| c.job_grace_s = 1.0).await;
    let r = s.post(&heavy(), None).await;
    assert_eq!(r.status(), 202);
    let job = r.headers()["location"].to_str().unwrap().to_string();
    wait_for(
        &s,
        "glory_compute_running",
        |v| v == 1.0,
        Duration::from_secs(30),
    )
    .await;
    // Polled: it goes on past the grace period.
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(3) {
        let v = job_state(&s, &job).await;
        assert_eq!(v["state"], "running", "{v}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    // Nobody asks any more: cancelled, and the builder stops.
    wait_for(
        &s,
        "glory_jobs_cancelled_total",
        |v| v == 1.0,
        Duration::from_secs(15),
    )
    .await;
    wait_for(
        &s,
        "glory_compute_running",
        |v| v == 0.0,
        Duration::from_secs(15),
    )
    .await;
    let v = job_state(&s, &job).await;
    assert_eq!(v["state"], "cancelled", "{v}");
    assert_eq!(s.metric("glory_tables_computed_total").await, 0.0);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn two_servers_on_one_directory_share_a_computation_and_answer_for_its_job() {
    let dir = tempfile::tempdir().unwrap();
    let a = start(dir.path(), |_| {}).await;
    let b = start(dir.path(), |_| {}).await;
    let body = json!({
        "distribution": "gamma:reff_um=5,veff=0.05",
        "wavelengths_nm": "500:600:21",
        "angles_deg": "170:180:21",
        "index": "water",
    });
    let r = a.post(&body, None).await;
    assert_eq!(r.status(), 202);
    let job = r.headers()["location"].to_str().unwrap().to_string();
    // B knows A's job at once (its record is in the store), and its POST joins it.
    let v = job_state(&b, &job).await;
    assert!(
        matches!(v["state"].as_str(), Some("queued" | "running")),
        "{v}"
    );
    let r = b.post(&body, None).await;
    assert_eq!(r.status(), 202);
    let t = Instant::now();
    loop {
        let v = job_state(&b, &job).await;
        if v["state"] == "done" {
            break;
        }
        assert!(t.elapsed() < Duration::from_secs(60), "{v}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let total = a.metric("glory_tables_computed_total").await
        + b.metric("glory_tables_computed_total").await;
    assert_eq!(total, 1.0, "one computation for the two servers");
    assert_eq!(b.metric("glory_jobs_followed_total").await, 1.0);
    assert_eq!(
        a.metric("glory_store_conditional_create").await,
        1.0,
        "a local directory honours conditional creates"
    );
    a.stop().await;
    b.stop().await;
}

/// Two heavy jobs at once both make progress: the second does not sit at fraction 0 while the
/// first runs (each job's table is built two wavelengths at a time, and the builder's pool takes
/// the other job's work between groups).
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_second_concurrent_job_makes_progress_too() {
    let dir = tempfile::tempdir().unwrap();
    let s = start(dir.path(), |c| c.workers = 2).await;
    let mut second = heavy();
    second["wavelengths_nm"] = json!("381:781:41");
    let mut jobs = Vec::new();
    for body in [heavy(), second] {
        let r = s.post(&body, None).await;
        assert_eq!(r.status(), 202);
        jobs.push(r.headers()["location"].to_str().unwrap().to_string());
    }
    wait_for(
        &s,
        "glory_compute_running",
        |v| v == 2.0,
        Duration::from_secs(30),
    )
    .await;
    let t = Instant::now();
    let mut moved = [false, false];
    while !(moved[0] && moved[1]) {
        for (i, job) in jobs.iter().enumerate() {
            let v = job_state(&s, job).await;
            let f = v["fraction"].as_f64().unwrap();
            assert!(v["eta_seconds"].as_f64().unwrap() > 0.0, "{v}");
            moved[i] |= f > 0.0;
        }
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "a job sat at fraction 0: {moved:?}"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    for job in &jobs {
        let r = s.client.delete(s.url(job)).send().await.unwrap();
        assert_eq!(r.status(), 202);
    }
    wait_for(
        &s,
        "glory_compute_running",
        |v| v == 0.0,
        Duration::from_secs(30),
    )
    .await;
    s.stop().await;
}
