//! The API over real HTTP on loopback, with the synthetic source.

use std::time::Duration;

use crate::support::{TestServer, cost, large_body, problem, small_body};
use glory_format::decode;
use serde_json::{Value, json};

const ZERO_DELAY: f64 = 1e-12;

#[tokio::test]
async fn post_then_get_by_id_with_etag_304_head_and_404() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;

    let r = s.post(&small_body(), None).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/vnd.glory.lut");
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let id = location.strip_prefix("/v1/luts/").unwrap().to_string();
    assert_eq!(id.len(), 64);
    assert_eq!(r.headers()["etag"].to_str().unwrap(), format!("\"{id}\""));
    let posted = r.bytes().await.unwrap();
    let table = decode(&posted).unwrap();
    assert_eq!(table.id.as_str(), id);
    assert_eq!(table.n_wavelengths(), 41);
    assert_eq!(table.n_angles(), 601);

    // GET: the same bytes, immutable.
    let r = s.client.get(s.url(&location)).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["etag"].to_str().unwrap(), format!("\"{id}\""));
    assert_eq!(
        r.headers()["cache-control"],
        "public, max-age=31536000, immutable"
    );
    assert_eq!(r.bytes().await.unwrap(), posted);

    // If-None-Match → 304, also in a list and weak.
    for inm in [
        format!("\"{id}\""),
        format!("\"x\", W/\"{id}\""),
        "*".into(),
    ] {
        let r = s
            .client
            .get(s.url(&location))
            .header("if-none-match", inm)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 304);
        assert_eq!(r.headers()["etag"].to_str().unwrap(), format!("\"{id}\""));
    }
    let r = s
        .client
        .get(s.url(&location))
        .header("if-none-match", "\"other\"")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);

    // HEAD: headers, no body.
    let r = s.client.head(s.url(&location)).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["etag"].to_str().unwrap(), format!("\"{id}\""));
    assert_eq!(r.headers()["content-length"], posted.len().to_string());
    assert!(r.bytes().await.unwrap().is_empty());

    // JSON view by content negotiation, on GET and POST.
    let r = s
        .client
        .get(s.url(&location))
        .header("accept", "application/json")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/json");
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["id"], id.as_str());
    assert_eq!(v["wavelengths_nm"].as_array().unwrap().len(), 41);
    assert_eq!(v["p11"].as_array().unwrap().len(), 41);
    assert_eq!(v["p11"][0].as_array().unwrap().len(), 601);
    assert_eq!(v["tolerance"], 1e-3);
    assert!(v["key"]["distribution"].is_object());
    let r = s.post(&small_body(), Some("application/json")).await;
    assert_eq!(r.status(), 200);
    let v2: Value = r.json().await.unwrap();
    assert_eq!(v, v2);

    // Unknown and malformed ids: 404 problems, whatever the id looks like.
    let unknown = "0".repeat(64);
    let p = problem(
        s.client
            .get(s.url(&format!("/v1/luts/{unknown}")))
            .send()
            .await
            .unwrap(),
        404,
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains(&unknown));
    for bad in [
        "abc",
        &"A".repeat(64),
        &"g".repeat(64),
        "..%2F..%2Fetc%2Fpasswd",
        &"0".repeat(65),
    ] {
        problem(
            s.client
                .get(s.url(&format!("/v1/luts/{bad}")))
                .send()
                .await
                .unwrap(),
            404,
        )
        .await;
    }
    // Unknown routes and methods are problems too.
    problem(s.client.get(s.url("/nope")).send().await.unwrap(), 404).await;
    let r = s.client.delete(s.url("/v1/luts")).send().await.unwrap();
    assert!(r.headers().contains_key("allow"));
    problem(r, 405).await;

    assert_eq!(s.metric("glory_tables_computed_total").await, 1.0);
    s.stop().await;
}

#[tokio::test]
async fn request_ids_are_echoed_or_made() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    let r = s
        .client
        .get(s.url("/healthz"))
        .header("x-request-id", "abc-123")
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["x-request-id"], "abc-123");
    let r = s.client.get(s.url("/healthz")).send().await.unwrap();
    let made = r.headers()["x-request-id"].to_str().unwrap();
    assert_eq!(made.len(), 36, "a UUID: {made}");
    s.stop().await;
}

