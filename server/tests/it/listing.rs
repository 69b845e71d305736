//! `GET /v1/luts`: the tables of the store and of the memory tier, paged in id order, each with
//! the key its JSON view gives and the length of its file; bad parameters are problems.

use std::collections::BTreeMap;
use std::sync::Arc;

use bytes::Bytes;
use glory_format::{EncodeOptions, Precision, TableId, encode, synthetic};
use glory_server::CachedTable;
use serde_json::{Value, json};

use crate::support::{TestServer, etag_id, problem};

fn body(temperature_c: u32) -> Value {
    json!({
        "distribution": "gamma:reff_um=10,veff=0.1",
        "wavelengths_nm": "500:600:3",
        "angles_deg": "170:180:11",
        "index": "water",
        "temperature_c": temperature_c,
        "precision": "f32"
    })
}

async fn get_json(s: &TestServer, path: &str) -> Value {
    let r = s.client.get(s.url(path)).send().await.unwrap();
    assert_eq!(r.status(), 200, "{path}");
    assert_eq!(r.headers()["content-type"], "application/json", "{path}");
    r.json().await.unwrap()
}

#[tokio::test]
async fn pages_through_stored_and_memory_only_tables_in_id_order() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), 1e-12, |_| {}).await;
    assert_eq!(
        get_json(&s, "/v1/luts").await,
        json!({ "items": [], "next": null })
    );

    // Five stored tables, dropped from memory so that the listing reads them from the store.
    let mut stored = Vec::new();
    for t in 0..5 {
        let r = s.post(&body(t), None).await;
        assert_eq!(r.status(), 200);
        let id = TableId::parse(&etag_id(&r)).unwrap();
        s.state.cache().remove(&id);
        stored.push(id);
    }
    // One held in memory only (as when the store refused its write).
    let table = synthetic::table(3, 5, Precision::F32).narrowed();
    let file = Bytes::from(encode(&table, &EncodeOptions::default()).unwrap());
    let memory_only = table.id.clone();
    s.state.remember(Arc::new(CachedTable {
        id: memory_only.clone(),
        bytes: file.clone(),
        table,
        stored: false,
    }));

    let mut seen: Vec<Value> = Vec::new();
    let mut next = Some("/v1/luts?limit=2".to_string());
    let mut pages = 0;
    while let Some(path) = next {
        let page = get_json(&s, &path).await;
        let items = page["items"].as_array().unwrap();
        assert!(items.len() <= 2, "{page}");
        seen.extend(items.iter().cloned());
        next = page["next"].as_str().map(str::to_string);
        pages += 1;
        assert!(pages <= 3, "more pages than tables: {page}");
    }
    assert_eq!(pages, 3);
    let ids: Vec<&str> = seen.iter().map(|i| i["id"].as_str().unwrap()).collect();
    let mut want: Vec<String> = stored.iter().map(|i| i.to_string()).collect();
    want.push(memory_only.to_string());
    want.sort();
    assert_eq!(ids, want, "every table once, in id order");

    // Listing read the stored tables without keeping them in memory.
    for id in &stored {
        assert!(
            !s.state.cache().contains(id),
            "{id} was cached by the listing"
        );
    }
    let by_id: BTreeMap<&str, &Value> = ids.iter().copied().zip(&seen).collect();
    for id in &stored {
        let item = by_id[id.as_str()];
        assert_eq!(item["stored"], true);
        let r = s.client.get(s.url(&format!("/v1/luts/{id}"))).send().await;
        let len = r.unwrap().bytes().await.unwrap().len();
        assert_eq!(item["bytes"], len as u64, "{id}");
        let view = s
            .client
            .get(s.url(&format!("/v1/luts/{id}")))
            .header("accept", "application/json")
            .send()
            .await
            .unwrap()
            .json::<Value>()
            .await
            .unwrap();
        assert_eq!(item["key"], view["key"], "{id}");
    }
    let item = by_id[memory_only.as_str()];
    assert_eq!(item["stored"], false);
    assert_eq!(item["bytes"], file.len() as u64);
    assert_eq!(item["key"]["precision"], "f32");

    // The default page holds them all; a cursor past the last id gives an empty last page.
    let all = get_json(&s, "/v1/luts").await;
    assert_eq!(all["items"].as_array().unwrap().len(), 6);
    assert_eq!(all["next"], Value::Null);
    let last = want.last().unwrap();
    let after = get_json(&s, &format!("/v1/luts?cursor={last}")).await;
    assert_eq!(after, json!({ "items": [], "next": null }));
    s.stop().await;
}

#[tokio::test]
async fn bad_parameters_are_problems_naming_the_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), 1e-12, |_| {}).await;
    for (query, status, pointer) in [
        ("limit=0", 422, "/limit"),
        ("limit=1001", 422, "/limit"),
        ("limit=ten", 400, "/limit"),
        ("limit=1&limit=2", 400, "/limit"),
        ("cursor=not-an-id", 400, "/cursor"),
        ("page=2", 400, "/page"),
    ] {
        let r = s
            .client
            .get(s.url(&format!("/v1/luts?{query}")))
            .send()
            .await
            .unwrap();
        let p = problem(r, status).await;
        assert_eq!(p["pointer"], pointer, "{query}: {p}");
        assert_eq!(p["instance"], "/v1/luts", "{query}");
        assert!(p["allowed"].is_string(), "{query}: {p}");
    }
    let r = s
        .client
        .get(s.url("/v1/luts?limit=0"))
        .send()
        .await
        .unwrap();
    let p = problem(r, 422).await;
    assert_eq!(p["allowed"], "a whole number from 1 to 1000");
    s.stop().await;
}
