//! `GET /v1/render.png` over real HTTP on loopback: real tables from the exact builder (small
//! pictures, three wavelengths, so a table builds in seconds), PNGs that decode, the picture
//! cache, `ETag`/304, problems that name the parameter, the pixel budget, and 503 with
//! `Retry-After` while a long table is computed (synthetic source).

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::support::{TestServer, metric, problem};
use glory_server::lut_source::LutSource;
use serde_json::Value;

/// A small picture: 64 × 48, three wavelengths, small droplets.
const SMALL: &str = "width=64&height=48&wavelengths_nm=450,550,650\
                     &distribution=gamma:reff_um%3D4,veff%3D0.05&fov_deg=30";

fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(bytes);
    let mut reader = dec.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a frame");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// A fog of two regions (the `aircraft` preset, Fig. 9) needs two tables; the route computes both
/// and renders them together.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_two_region_preset_renders_from_both_of_its_tables() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start_with_source(dir.path(), Arc::new(LutSource), |c| {
        c.inline_seconds = 600.0
    })
    .await;
    let url = format!(
        "{}/v1/render.png?preset=aircraft&width=64&height=48&wavelengths_nm=450,550,650\
         &distribution=gamma:reff_um%3D3,veff%3D0.05\
         &second_distribution=gamma:reff_um%3D5,veff%3D0.05",
        s.base
    );
    let r = s.client.get(url).send().await.unwrap();
    assert_eq!(r.status(), 200, "{:?}", r.text().await);
    let (w, h, _) = decode_png(&r.bytes().await.unwrap());
    assert_eq!((w, h), (64, 48));
    let m = s.metrics().await;
    // Each region's ring table and its whole-sphere table for the multiple scattering.
    assert_eq!(metric(&m, "glory_tables_computed_total"), 4.0);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn real_pictures_decode_change_with_the_sun_and_come_from_the_cache() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start_with_source(dir.path(), Arc::new(LutSource), |c| {
        c.inline_seconds = 600.0
    })
    .await;
    let (base, http) = (s.base.clone(), s.client.clone());
    let get = |q: String| {
        let http = http.clone();
        let url = format!("{base}/v1/render.png?{q}");
        async move { http.get(url).send().await.unwrap() }
    };

    let r = get(format!("{SMALL}&sun_elevation_deg=15")).await;
    assert_eq!(r.status(), 200, "{:?}", r.text().await);
    assert_eq!(r.headers()["content-type"], "image/png");
    assert_eq!(
        r.headers()["cache-control"],
        "public, max-age=31536000, immutable"
    );
    let etag = r.headers()["etag"].to_str().unwrap().to_string();
    assert_eq!(etag.len(), 66, "{etag}");
    let tables = r.headers()["glory-tables"].clone();
    let a = r.bytes().await.unwrap();
    let (w, h, pixels_a) = decode_png(&a);
    assert_eq!((w, h), (64, 48));
    // Not a blank picture.
    let (lo, hi) = (
        pixels_a.iter().min().unwrap(),
        pixels_a.iter().max().unwrap(),
    );
    assert!(hi > lo, "a flat picture: {lo}..{hi}");

    // Another sun elevation: the same table (the angles follow the field of view), other bytes.
    let r = get(format!("{SMALL}&sun_elevation_deg=30")).await;
    assert_eq!(r.status(), 200);
    let etag_b = r.headers()["etag"].to_str().unwrap().to_string();
    assert_ne!(etag, etag_b);
    let b = r.bytes().await.unwrap();
    let (w, h, pixels_b) = decode_png(&b);
    assert_eq!((w, h), (64, 48));
    assert_ne!(pixels_a, pixels_b);
    let m = s.metrics().await;
    // The ring table and the whole-sphere table, both the same for either sun.
    assert_eq!(metric(&m, "glory_tables_computed_total"), 2.0, "{m}");
    assert_eq!(
        metric(&m, "glory_render_requests_total{outcome=\"rendered\"}"),
        2.0
    );
    assert!(metric(&m, "glory_render_seconds_total") > 0.0);

    // The same picture written differently (another parameter order, a default spelled out):
    // from the cache, the same bytes and tag.
    let r = get(format!("sun_elevation_deg=15&preset=fog&{SMALL}&bits=8")).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["etag"].to_str().unwrap(), etag);
    assert_eq!(r.bytes().await.unwrap(), a);
    let m = s.metrics().await;
    assert_eq!(
        metric(&m, "glory_render_requests_total{outcome=\"cached\"}"),
        1.0
    );
    assert_eq!(
        metric(&m, "glory_render_requests_total{outcome=\"rendered\"}"),
        2.0
    );

    // The first spelling again, answered before the router and its middleware (conn.rs): the
    // same bytes and headers, the request id echoed or made, and counted as any request.
    const OK_GETS: &str =
        "glory_http_requests_total{route=\"/v1/render.png\",method=\"GET\",status=\"200\"}";
    let counted = metric(&m, OK_GETS);
    for given in [Some("picture-1"), None] {
        let mut req = http.get(format!("{base}/v1/render.png?{SMALL}&sun_elevation_deg=15"));
        if let Some(id) = given {
            req = req.header("x-request-id", id);
        }
        let r = req.send().await.unwrap();
        assert_eq!(r.status(), 200);
        let h = r.headers();
        assert_eq!(h["etag"].to_str().unwrap(), etag);
        assert_eq!(h["content-type"], "image/png");
        assert_eq!(h["cache-control"], "public, max-age=31536000, immutable");
        assert_eq!(h["glory-tables"], tables);
        let id = h["x-request-id"].to_str().unwrap().to_string();
        match given {
            Some(g) => assert_eq!(id, g),
            None => assert_eq!(id.len(), 36, "a UUID: {id}"),
        }
        assert_eq!(r.bytes().await.unwrap(), a);
    }
    let m = s.metrics().await;
    assert_eq!(metric(&m, OK_GETS), counted + 2.0, "{m}");
    assert_eq!(
        metric(&m, "glory_render_requests_total{outcome=\"cached\"}"),
        3.0
    );

    // If-None-Match → 304 with the tag, no body.
    let r = http
        .get(format!("{base}/v1/render.png?{SMALL}&sun_elevation_deg=15"))
        .header("if-none-match", &etag)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 304);
    assert_eq!(r.headers()["etag"].to_str().unwrap(), etag);
    assert!(r.bytes().await.unwrap().is_empty());
    let r = http
        .get(format!("{base}/v1/render.png?{SMALL}&sun_elevation_deg=15"))
        .header("if-none-match", &etag_b)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let m = s.metrics().await;
    assert_eq!(
        metric(&m, "glory_render_requests_total{outcome=\"not_modified\"}"),
        1.0
    );

    // The table is the one POST /v1/luts would give: a POST of it is a memory hit.
    let hits = metric(&m, "glory_cache_hits_total{tier=\"memory\"}");
    let plan = glory_render::picture::plan(&glory_render::picture::PictureSpec {
        width: Some(64),
        height: Some(48),
        wavelengths_nm: Some("450,550,650".into()),
        distribution: Some("gamma:reff_um=4,veff=0.05".into()),
        fov_deg: Some(30.0),
        ..Default::default()
    })
    .unwrap();
    let body = serde_json::json!({
        "distribution": "gamma:reff_um=4,veff=0.05",
        "wavelengths_nm": [450.0, 550.0, 650.0],
        "angles_deg": plan.angles_deg(),
        "index": "water",
        "tolerance": plan.table.tolerance.expect("a picture's table names its tolerance"),
    });
    let r = crate::support::post_json(&http, &base, &body).await;
    assert_eq!(r.status(), 200);
    let m = s.metrics().await;
    assert_eq!(
        metric(&m, "glory_cache_hits_total{tier=\"memory\"}"),
        hits + 1.0
    );
    // Still the two the pictures needed (the ring table and the whole-sphere table).
    assert_eq!(metric(&m, "glory_tables_computed_total"), 2.0);
    s.stop().await;
}

