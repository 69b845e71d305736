//! The optional bearer token, in process (no SeaweedFS needed; `deploy_local.rs` checks it again
//! through nginx): POST /v1/luts needs the token when one is configured, GETs never do, and a
//! refused request does no work.

use crate::support::{TestServer, problem, small_body};

const TOKEN: &str = "a-long-random-token";

#[tokio::test]
async fn with_a_token_post_needs_it_and_gets_stay_public() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), 1e-12, |c| c.auth_token = Some(TOKEN.into())).await;
    let url = s.url("/v1/luts");
    for auth in [
        None,
        Some("Bearer wrong".to_string()),
        Some(format!("Bearer {TOKEN}x")),
        Some(format!("Basic {TOKEN}")),
        Some("Bearer".to_string()),
    ] {
        let mut r = s.client.post(&url).json(&small_body());
        if let Some(a) = &auth {
            r = r.header("authorization", a);
        }
        let resp = r.send().await.unwrap();
        assert_eq!(
            resp.headers()["www-authenticate"].to_str().unwrap(),
            "Bearer realm=\"glory\"",
            "{auth:?}"
        );
        let p = problem(resp, 401).await;
        assert_eq!(p["type"], "urn:glory:problem:unauthorized");
        assert_eq!(p["instance"], "/v1/luts");
    }
    assert_eq!(s.metric("glory_tables_computed_total").await, 0.0);
    assert_eq!(
        s.metric("glory_http_requests_total{route=\"/v1/luts\",method=\"POST\",status=\"401\"}")
            .await,
        5.0,
        "refusals are counted"
    );

    let resp = s
        .client
        .post(&url)
        .header("authorization", format!("bearer {TOKEN}"))
        .json(&small_body())
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 200);
    let loc = resp.headers()["location"].to_str().unwrap().to_string();
    assert_eq!(s.metric("glory_tables_computed_total").await, 1.0);
    for path in [
        loc.as_str(),
        "/healthz",
        "/readyz",
        "/metrics",
        "/openapi.yaml",
    ] {
        let r = s.client.get(s.url(path)).send().await.unwrap();
        assert_eq!(r.status(), 200, "{path}");
    }
    s.stop().await;
}

#[tokio::test]
async fn without_a_token_nothing_is_checked() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), 1e-12, |c| c.auth_token = None).await;
    let resp = s.post(&small_body(), None).await;
    assert_eq!(resp.status(), 200);
    // An empty token configured counts as none.
    let dir2 = tempfile::tempdir().unwrap();
    let s2 = TestServer::start(dir2.path(), 1e-12, |c| c.auth_token = Some(String::new())).await;
    assert_eq!(s2.post(&small_body(), None).await.status(), 200);
    s.stop().await;
    s2.stop().await;
}
