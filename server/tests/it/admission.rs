//! The admission policy on every route that can start a computation: with a bearer token
//! configured, anonymous picture requests compute nothing beyond what `--anonymous` allows, and
//! every client has a budget of estimated compute-seconds (429 with `Retry-After` past it).
//! Synthetic tables whose computations sleep at most 200 ms, whatever their estimate, so that
//! nothing outlives the test.

use std::sync::Arc;
use std::time::Duration;

use crate::support::{TestServer, problem};
use glory_server::config::AnonymousMode;
use glory_tests::SyntheticSource;
use serde_json::{Value, json};

const TOKEN: &str = "a-long-random-token";

fn source(seconds_per_unit: f64) -> Arc<SyntheticSource> {
    Arc::new(SyntheticSource {
        seconds_per_unit,
        max_sleep: Duration::from_millis(200),
    })
}

/// The picture of the load that filled the pool: 32 × 24, 120°, large droplets, one `veff` per
/// request so that every request needs a table of its own.
fn picture(i: usize) -> String {
    format!(
        "/v1/render.png?width=32&height=24&fov_deg=120\
         &distribution=gamma%3Areff_um%3D40%2Cveff%3D0.{}",
        200 + i * 5
    )
}

/// A table small enough for any budget: one wavelength, 11 angles.
fn tiny_body() -> Value {
    json!({"distribution": "gamma:reff_um=10,veff=0.1", "wavelengths_nm": "550",
           "angles_deg": "170:180:11", "precision": "f32"})
}

/// Nineteen anonymous GETs of pictures whose tables are not cached, under a token: each is
/// refused with 401 before anything is queued, and an authorised POST then finds the pool free.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn anonymous_pictures_under_a_token_do_not_fill_the_pool() {
    let dir = tempfile::tempdir().unwrap();
    // Each table is estimated at about 2500 s: under the 3600 s limit of one table.
    let s = TestServer::start_with_source(dir.path(), source(2e-5), |c| {
        c.auth_token = Some(TOKEN.into());
        c.workers = 2;
        c.max_queue = 16;
    })
    .await;
    for i in 0..19 {
        let r = s.client.get(s.url(&picture(i))).send().await.unwrap();
        assert_eq!(
            r.headers()["www-authenticate"],
            "Bearer realm=\"glory\"",
            "{i}"
        );
        let p = problem(r, 401).await;
        assert_eq!(p["type"], "urn:glory:problem:unauthorized");
        assert_eq!(p["instance"], "/v1/render.png");
        assert_eq!(p["unit"], "seconds", "{p}");
        assert!(p["estimate"].as_f64().unwrap() > p["limit"].as_f64().unwrap());
    }
    assert_eq!(s.metric("glory_compute_queue_depth").await, 0.0);
    assert_eq!(s.metric("glory_compute_running").await, 0.0);
    assert_eq!(
        s.metric("glory_refusals_total{reason=\"unauthorized\"}")
            .await,
        19.0
    );
    assert_eq!(s.state.jobs().pending(), 0);

    // The same picture with the token computes its table (503 while it is computed, a job).
    let r = s
        .client
        .get(s.url(&picture(0)))
        .bearer_auth(TOKEN)
        .send()
        .await
        .unwrap();
    let p = problem(r, 503).await;
    assert_eq!(p["type"], "urn:glory:problem:computing");
    // An authorised POST is not refused as busy.
    let r = s
        .client
        .post(s.url("/v1/luts"))
        .bearer_auth(TOKEN)
        .json(&tiny_body())
        .send()
        .await
        .unwrap();
    assert!(matches!(r.status().as_u16(), 200 | 202), "{}", r.status());

    // Once computed, the picture is anonymous's too: cached pictures are public.
    let url = s.url(&picture(0));
    let mut status = 0;
    for _ in 0..100 {
        status = s.client.get(&url).send().await.unwrap().status().as_u16();
        if status == 200 {
            break;
        }
        assert_eq!(status, 503, "an anonymous request joins the running job");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_eq!(status, 200);
    s.stop().await;
}