#[tokio::test]
async fn bad_parameters_are_problems_that_name_them() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), 1e-12, |c| c.render_max_pixels = 100_000).await;
    for (query, status, pointer) in [
        ("colour=red", 400, "/colour"),
        ("sun_elevation_deg=high", 400, "/sun_elevation_deg"),
        ("width=-3", 400, "/width"),
        ("width=64&width=65", 400, "/width"),
        ("sun_elevation_deg=95", 422, "/sun_elevation_deg"),
        ("sun_elevation_deg=NaN", 422, "/sun_elevation_deg"),
        ("width=0", 422, "/width"),
        ("fov_deg=0", 422, "/fov_deg"),
        ("preset=moon", 422, "/preset"),
        ("visibility_m=0.1", 422, "/visibility_m"),
        ("wavelengths_nm=300:700:5", 422, "/wavelengths_nm"),
        ("distribution=@/etc/passwd", 422, "/distribution"),
        (
            "distribution=gamma:reff_um%3D-1,veff%3D0.1&width=32&height=24",
            422,
            "/distribution",
        ),
        ("bits=12", 422, "/bits"),
    ] {
        let r = s
            .client
            .get(s.url(&format!("/v1/render.png?{query}")))
            .send()
            .await
            .unwrap();
        let body = problem(r, status).await;
        assert_eq!(body["pointer"], pointer, "{query}: {body}");
        assert_eq!(body["instance"], "/v1/render.png", "{query}: {body}");
        if status == 400 {
            assert!(
                body["detail"].as_str().unwrap().contains(&pointer[1..]),
                "{body}"
            );
        }
    }
    // An unknown parameter's problem lists the known ones.
    let r = s
        .client
        .get(s.url("/v1/render.png?colour=red"))
        .send()
        .await
        .unwrap();
    let body = problem(r, 400).await;
    assert!(
        body["allowed"]
            .as_str()
            .unwrap()
            .contains("sun_elevation_deg"),
        "{body}"
    );

    // The pixel budget: 422 with the estimate and the limit.
    let r = s
        .client
        .get(s.url("/v1/render.png?width=400&height=300"))
        .send()
        .await
        .unwrap();
    let body = problem(r, 422).await;
    assert_eq!(body["estimate"], 120_000.0);
    assert_eq!(body["limit"], 100_000.0);
    assert_eq!(body["unit"], "pixels");
    assert_eq!(body["type"], "urn:glory:problem:over-budget");
    let m = s.metrics().await;
    assert_eq!(
        metric(&m, "glory_render_requests_total{outcome=\"refused\"}"),
        16.0
    );
    // Nothing was computed for any of them.
    assert_eq!(metric(&m, "glory_tables_computed_total"), 0.0);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_long_table_answers_503_with_retry_after_until_the_picture_is_ready() {
    let dir = tempfile::tempdir().unwrap();
    // 41 wavelengths × ~400 angles × 1000 units at 1e-7 s: about 1.6 s, over the 0.1 s inline
    // limit.
    let s = TestServer::start(dir.path(), 1e-7, |c| c.inline_seconds = 0.1).await;
    let url = s.url("/v1/render.png?width=32&height=24&fov_deg=20");
    let r = s.client.get(&url).send().await.unwrap();
    let retry: u64 = r.headers()["retry-after"]
        .to_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!((1..=30).contains(&retry), "{retry}");
    let body: Value = problem(r, 503).await;
    assert_eq!(body["type"], "urn:glory:problem:computing");
    assert!(body["estimate"].as_f64().unwrap() > 0.1, "{body}");
    let job = body["job"].as_str().unwrap().to_string();
    assert!(job.starts_with("/v1/jobs/"), "{body}");
    let fraction = body["fraction"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&fraction));

    // The job is the table's computation; a second request joins it (still 503, one job).
    let r = s.client.get(s.url(&job)).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let r = s.client.get(&url).send().await.unwrap();
    if r.status() == 503 {
        let again = problem(r, 503).await;
        assert_eq!(again["job"], job.as_str());
    }

    // Retry until the picture comes.
    let t0 = Instant::now();
    let png = loop {
        let r = s.client.get(&url).send().await.unwrap();
        if r.status() == 200 {
            break r.bytes().await.unwrap();
        }
        assert_eq!(r.status(), 503);
        assert!(t0.elapsed() < Duration::from_secs(60), "never ready");
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    assert_eq!(decode_png(&png).0, 32);
    let m = s.metrics().await;
    // The ring table and the whole-sphere table.
    assert_eq!(metric(&m, "glory_tables_computed_total"), 2.0);
    assert!(metric(&m, "glory_render_requests_total{outcome=\"computing\"}") >= 1.0);
    s.stop().await;
}