#[tokio::test]
async fn a_long_table_is_a_job_that_reports_progress_and_ends_with_the_table() {
    let dir = tempfile::tempdir().unwrap();
    // large_body: 7.2e8 units × 2e-9 s = 1.44 s, over the 0.5 s inline limit.
    let s = TestServer::start(dir.path(), 2e-9, |c| c.inline_seconds = 0.5).await;
    let r = s.post(&large_body(), None).await;
    assert_eq!(r.status(), 202);
    let job_url = r.headers()["location"].to_str().unwrap().to_string();
    assert!(job_url.starts_with("/v1/jobs/"));
    let accepted: Value = r.json().await.unwrap();
    assert_eq!(accepted["job"], job_url.as_str());
    let id = accepted["id"].as_str().unwrap().to_string();
    assert!(matches!(
        accepted["state"].as_str(),
        Some("queued" | "running")
    ));

    // The same request again joins the job instead of starting another.
    let r = s.post(&large_body(), None).await;
    assert_eq!(r.status(), 202);
    let again: Value = r.json().await.unwrap();
    assert_eq!(again["job"], job_url.as_str());

    let mut saw_running = false;
    let mut last_fraction = 0.0;
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    let done = loop {
        let v: Value = s
            .client
            .get(s.url(&job_url))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        assert_eq!(v["id"], id.as_str());
        let f = v["fraction"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&f) && f >= last_fraction, "{v}");
        last_fraction = f;
        assert!(v["eta_seconds"].as_f64().unwrap() >= 0.0);
        match v["state"].as_str().unwrap() {
            "running" => saw_running = true,
            "done" => break v,
            "queued" => {}
            other => panic!("state {other}: {v}"),
        }
        assert!(std::time::Instant::now() < deadline, "job never finished");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert!(saw_running);
    assert_eq!(done["fraction"], 1.0);
    assert_eq!(done["eta_seconds"], 0.0);
    let table_url = done["table"].as_str().unwrap();
    assert_eq!(table_url, format!("/v1/luts/{id}"));
    let r = s.client.get(s.url(table_url)).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let t = decode(&r.bytes().await.unwrap()).unwrap();
    assert_eq!((t.n_wavelengths(), t.n_angles()), (401, 1801));

    // Now cached: a POST answers 200 at once.
    let r = s.post(&large_body(), None).await;
    assert_eq!(r.status(), 200);
    assert_eq!(s.metric("glory_tables_computed_total").await, 1.0);

    // Unknown jobs are 404 problems.
    problem(
        s.client
            .get(s.url("/v1/jobs/not-a-job"))
            .send()
            .await
            .unwrap(),
        404,
    )
    .await;
    s.stop().await;
}

#[tokio::test]
async fn fifty_identical_concurrent_posts_compute_once() {
    let dir = tempfile::tempdir().unwrap();
    // small_body: 2.46e7 units × 2e-8 s ≈ 0.5 s, inline.
    let s = TestServer::start(dir.path(), 2e-8, |c| c.workers = 4).await;
    let body = small_body();
    let mut tasks = Vec::new();
    for _ in 0..50 {
        let client = s.client.clone();
        let url = s.url("/v1/luts");
        let body = body.clone();
        tasks.push(tokio::spawn(async move {
            let r = client.post(url).json(&body).send().await.unwrap();
            let status = r.status().as_u16();
            let etag = r.headers()["etag"].to_str().unwrap().to_string();
            (status, etag, r.bytes().await.unwrap())
        }));
    }
    let mut results = Vec::new();
    for t in tasks {
        results.push(t.await.unwrap());
    }
    assert!(results.iter().all(|(status, _, _)| *status == 200));
    assert!(
        results
            .iter()
            .all(|r| r.1 == results[0].1 && r.2 == results[0].2)
    );
    let m = s.metrics().await;
    assert_eq!(
        crate::support::metric(&m, "glory_tables_computed_total"),
        1.0,
        "{m}"
    );
    assert_eq!(
        crate::support::metric(
            &m,
            "glory_http_requests_total{route=\"/v1/luts\",method=\"POST\",status=\"200\"}"
        ),
        50.0,
        "{m}"
    );
    s.stop().await;
}

