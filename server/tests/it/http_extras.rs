//! What HTTP clients expect beyond the API itself: CORS for browser clients of another origin,
//! gzip and zstd for the JSON views, `Range` on table files, and 406 for an `Accept` the route
//! cannot serve.

use crate::support::{TestServer, problem, small_body};

/// Seconds per cost unit: computations that take no time.
const ZERO: f64 = 1e-12;

#[tokio::test]
async fn cors_when_configured() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO, |c| {
        c.cors_origins = Some("https://a.example, https://b.example".into())
    })
    .await;
    let id = crate::support::etag_id(&s.post(&small_body(), None).await);
    let url = s.url(&format!("/v1/luts/{id}"));
    // A preflight of a POST with a token.
    let r = s
        .client
        .request(reqwest::Method::OPTIONS, s.url("/v1/luts"))
        .header("origin", "https://a.example")
        .header("access-control-request-method", "POST")
        .header(
            "access-control-request-headers",
            "authorization, content-type",
        )
        .send()
        .await
        .unwrap();
    assert!(r.status().is_success(), "{}", r.status());
    assert_eq!(
        r.headers()["access-control-allow-origin"],
        "https://a.example"
    );
    let methods = r.headers()["access-control-allow-methods"]
        .to_str()
        .unwrap()
        .to_string();
    assert!(methods.contains("POST"), "{methods}");
    // A GET from an allowed origin sees the tag; another origin gets no CORS header.
    let r = s
        .client
        .get(&url)
        .header("origin", "https://b.example")
        .send()
        .await
        .unwrap();
    assert_eq!(
        r.headers()["access-control-allow-origin"],
        "https://b.example"
    );
    let exposed = r.headers()["access-control-expose-headers"]
        .to_str()
        .unwrap()
        .to_ascii_lowercase();
    assert!(exposed.contains("etag"), "{exposed}");
    let r = s
        .client
        .get(&url)
        .header("origin", "https://evil.example")
        .send()
        .await
        .unwrap();
    assert!(r.headers().get("access-control-allow-origin").is_none());
    s.stop().await;

    // Not configured: no CORS headers at all.
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO, |_| {}).await;
    let r = s
        .client
        .get(s.url("/healthz"))
        .header("origin", "https://a.example")
        .send()
        .await
        .unwrap();
    assert!(r.headers().get("access-control-allow-origin").is_none());
    s.stop().await;
}

#[tokio::test]
async fn json_views_are_compressed_and_tables_are_not() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO, |_| {}).await;
    let id = crate::support::etag_id(&s.post(&small_body(), None).await);
    let url = s.url(&format!("/v1/luts/{id}"));
    let plain = s
        .client
        .get(&url)
        .header("accept", "application/json")
        .send()
        .await
        .unwrap()
        .bytes()
        .await
        .unwrap();
    for (encoding, magic) in [
        ("gzip", &[0x1f, 0x8b][..]),
        ("zstd", &[0x28, 0xb5, 0x2f, 0xfd]),
    ] {
        let r = s
            .client
            .get(&url)
            .header("accept", "application/json")
            .header("accept-encoding", encoding)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        assert_eq!(r.headers()["content-encoding"], encoding);
        let body = r.bytes().await.unwrap();
        assert!(body.starts_with(magic), "{encoding}");
        assert!(
            body.len() * 2 < plain.len(),
            "{} of {}",
            body.len(),
            plain.len()
        );
    }
    // The table file is zstd inside already: sent as it is.
    let r = s
        .client
        .get(&url)
        .header("accept-encoding", "gzip, zstd")
        .send()
        .await
        .unwrap();
    assert!(r.headers().get("content-encoding").is_none());
    s.stop().await;
}

#[tokio::test]
async fn ranges_of_a_table_file() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO, |_| {}).await;
    let id = crate::support::etag_id(&s.post(&small_body(), None).await);
    let url = s.url(&format!("/v1/luts/{id}"));
    let r = s.client.get(&url).send().await.unwrap();
    assert_eq!(r.headers()["accept-ranges"], "bytes");
    let whole = r.bytes().await.unwrap();
    let n = whole.len();
    for (range, from, to) in [
        ("bytes=0-15".to_string(), 0, 15),
        (format!("bytes={}-", n - 10), n - 10, n - 1),
        ("bytes=-7".to_string(), n - 7, n - 1),
        (format!("bytes=100-{}", n + 50), 100, n - 1),
    ] {
        let r = s
            .client
            .get(&url)
            .header("range", &range)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 206, "{range}");
        assert_eq!(
            r.headers()["content-range"],
            format!("bytes {from}-{to}/{n}").as_str()
        );
        assert_eq!(r.bytes().await.unwrap(), whole.slice(from..=to), "{range}");
    }
    let r = s
        .client
        .get(&url)
        .header("range", format!("bytes={n}-"))
        .send()
        .await
        .unwrap();
    assert_eq!(
        r.headers()["content-range"],
        format!("bytes */{n}").as_str()
    );
    problem(r, 416).await;
    // An If-Range that is not the table's tag: the whole file.
    let r = s
        .client
        .get(&url)
        .header("range", "bytes=0-15")
        .header("if-range", "\"another\"")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.bytes().await.unwrap().len(), n);
    s.stop().await;
}

#[tokio::test]
async fn an_accept_that_names_nothing_servable_is_406() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO, |_| {}).await;
    let id = crate::support::etag_id(&s.post(&small_body(), None).await);
    for accept in ["text/html", "image/png", "application/json;q=0, text/csv"] {
        let r = s
            .client
            .get(s.url(&format!("/v1/luts/{id}")))
            .header("accept", accept)
            .send()
            .await
            .unwrap();
        let p = problem(r, 406).await;
        assert_eq!(p["type"], "urn:glory:problem:not-acceptable", "{accept}");
        assert!(p["allowed"].as_str().unwrap().contains("application/json"));
        let r = s
            .client
            .post(s.url("/v1/luts"))
            .header("accept", accept)
            .json(&small_body())
            .send()
            .await
            .unwrap();
        problem(r, 406).await;
    }
    for accept in ["*/*", "application/*", "text/html, application/json;q=0.5"] {
        let r = s
            .client
            .get(s.url(&format!("/v1/luts/{id}")))
            .header("accept", accept)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "{accept}");
    }
    s.stop().await;
}