/// A grid on which the sunlight forms no white, and a tolerance out of range, are refused up
/// front, at their own parameter, before any table is built.
#[tokio::test]
async fn a_grid_that_forms_no_white_and_a_bad_tolerance_are_refused_before_any_table() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), 1e-12, |_| {}).await;
    for (query, pointer, allowed) in [
        ("wavelengths_nm=550,560", "/wavelengths_nm", "380 to 780 nm"),
        (
            "wavelengths_nm=380:480:5",
            "/wavelengths_nm",
            "380 to 780 nm",
        ),
        ("tolerance=0", "/tolerance", "1e-6 to 0.1"),
        ("tolerance=1e308", "/tolerance", "1e-6 to 0.1"),
    ] {
        let r = s
            .client
            .get(s.url(&format!("/v1/render.png?width=32&height=24&{query}")))
            .send()
            .await
            .unwrap();
        let body = problem(r, 422).await;
        assert_eq!(body["pointer"], pointer, "{query}: {body}");
        assert!(
            body["allowed"].as_str().unwrap().contains(allowed),
            "{query}: {body}"
        );
        let detail = body["detail"].as_str().unwrap();
        assert!(
            !detail.contains("0000000000") && detail.len() < 400,
            "{query}: {body}"
        );
    }
    let m = s.metrics().await;
    assert_eq!(metric(&m, "glory_tables_computed_total"), 0.0, "{m}");
    assert_eq!(metric(&m, "glory_compute_queue_depth"), 0.0, "{m}");
    s.stop().await;
}
