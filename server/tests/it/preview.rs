//! `GET /v1/preview.png` and the public mode over real HTTP with the real table source: an
//! uncached picture is previewed from quick approximate tables (van de Hulst's backscatter form
//! inside its measured domain, the exact engine at a few wavelengths outside it), labelled, never
//! cached or stored; a preview over its budget is refused; once the exact tables exist the
//! preview is the exact picture.

use std::sync::Arc;

use crate::support::{TestServer, metric, problem};
use glory_server::lut_source::LutSource;
use glory_server::source::TableSource;

/// A small picture: 64 × 48, its table sized by the scene (21 wavelengths or more), 4 µm droplets
/// (size parameters below van de Hulst's 30 at red light, so its ring table falls back).
const SMALL: &str = "width=64&height=48&distribution=gamma:reff_um%3D4,veff%3D0.05&fov_deg=30";

/// A narrow view of 10 µm fog droplets: every angle within 10° of backscatter and size
/// parameters 30–250, inside van de Hulst's measured domain.
const NARROW: &str = "width=48&height=36&fov_deg=12&distribution=gamma:reff_um%3D10,veff%3D0.01";

fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(bytes);
    let mut reader = dec.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a frame");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The exact picture's tables' estimated seconds, as the server's source prices them.
fn exact_seconds(query: &str) -> f64 {
    let spec: glory_render::picture::PictureSpec = serde_urlencoded::from_str(query).unwrap();
    let plan = glory_render::picture::plan(&spec).unwrap();
    plan.tables()
        .into_iter()
        .map(|t| LutSource.prepare(t).unwrap().estimated_seconds)
        .sum()
}

fn header<'a>(r: &'a reqwest::Response, name: &str) -> Option<&'a str> {
    r.headers().get(name).map(|v| v.to_str().unwrap())
}

/// Public mode without a token: the exact picture is refused (403, with a `preview` link) and
/// computes nothing; the preview is an approximate PNG, labelled with each table's method,
/// `no-store`, without an `ETag`, and neither it nor its tables are kept: a second request
/// approximates again, and no table is listed, stored or served.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn public_mode_previews_uncached_pictures_and_stores_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start_with_source(dir.path(), Arc::new(LutSource), |c| {
        c.public = true;
    })
    .await;
    let r = s
        .client
        .get(s.url(&format!("/v1/render.png?{SMALL}")))
        .send()
        .await
        .unwrap();
    let p = problem(r, 403).await;
    assert_eq!(p["type"], "urn:glory:problem:public-mode", "{p}");
    let link = p["preview"].as_str().unwrap().to_string();
    assert_eq!(link, format!("/v1/preview.png?{SMALL}"));
    // A table POSTed is refused the same way.
    let body = serde_json::json!({"distribution": "gamma:reff_um=4,veff=0.05",
        "wavelengths_nm": "550", "angles_deg": "170:180:11"});
    problem(s.post(&body, None).await, 403).await;

    let mut hashes = Vec::new();
    for _ in 0..2 {
        let r = s.client.get(s.url(&link)).send().await.unwrap();
        assert_eq!(r.status(), 200, "{:?}", r.text().await);
        assert_eq!(header(&r, "glory-preview"), Some("approximate"));
        assert_eq!(header(&r, "cache-control"), Some("no-store"));
        assert_eq!(header(&r, "etag"), None);
        assert_eq!(header(&r, "content-type"), Some("image/png"));
        // The ring table (outside van de Hulst's domain: 4 µm drops) and the whole-sphere
        // table, each by the exact engine at few wavelengths and a coarse tolerance.
        let methods = header(&r, "glory-preview-method").unwrap().to_string();
        let parts: Vec<&str> = methods.split("; ").collect();
        assert_eq!(parts.len(), 2, "{methods}");
        assert!(
            parts.iter().all(|m| m.starts_with("exact-wavelengths ")),
            "{methods}"
        );
        let estimated: f64 = header(&r, "glory-preview-estimate-seconds")
            .unwrap()
            .parse()
            .unwrap();
        // Quick: a fraction of the exact tables' estimate.
        let exact = exact_seconds(SMALL);
        assert!(
            estimated > 0.0 && estimated < exact / 2.0,
            "preview {estimated} s, exact {exact} s"
        );
        let tables = header(&r, "glory-tables").unwrap().to_string();
        let (w, h, px) = decode_png(&r.bytes().await.unwrap());
        assert_eq!((w, h), (64, 48));
        assert!(px.iter().max() > px.iter().min(), "a blank picture");
        hashes.push(px);
        // Nothing approximate is a table: the ids named are not served, listed or stored.
        for id in tables.split('+') {
            let r = s
                .client
                .get(s.url(&format!("/v1/luts/{id}")))
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), 404, "{id}");
        }
    }
    assert_eq!(hashes[0], hashes[1], "the same approximation twice");
    let list: serde_json::Value = s
        .client
        .get(s.url("/v1/luts"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list["items"].as_array().unwrap().len(), 0, "{list}");
    let m = s.metrics().await;
    assert_eq!(metric(&m, "glory_tables_computed_total"), 0.0);
    assert_eq!(
        metric(&m, "glory_render_requests_total{outcome=\"previewed\"}"),
        2.0
    );
    let stored = std::fs::read_dir(dir.path().join("luts"))
        .map(|d| d.count())
        .unwrap_or(0);
    assert_eq!(stored, 0, "a table was stored");
    s.stop().await;

    // Once the exact tables exist (a computing server on the same store), the preview is the
    // exact picture, with its tag.
    let s = TestServer::start_with_source(dir.path(), Arc::new(LutSource), |c| {
        c.inline_seconds = 600.0
    })
    .await;
    let exact = s
        .client
        .get(s.url(&format!("/v1/render.png?{SMALL}")))
        .send()
        .await
        .unwrap();
    assert_eq!(exact.status(), 200);
    let etag = header(&exact, "etag").unwrap().to_string();
    let exact_px = decode_png(&exact.bytes().await.unwrap()).2;
    // The approximation is close to the exact picture but not it.
    assert_ne!(exact_px, hashes[0]);
    let r = s.client.get(s.url(&link)).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(header(&r, "glory-preview"), Some("exact"));
    assert_eq!(header(&r, "etag"), Some(etag.as_str()));
    assert_eq!(decode_png(&r.bytes().await.unwrap()).2, exact_px);
    s.stop().await;
}

