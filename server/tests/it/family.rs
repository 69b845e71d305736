//! Table families over HTTP (`POST /v1/luts` with a `family`): one content-addressed object
//! whose members are the tables single requests make, its cost admitted up front, a job when it
//! is long, and refusals that name the field. The synthetic source's members are alike, so every
//! v_eff's grid is its two ends and one midpoint.

use std::sync::Arc;
use std::time::Duration;

use crate::support::{TestServer, etag_id, problem};
use glory_tests::SyntheticSource;
use serde_json::{Value, json};

fn source(seconds_per_unit: f64) -> Arc<SyntheticSource> {
    Arc::new(SyntheticSource {
        seconds_per_unit,
        max_sleep: Duration::from_millis(50),
    })
}

/// One wavelength and 11 angles: 11 000 synthetic cost units a member.
fn family_body(family: Value) -> Value {
    json!({"family": family, "wavelengths_nm": "550", "angles_deg": "170:180:11",
           "precision": "f32"})
}

/// The single-table request of one member.
fn member_body(reff_um: f64, veff: f64) -> Value {
    json!({"distribution": format!("gamma:reff_um={reff_um},veff={veff}"),
           "wavelengths_nm": "550", "angles_deg": "170:180:11", "precision": "f32"})
}

async fn computed(s: &TestServer) -> f64 {
    s.metric("glory_tables_computed_total").await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_family_is_one_object_whose_members_are_single_tables() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start_with_source(dir.path(), source(1e-9), |_| {}).await;
    // A member asked for on its own first.
    let r = s.post(&member_body(20.0, 0.1), None).await;
    assert_eq!(r.status(), 200);
    let hi = etag_id(&r);
    assert_eq!(computed(&s).await, 1.0);

    let fam = family_body(json!({"reff_um": [5, 20], "veff": [0.1]}));
    let r = s.post(&fam, None).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/json");
    let bytes = r.bytes().await.unwrap();
    let m: Value = serde_json::from_slice(&bytes).unwrap();
    assert_eq!(m["format"], "glory-family/1");
    let id = m["id"].as_str().unwrap().to_string();
    let row = &m["rows"][0];
    assert_eq!(row["reff_um"], json!([5.0, 10.0, 20.0]));
    assert_eq!(row["veff"], 0.1);
    let members: Vec<String> = row["member_ids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    // The member held already was not computed again.
    assert_eq!(members[2], hi);
    assert_eq!(computed(&s).await, 3.0);

    // A later single request for a member is a cache hit, with the member's id.
    let r = s.post(&member_body(5.0, 0.1), None).await;
    assert_eq!(r.status(), 200);
    assert_eq!(etag_id(&r), members[0]);
    assert_eq!(computed(&s).await, 3.0);

    // The family by id: its manifest, the same bytes; asked again, nothing is computed.
    let r = s
        .client
        .get(s.url(&format!("/v1/luts/{id}")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["etag"], format!("\"{id}.json\"").as_str());
    assert_eq!(r.bytes().await.unwrap(), bytes);
    let r = s.post(&fam, None).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.bytes().await.unwrap(), bytes);
    assert_eq!(computed(&s).await, 3.0);
    // Written the other way (the command line's strings), the same family.
    let r = s
        .post(
            &family_body(
                json!({"reff_um": "5:20", "veff": "0.1", "interpolation_tolerance": 0.01}),
            ),
            None,
        )
        .await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.bytes().await.unwrap(), bytes);
    // Its job is done.
    let j: Value = s
        .client
        .get(s.url(&format!("/v1/jobs/{id}")))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(j["state"], "done", "{j}");
    assert_eq!(j["table"], format!("/v1/luts/{id}"));
    // Only its manifest representation: a table-file-only Accept is 406.
    let r = s
        .client
        .get(s.url(&format!("/v1/luts/{id}")))
        .header("accept", "application/vnd.glory.lut")
        .send()
        .await
        .unwrap();
    problem(r, 406).await;
    s.stop().await;

    // Another replica on the store serves the stored manifest and the members.
    let t = TestServer::start_with_source(dir.path(), source(1e-9), |_| {}).await;
    let r = t
        .client
        .get(t.url(&format!("/v1/luts/{id}")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.bytes().await.unwrap(), bytes);
    let r = t.post(&fam, None).await;
    assert_eq!(r.bytes().await.unwrap(), bytes);
    assert_eq!(computed(&t).await, 0.0);
    t.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_long_family_is_a_job_charged_what_it_computed() {
    let dir = tempfile::tempdir().unwrap();
    // Members estimated at 1.1 s each: the most (65 a v_eff) is past the inline limit.
    let s = TestServer::start_with_source(dir.path(), source(1e-4), |c| {
        c.client_budget_seconds = 1000.0;
        c.budget_window_s = 1e7;
    })
    .await;
    let r = s
        .post(
            &family_body(json!({"reff_um": [5, 20], "veff": [0.1, 0.2]})),
            None,
        )
        .await;
    assert_eq!(r.status(), 202);
    let job = r.headers()["location"].to_str().unwrap().to_string();
    let body: Value = r.json().await.unwrap();
    let id = body["id"].as_str().unwrap().to_string();
    assert_eq!(job, format!("/v1/jobs/{id}"));
    assert_eq!(body["job"], job);
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    let done = loop {
        let v: Value = s
            .client
            .get(s.url(&job))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        let f = v["fraction"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&f), "{v}");
        if v["state"] != "queued" && v["state"] != "running" {
            break v;
        }
        assert!(std::time::Instant::now() < deadline, "{v}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(done["state"], "done", "{done}");
    assert_eq!(done["fraction"], 1.0);
    let m: Value = s
        .client
        .get(s.url(done["table"].as_str().unwrap()))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(m["id"], id.as_str());
    assert_eq!(m["rows"].as_array().unwrap().len(), 2);
    for row in m["rows"].as_array().unwrap() {
        for member in row["member_ids"].as_array().unwrap() {
            let r = s
                .client
                .head(s.url(&format!("/v1/luts/{}", member.as_str().unwrap())))
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), 200, "{member}");
        }
    }
    assert_eq!(computed(&s).await, 6.0);
    // Charged its most up front (2 × 65 × 1.1 s), given back all but its six members' 6.6 s.
    let left = s
        .state
        .admission()
        .left(s.state.config(), "ip:127.0.0.1")
        .unwrap();
    assert!((left - (1000.0 - 6.6)).abs() < 0.01, "{left}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_family_is_refused_naming_the_field_and_its_range() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start_with_source(dir.path(), source(1e-9), |_| {}).await;
    let cases = [
        (
            family_body(json!({"reff_um": [0.1, 5]})),
            "/family/reff_um",
            Some("0.5 to 100 µm"),
        ),
        (
            family_body(json!({"reff_um": [5, 20], "interpolation_tolerance": 0})),
            "/family/interpolation_tolerance",
            Some("1e-4 to 0.5"),
        ),
        (
            family_body(json!({"reff_um": [5, 20], "veff": [0.1, 7]})),
            "/family/veff/1",
            None,
        ),
        (
            family_body(json!({"reff_um": [5, 20], "step": 2})),
            "/family/step",
            None,
        ),
        (family_body(json!("5:20")), "/family", None),
    ];
    for (body, pointer, allowed) in cases {
        let p = problem(s.post(&body, None).await, 422).await;
        assert_eq!(p["pointer"], pointer, "{p}");
        assert_eq!(p["instance"], "/v1/luts");
        if let Some(a) = allowed {
            assert_eq!(p["allowed"], a, "{p}");
        }
    }
    let mut both = family_body(json!({"reff_um": [5, 20]}));
    both["distribution"] = "gamma:reff_um=10,veff=0.1".into();
    let p = problem(s.post(&both, None).await, 422).await;
    assert_eq!(p["pointer"], "/distribution");
    let mut bad_member = family_body(json!({"reff_um": [5, 20]}));
    bad_member["angles_deg"] = "190:200:3".into();
    let p = problem(s.post(&bad_member, None).await, 422).await;
    assert_eq!(p["pointer"], "/angles_deg");
    assert_eq!(computed(&s).await, 0.0);
    assert_eq!(s.state.jobs().pending(), 0);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_family_over_a_budget_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let fam = family_body(json!({"reff_um": [5, 20], "veff": [0.1]}));
    // The client's budget: 30 s, less than the family's most (65 × 1.1 s).
    let s = TestServer::start_with_source(dir.path(), source(1e-4), |c| {
        c.client_budget_seconds = 30.0;
        c.budget_window_s = 3600.0;
    })
    .await;
    let r = s.post(&fam, None).await;
    assert!(r.headers().contains_key("retry-after"));
    let p = problem(r, 429).await;
    assert_eq!(p["type"], "urn:glory:problem:rate-limited");
    assert_eq!(p["unit"], "seconds");
    assert!((p["estimate"].as_f64().unwrap() - 71.5).abs() < 1e-6, "{p}");
    assert_eq!(p["limit"], 30.0);
    assert!(p["detail"].as_str().unwrap().contains("family"), "{p}");
    // Nothing was started nor charged.
    assert_eq!(computed(&s).await, 0.0);
    assert_eq!(s.state.jobs().pending(), 0);
    assert_eq!(
        s.state.admission().left(s.state.config(), "ip:127.0.0.1"),
        Some(30.0)
    );
    s.stop().await;

    // A member over the per-table limit: 422 with the member's estimate.
    let s = TestServer::start_with_source(dir.path(), source(1e-4), |c| {
        c.compute_budget_seconds = 0.5;
    })
    .await;
    let p = problem(s.post(&fam, None).await, 422).await;
    assert_eq!(p["type"], "urn:glory:problem:over-budget");
    assert!((p["estimate"].as_f64().unwrap() - 1.1).abs() < 1e-6, "{p}");
    assert_eq!(p["limit"], 0.5);
    assert_eq!(computed(&s).await, 0.0);
    s.stop().await;
}

/// With the real table source a family has the command line's id (no Mie work: keys only).
#[test]
fn the_real_source_keys_a_family_as_the_command_line_does() {
    let dir = tempfile::tempdir().unwrap();
    let state = glory_server::AppState::new(
        glory_server::Config::for_store(dir.path().to_str().unwrap()),
        Arc::new(glory_server::lut_source::LutSource),
    )
    .unwrap();
    let spec = glory_request::family::FamilySpec::from_body(&family_body(
        json!({"reff_um": [5, 20], "veff": [0.1, 0.2]}),
    ))
    .unwrap();
    let served = glory_server::families::plan(&state, &spec).unwrap();
    let cli = glory_request::family::prepare_family(&spec).unwrap();
    assert_eq!(served.plan.id, cli.id);
    assert_eq!(served.members.len(), 6);
}
