//! The service with the real table source (the exact builder through `glory_request`), on
//! loopback: the ids are the CLI's ids, the JSON view is the CLI's view, field errors name the field,
//! and the contract's example request is accepted as a job.

use std::sync::Arc;

use glory_server::lut_source::LutSource;
use glory_server::{AppState, Config};
use serde_json::{Value, json};

async fn start(
    store: &std::path::Path,
    inline_seconds: f64,
) -> (String, tokio::sync::oneshot::Sender<()>) {
    let mut config = Config::for_store(store.to_str().unwrap());
    config.inline_seconds = inline_seconds;
    let state = AppState::new(config, Arc::new(LutSource)).expect("store opens");
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    tokio::spawn(glory_server::serve_on(listener, state, async move {
        let _ = rx.await;
    }));
    (format!("http://{addr}"), tx)
}

fn small() -> Value {
    json!({
        "distribution": "gamma:reff_um=4,veff=0.05",
        "wavelengths_nm": "500,600",
        "angles_deg": "175:180:11",
        "index": "water",
        "temperature_c": 10,
        "tolerance": 1e-2,
        "precision": "f64"
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn real_tables_round_trip_with_the_cli_ids() {
    let dir = tempfile::tempdir().unwrap();
    let (base, _stop) = start(dir.path(), 2.0).await;
    let http = reqwest::Client::new();

    let resp = crate::support::post_json(&http, &base, &small()).await;
    assert_eq!(resp.status(), 200, "{:?}", resp.text().await);
    let location = resp.headers()["location"].to_str().unwrap().to_string();
    let bytes = resp.bytes().await.unwrap();
    let table = glory_format::decode(&bytes).unwrap();

    // The same request through the CLI's request layer has the same id.
    let spec = glory_request::TableSpec::from_body(&small()).unwrap();
    let prepared = glory_request::prepare(&spec).unwrap();
    assert_eq!(table.id, prepared.id);
    assert_eq!(location, format!("/v1/luts/{}", prepared.id.as_str()));
    assert!(table.error_estimate <= 1e-2);

    // GET by id: the same bytes; the JSON view is the CLI's inspect view.
    let got = http.get(format!("{base}{location}")).send().await.unwrap();
    assert_eq!(got.status(), 200);
    assert_eq!(got.bytes().await.unwrap(), bytes);
    let view: Value = http
        .get(format!("{base}{location}"))
        .header("accept", "application/json")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(view, glory_format::json::table_json(&table));

    // Field errors name the field.
    for (body, pointer) in [
        (
            json!({"distribution": "gamma:reff_um=4", "wavelengths_nm": "500", "angles_deg": "180"}),
            "/distribution",
        ),
        (
            json!({"distribution": "gamma:reff_um=4,veff=0.05", "wavelengths_nm": "2000", "angles_deg": "180"}),
            "/wavelengths_nm",
        ),
        (
            json!({"distribution": "gamma:reff_um=4,veff=0.05", "wavelengths_nm": "500", "angles_deg": "180", "colour": 1}),
            "/colour",
        ),
        (
            json!({"distribution": "gamma:reff_um=4,veff=0.05", "wavelengths_nm": 500, "angles_deg": "180"}),
            "/wavelengths_nm",
        ),
        (
            json!({"distribution": "gamma:reff_um=4,veff=0.05", "wavelengths_nm": "500", "angles_deg": "180", "tolerance": 0}),
            "/tolerance",
        ),
    ] {
        let r = crate::support::post_json(&http, &base, &body).await;
        assert_eq!(r.status(), 422, "{body}");
        assert_eq!(r.headers()["content-type"], "application/problem+json");
        let p: Value = r.json().await.unwrap();
        assert_eq!(p["pointer"], pointer, "{p}");
    }

    // The contract's example (41 wavelengths × 601 angles at 1e-3) is estimated far above the 2 s
    // of an inline answer, so it is a job (not started here: it runs for minutes).
    let contract = json!({
        "distribution": "gamma:reff_um=10,veff=0.1", "wavelengths_nm": "380:780:41",
        "angles_deg": "150:180:601", "index": "water", "temperature_c": 10,
        "tolerance": 1e-3, "precision": "f32"
    });
    let p = glory_server::TableSource::prepare(
        &LutSource,
        &glory_request::TableSpec::from_body(&contract).unwrap(),
    )
    .unwrap();
    assert!(p.estimated_seconds > 2.0, "{}", p.estimated_seconds);
}

/// A request answered through a job: 202 naming the id, the job's progress, then the table.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn long_requests_become_jobs_that_finish() {
    let dir = tempfile::tempdir().unwrap();
    let (base, _stop) = start(dir.path(), 0.0).await;
    let http = reqwest::Client::new();
    let r = crate::support::post_json(&http, &base, &small()).await;
    assert_eq!(r.status(), 202);
    let job_url = r.headers()["location"].to_str().unwrap().to_string();
    let accepted: Value = r.json().await.unwrap();
    let want = glory_request::prepare(&glory_request::TableSpec::from_body(&small()).unwrap())
        .unwrap()
        .id;
    assert_eq!(accepted["id"], want.as_str());
    let mut done = None;
    for _ in 0..600 {
        let j: Value = http
            .get(format!("{base}{job_url}"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        let f = j["fraction"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&f), "{j}");
        if j["state"] == "done" {
            done = Some(j);
            break;
        }
        assert_ne!(j["state"], "failed", "{j}");
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
    let done = done.expect("the job finishes within a minute");
    let table_url = done["table"].as_str().unwrap();
    let t = http.get(format!("{base}{table_url}")).send().await.unwrap();
    assert_eq!(t.status(), 200);
    assert_eq!(
        glory_format::decode(&t.bytes().await.unwrap()).unwrap().id,
        want
    );
}

/// The request layer's problems over HTTP: numbers printed short (never 309 digits), a
/// temperature given twice refused where it was given, and no form the server refuses offered.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn field_problems_print_numbers_short_and_offer_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let (base, _stop) = start(dir.path(), 2.0).await;
    let http = reqwest::Client::new();
    let with = |k: &str, v: Value| {
        let mut b = small();
        b[k] = v;
        b
    };
    let mut conflict = with("index", json!({"kind": "water", "temperature_c": 20}));
    conflict["temperature_c"] = json!(10);
    for (body, pointer, says) in [
        (with("tolerance", json!(1e308)), "/tolerance", "1e308"),
        (with("medium_index", json!(1e308)), "/medium_index", "1e308"),
        (
            with("wavelengths_nm", json!([1e308])),
            "/wavelengths_nm",
            "1e308",
        ),
        (
            with("temperature_c", json!(-1e300)),
            "/temperature_c",
            "-1e300",
        ),
        (
            with("distribution", json!("gamma:reff_um=1e300,veff=0.1")),
            "/distribution",
            "1e300",
        ),
        (conflict, "/temperature_c", "20 °C"),
        (
            with("distribution", json!("@/etc/passwd")),
            "/distribution",
            "file",
        ),
    ] {
        let r = crate::support::post_json(&http, &base, &body).await;
        assert_eq!(r.status(), 422);
        let p: Value = r.json().await.unwrap();
        assert_eq!(p["pointer"], pointer, "{p}");
        let detail = p["detail"].as_str().unwrap();
        let allowed = p["allowed"].as_str().unwrap_or("");
        assert!(detail.contains(says), "{p}");
        for text in [detail, allowed] {
            assert!(!text.contains("0000000000"), "{p}");
            assert!(!text.contains('@') || text == detail, "{p}");
        }
        assert!(detail.len() < 300, "{p}");
    }
    let r = http
        .get(format!("{base}/v1/render.png?distribution=@/etc/passwd"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let p: Value = r.json().await.unwrap();
    assert_eq!(p["pointer"], "/distribution");
    assert!(!p["allowed"].as_str().unwrap().contains('@'), "{p}");
}