/// Inside its measured domain and the preview's limit the ring table is van de Hulst's form; a
/// preview estimated over
/// `--preview-seconds` is refused with a problem naming both methods' reasons (never a NaN
/// picture); with a token, an anonymous picture refused for want of it links its preview.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn van_de_hulst_inside_its_domain_and_a_refusal_beyond_the_budget() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start_with_source(dir.path(), Arc::new(LutSource), |c| {
        c.auth_token = Some("a-long-random-token".into());
        c.anonymous = Some(glory_server::config::AnonymousMode::Cached);
        // Van de Hulst's form costs more than the exact fallback here (BENCHMARKS.md): allow it.
        c.preview_seconds = 600.0;
    })
    .await;
    let r = s
        .client
        .get(s.url(&format!("/v1/render.png?{NARROW}")))
        .send()
        .await
        .unwrap();
    let p = problem(r, 401).await;
    assert_eq!(p["preview"], format!("/v1/preview.png?{NARROW}"), "{p}");
    let r = s
        .client
        .get(s.url(&format!("/v1/preview.png?{NARROW}")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200, "{:?}", r.text().await);
    assert_eq!(header(&r, "glory-preview"), Some("approximate"));
    let methods = header(&r, "glory-preview-method").unwrap().to_string();
    assert!(
        methods.starts_with("van-de-hulst panel_dx=1; exact-wavelengths "),
        "{methods}"
    );
    let (w, h, px) = decode_png(&r.bytes().await.unwrap());
    assert_eq!((w, h), (48, 36));
    assert!(px.iter().max() > px.iter().min());
    assert_eq!(s.metric("glory_tables_computed_total").await, 0.0);
    s.stop().await;

    // No quick method within a microsecond: refused, naming van de Hulst's domain and the
    // fallback's estimate.
    let s = TestServer::start_with_source(dir.path(), Arc::new(LutSource), |c| {
        c.public = true;
        c.preview_seconds = 1e-6;
    })
    .await;
    let r = s
        .client
        .get(s.url(&format!("/v1/preview.png?{SMALL}")))
        .send()
        .await
        .unwrap();
    let p = problem(r, 422).await;
    assert_eq!(p["type"], "urn:glory:problem:no-preview", "{p}");
    let detail = p["detail"].as_str().unwrap();
    assert!(detail.contains("van-de-hulst is not valid"), "{detail}");
    assert!(detail.contains("size parameter"), "{detail}");
    assert!(detail.contains("1e-6 s"), "{detail}");
    // A bad parameter is the render route's problem, naming it.
    let r = s
        .client
        .get(s.url("/v1/preview.png?width=0"))
        .send()
        .await
        .unwrap();
    assert_eq!(problem(r, 422).await["pointer"], "/width");
    s.stop().await;
}