#[tokio::test]
async fn bad_bodies_are_problems_that_point_at_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |c| c.body_limit_bytes = 1024).await;

    let with = |k: &str, v: Value| {
        let mut b = small_body();
        b[k] = v;
        b
    };
    let mut missing = small_body();
    missing.as_object_mut().unwrap().remove("distribution");
    let cases: Vec<(Value, &str)> = vec![
        (missing, "/distribution"),
        (with("tolerance", json!("tight")), "/tolerance"),
        (with("tolerance", json!(5.0)), "/tolerance"),
        (with("angles_deg", json!("0:200:3")), "/angles_deg"),
        (with("angles_deg", json!("10:0:3")), "/angles_deg"),
        (with("angles_deg", json!(true)), "/angles_deg"),
        (with("wavelengths_nm", json!("380:780")), "/wavelengths_nm"),
        (
            with("distribution", json!("gamma:reff_um=-1,veff=0.1")),
            "/distribution",
        ),
        (with("distribution", json!(7)), "/distribution"),
        (with("precision", json!("f16")), "/precision"),
        (with("index", json!({"re": "x"})), "/index/re"),
        (with("colour", json!(1)), "/colour"),
        (json!([1, 2]), ""),
    ];
    for (body, pointer) in cases {
        let p = problem(s.post(&body, None).await, 422).await;
        assert_eq!(p["pointer"], pointer, "{body} → {p}");
        assert!(p["detail"].is_string(), "{p}");
        if !pointer.is_empty() && pointer != "/colour" {
            assert!(p["allowed"].is_string(), "{body} → {p}");
        }
    }

    // Not JSON: 400.
    let r = s
        .client
        .post(s.url("/v1/luts"))
        .header("content-type", "application/json")
        .body("{not json")
        .send()
        .await
        .unwrap();
    let p = problem(r, 400).await;
    assert_eq!(p["pointer"], "");

    // Over the body limit: 413.
    let big = json!({"distribution": "x".repeat(2000)});
    let p = problem(s.post(&big, None).await, 413).await;
    assert_eq!(p["limit"], 1024.0);
    assert_eq!(s.metric("glory_tables_computed_total").await, 0.0);
    s.stop().await;
}

#[tokio::test]
async fn over_budget_is_422_with_estimate_and_limit_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |c| c.compute_budget = 1e8).await;
    let p = problem(s.post(&large_body(), None).await, 422).await;
    assert_eq!(p["estimate"], cost(401, 1801));
    assert_eq!(p["limit"], 1e8);
    assert_eq!(p["unit"], "cost units");
    // The small one fits.
    assert_eq!(s.post(&small_body(), None).await.status(), 200);
    let m = s.metrics().await;
    assert_eq!(
        crate::support::metric(&m, "glory_refusals_total{reason=\"over_budget\"}"),
        1.0
    );
    assert_eq!(
        crate::support::metric(&m, "glory_tables_computed_total"),
        1.0
    );
    s.stop().await;

    // And on seconds.
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), 1e-6, |c| c.compute_budget_seconds = 60.0).await;
    let p = problem(s.post(&large_body(), None).await, 422).await;
    assert_eq!(p["limit"], 60.0);
    assert_eq!(p["unit"], "seconds");
    s.stop().await;
}

#[tokio::test]
async fn a_full_pool_is_503_with_retry_after() {
    let dir = tempfile::tempdir().unwrap();
    // large_body: 7.2e8 × 3e-9 = 2.2 s, a job; one worker, no queue.
    let s = TestServer::start(dir.path(), 3e-9, |c| {
        c.workers = 1;
        c.max_queue = 0;
        c.inline_seconds = 0.1;
        // No places kept for small tables (small_body is one).
        c.reserved_workers = 0;
    })
    .await;
    assert_eq!(s.post(&large_body(), None).await.status(), 202);
    // A different table has nowhere to go.
    let r = s.post(&small_body(), None).await;
    let retry: u64 = r.headers()["retry-after"]
        .to_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!((1..=3600).contains(&retry));
    problem(r, 503).await;
    // The same table joins the running job.
    assert_eq!(s.post(&large_body(), None).await.status(), 202);
    assert_eq!(
        s.metric("glory_refusals_total{reason=\"pool_full\"}").await,
        1.0
    );
    assert_eq!(s.metric("glory_compute_running").await, 1.0);
    s.stop().await; // waits for the job to finish and be stored
    assert_eq!(
        std::fs::read_dir(dir.path().join("luts")).unwrap().count(),
        1
    );
}