/// `--anonymous preview` (the default with a token) computes small tables for anyone;
/// `cached` computes nothing without the token.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn anonymous_modes_preview_and_cached() {
    let dir = tempfile::tempdir().unwrap();
    // The small picture's tables at 5e-7 s per unit: the ring slice about 0.03 s and the coarse
    // whole sphere of its multiple scattering about 0.9 s, each under the 2 s preview limit.
    let s = TestServer::start_with_source(dir.path(), source(5e-7), |c| {
        c.auth_token = Some(TOKEN.into());
        c.inline_seconds = 5.0;
    })
    .await;
    let small = "/v1/render.png?width=16&height=12&fov_deg=2&wavelengths_nm=450,550,650";
    let r = s.client.get(s.url(small)).send().await.unwrap();
    assert_eq!(r.status(), 200, "{:?}", r.text().await);
    s.stop().await;

    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start_with_source(dir.path(), source(5e-7), |c| {
        c.auth_token = Some(TOKEN.into());
        c.anonymous = Some(AnonymousMode::Cached);
        c.inline_seconds = 5.0;
    })
    .await;
    let p = problem(s.client.get(s.url(small)).send().await.unwrap(), 401).await;
    assert!(p["detail"].as_str().unwrap().contains("cached"), "{p}");
    let r = s
        .client
        .get(s.url(small))
        .bearer_auth(TOKEN)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let r = s.client.get(s.url(small)).send().await.unwrap();
    assert_eq!(
        r.status(),
        200,
        "a cached picture is served without the token"
    );
    s.stop().await;
}

/// Without a token every client is anonymous, and each has its own budget of estimated
/// compute-seconds: past it, 429 with `Retry-After`, on POST and on the picture route alike;
/// another client (another address, through a trusted proxy) still computes.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn each_client_has_a_compute_budget() {
    let dir = tempfile::tempdir().unwrap();
    // The tiny table: 11 000 units × 1e-3 s = 11 s estimated; a budget of 25 s per hour holds
    // two of them.
    let s = TestServer::start_with_source(dir.path(), source(1e-3), |c| {
        c.client_budget_seconds = 25.0;
        c.budget_window_s = 3600.0;
        c.trust_forwarded_for = true;
    })
    .await;
    let post = |body: Value, from: &'static str| {
        s.client
            .post(s.url("/v1/luts"))
            .header("x-forwarded-for", from)
            .json(&body)
            .send()
    };
    let mut body = tiny_body();
    for t in [10, 11] {
        body["temperature_c"] = json!(t);
        assert_eq!(post(body.clone(), "192.0.2.1").await.unwrap().status(), 202);
    }
    body["temperature_c"] = json!(12);
    let r = post(body.clone(), "192.0.2.1").await.unwrap();
    let retry: u64 = r.headers()["retry-after"]
        .to_str()
        .unwrap()
        .parse()
        .unwrap();
    // 11 − 3 = 8 s missing at 25 s per 3600 s: 1152 s.
    assert!((1100..=1200).contains(&retry), "{retry}");
    let p = problem(r, 429).await;
    assert_eq!(p["type"], "urn:glory:problem:rate-limited");
    assert_eq!(
        (p["estimate"].as_f64(), p["limit"].as_f64()),
        (Some(11.0), Some(25.0))
    );
    // The picture route spends the same budget.
    let pic = "/v1/render.png?width=16&height=12&fov_deg=2&wavelengths_nm=450,550,650";
    let r = s
        .client
        .get(s.url(pic))
        .header("x-forwarded-for", "192.0.2.1")
        .send()
        .await
        .unwrap();
    assert_eq!(
        problem(r, 429).await["type"],
        "urn:glory:problem:rate-limited"
    );
    // Joining or reading what exists is free: the first table again is not refused.
    body["temperature_c"] = json!(10);
    assert_ne!(post(body.clone(), "192.0.2.1").await.unwrap().status(), 429);
    // Another client has its own budget.
    body["temperature_c"] = json!(12);
    assert_eq!(post(body.clone(), "192.0.2.2").await.unwrap().status(), 202);
    assert_eq!(
        s.metric("glory_refusals_total{reason=\"client_budget\"}")
            .await,
        2.0
    );
    s.stop().await;
}
