//! openapi.yaml and the router stay in step: the document parses, lists exactly the routes the
//! router has, and every listed operation is answered by a handler (not the fallback).

use std::collections::BTreeSet;

use crate::support::TestServer;
use glory_server::routes::ROUTES;
use serde_yaml::Value;

const METHODS: [&str; 8] = [
    "get", "put", "post", "delete", "options", "head", "patch", "trace",
];

fn document() -> Value {
    serde_yaml::from_str(include_str!("../../../openapi.yaml")).expect("openapi.yaml parses")
}

fn operations(doc: &Value) -> BTreeSet<(String, String)> {
    let mut ops = BTreeSet::new();
    for (path, item) in doc["paths"].as_mapping().expect("paths") {
        for m in METHODS {
            if item.get(m).is_some() {
                ops.insert((path.as_str().unwrap().to_string(), m.to_string()));
            }
        }
    }
    ops
}

#[test]
fn openapi_lists_exactly_the_routes_of_the_router() {
    let doc = document();
    assert_eq!(doc["openapi"].as_str(), Some("3.0.3"));
    let documented = operations(&doc);
    let routed: BTreeSet<(String, String)> = ROUTES
        .iter()
        .flat_map(|(p, ms)| ms.iter().map(move |m| (p.to_string(), m.to_string())))
        .collect();
    assert_eq!(documented, routed);
}

#[test]
fn every_error_response_is_a_problem_and_every_ref_resolves() {
    let doc = document();
    let text = include_str!("../../../openapi.yaml");
    for line in text.lines().filter(|l| l.contains("$ref:")) {
        let r = line.split("'#/").nth(1).unwrap().trim_end_matches('\'');
        let mut v = &doc;
        for part in r.split('/') {
            v = v.get(part).unwrap_or_else(|| panic!("dangling $ref {r}"));
        }
    }
    for (path, item) in doc["paths"].as_mapping().unwrap() {
        for m in ["get", "post"] {
            let Some(op) = item.get(m) else { continue };
            for (code, resp) in op["responses"].as_mapping().unwrap() {
                let code: u16 = code.as_str().unwrap().parse().unwrap();
                assert_ne!(code, 500, "{path:?} {m} must not declare 500");
                if code >= 400 {
                    let r = resp["$ref"].as_str().unwrap_or_default();
                    assert!(
                        r == "#/components/responses/Problem"
                            || r == "#/components/responses/Unavailable",
                        "{path:?} {m} {code} is not a problem"
                    );
                }
            }
        }
    }
}

#[tokio::test]
async fn every_documented_operation_reaches_a_handler() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), 1e-12, |_| {}).await;
    for (path, method) in operations(&document()) {
        let concrete = path.replace("{id}", &"0".repeat(64)).replace("{job}", "x");
        let m = reqwest::Method::from_bytes(method.to_uppercase().as_bytes()).unwrap();
        let mut req = s.client.request(m, s.url(&concrete));
        if method == "post" {
            req = req.json(&crate::support::small_body());
        }
        let r = req.send().await.unwrap();
        assert_ne!(r.status(), 405, "{method} {path}");
        if method != "head" && r.status() == 404 {
            let body: serde_json::Value = r.json().await.unwrap();
            assert!(
                !body["detail"]
                    .as_str()
                    .unwrap_or("")
                    .starts_with("no route"),
                "{method} {path} fell through to the fallback"
            );
        }
    }
    s.stop().await;
}