#[tokio::test]
async fn health_ready_metrics_openapi() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    for (path, ct) in [
        ("/healthz", "text/plain"),
        ("/readyz", "text/plain"),
        ("/metrics", "application/openmetrics-text"),
        ("/openapi.yaml", "application/yaml"),
    ] {
        let r = s.client.get(s.url(path)).send().await.unwrap();
        assert_eq!(r.status(), 200, "{path}");
        assert!(
            r.headers()["content-type"]
                .to_str()
                .unwrap()
                .starts_with(ct),
            "{path}"
        );
    }
    let y = s
        .client
        .get(s.url("/openapi.yaml"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert_eq!(y, include_str!("../../../openapi.yaml"));
    let m = s.metrics().await;
    for name in [
        "glory_http_requests_total",
        "glory_http_request_duration_seconds",
        "glory_tables_computed_total",
        "glory_compute_seconds_total",
        "glory_compute_queue_depth",
    ] {
        assert!(m.contains(name), "{name} missing from\n{m}");
    }
    s.stop().await;
}

#[tokio::test]
async fn head_of_the_json_view_reports_the_length_the_get_sends() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    let r = s.post(&small_body(), None).await;
    let location = r.headers()["location"].to_str().unwrap().to_string();
    for accept in ["application/json", "application/vnd.glory.lut"] {
        let get = s
            .client
            .get(s.url(&location))
            .header("accept", accept)
            .send()
            .await
            .unwrap();
        let body = get.bytes().await.unwrap();
        assert!(!body.is_empty());
        let head = s
            .client
            .head(s.url(&location))
            .header("accept", accept)
            .send()
            .await
            .unwrap();
        assert_eq!(head.status(), 200);
        assert_eq!(
            head.headers()["content-length"],
            body.len().to_string(),
            "{accept}"
        );
        assert!(head.bytes().await.unwrap().is_empty());
    }
    s.stop().await;
}

#[tokio::test]
async fn structured_fields_and_repeated_keys_are_problems_that_say_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;
    let with = |k: &str, v: Value| {
        let mut b = small_body();
        b[k] = v;
        b
    };
    let p = problem(
        s.post(
            &with(
                "distribution",
                json!({"kind": "gamma", "reff_um": 10, "veff": 0.02}),
            ),
            None,
        )
        .await,
        422,
    )
    .await;
    assert_eq!(p["pointer"], "/distribution");
    let detail = p["detail"].as_str().unwrap();
    assert!(
        detail.contains("rmin_um") && !detail.contains("untagged"),
        "{p}"
    );
    let allowed = p["allowed"].as_str().unwrap();
    assert!(
        allowed.contains("\"kind\": \"gamma\"") && !allowed.contains('@'),
        "{p}"
    );
    let p = problem(
        s.post(
            &with("distribution", json!({"kind": "gama", "reff_um": 10})),
            None,
        )
        .await,
        422,
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("gama"), "{p}");
    let p = problem(
        s.post(&with("wavelengths_nm", json!([500, "600"])), None)
            .await,
        422,
    )
    .await;
    assert_eq!(p["pointer"], "/wavelengths_nm/1");

    // A key given twice, at the top or inside a field.
    for (text, pointer) in [
        (
            r#"{"distribution": "gamma:reff_um=10,veff=0.1", "wavelengths_nm": "380:780:41",
                "angles_deg": "150:180:601", "tolerance": 0.1, "tolerance": 0.001}"#,
            "/tolerance",
        ),
        (
            r#"{"distribution": "gamma:reff_um=10,veff=0.1", "wavelengths_nm": "380:780:41",
                "angles_deg": "150:180:601",
                "index": {"kind": "water", "temperature_c": 10, "temperature_c": 20}}"#,
            "/index/temperature_c",
        ),
    ] {
        let r = s
            .client
            .post(s.url("/v1/luts"))
            .header("content-type", "application/json")
            .body(text)
            .send()
            .await
            .unwrap();
        let p = problem(r, 422).await;
        assert_eq!(p["pointer"], pointer, "{p}");
        assert!(
            p["detail"].as_str().unwrap().contains("more than once"),
            "{p}"
        );
    }

    // The structured form, whole, is accepted.
    let r = s
        .post(
            &with(
                "distribution",
                json!({"kind": "gamma", "reff_um": 10, "veff": 0.02, "rmin_um": 2, "rmax_um": 30}),
            ),
            None,
        )
        .await;
    assert_eq!(r.status(), 200);
    assert_eq!(s.metric("glory_tables_computed_total").await, 1.0);
    s.stop().await;
}
