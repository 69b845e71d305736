//! The page `GET /` in headless Chromium (Debian's `/usr/bin/chromium`, or `GLORY_CHROMIUM`),
//! against the real server with the real table source on loopback.
//!
//! Chromium is driven through the DevTools protocol over `--remote-debugging-pipe` (JSON
//! messages separated by NUL bytes on file descriptors 3 and 4), so no WebSocket client is
//! needed. The test opens the page with parameters in its hash, waits for the picture (through
//! the page's retries while the table is computed: `--inline-seconds 0` makes the first answer a
//! 503), moves the sun-elevation slider, and checks that the page loaded a different picture.
//! Without Chromium the test skips with one line (and fails under `GLORY_REQUIRE_ALL=1`).

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use crate::support::TestServer;
use glory_server::lut_source::LutSource;
use serde_json::{Value, json};

struct Browser {
    child: Child,
    to: ChildStdin,
    from: Receiver<Value>,
    next_id: u64,
    session: Option<String>,
    _profile: tempfile::TempDir,
}

fn chromium() -> Option<String> {
    glory_testkit::program(
        "GLORY_CHROMIUM",
        &["/usr/bin/chromium", "/usr/bin/chromium-browser", "chromium"],
        "scripts/test.sh installs Debian's chromium",
    )
    .map(|p| p.display().to_string())
}

impl Browser {
    fn launch(binary: &str) -> Browser {
        let profile = tempfile::tempdir().unwrap();
        let log = std::fs::File::create(profile.path().join("chromium.log")).unwrap();
        let mut child = Command::new("sh")
            // fd 3: what Chromium reads (our stdin pipe); fd 4: what it writes (our stdout pipe).
            .arg("-c")
            .arg("exec \"$0\" \"$@\" 3<&0 4>&1 0</dev/null 1>&2")
            .arg(binary)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--remote-debugging-pipe",
            ])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .arg("about:blank")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(log)
            .spawn()
            .expect("chromium starts");
        let to = child.stdin.take().unwrap();
        let out = child.stdout.take().unwrap();
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            let mut r = BufReader::new(out);
            loop {
                let mut buf = Vec::new();
                match r.read_until(0, &mut buf) {
                    Ok(0) | Err(_) => return,
                    Ok(_) => {
                        if buf.last() == Some(&0) {
                            buf.pop();
                        }
                        if let Ok(v) = serde_json::from_slice::<Value>(&buf)
                            && tx.send(v).is_err()
                        {
                            return;
                        }
                    }
                }
            }
        });
        Browser {
            child,
            to,
            from: rx,
            next_id: 1,
            session: None,
            _profile: profile,
        }
    }

    /// Sends one command (to the attached page once there is one) and waits for its answer.
    fn call(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        let mut msg = json!({"id": id, "method": method, "params": params});
        if let Some(s) = &self.session {
            msg["sessionId"] = json!(s);
        }
        let mut bytes = serde_json::to_vec(&msg).unwrap();
        bytes.push(0);
        self.to.write_all(&bytes).unwrap();
        self.to.flush().unwrap();
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let v = self
                .from
                .recv_timeout(left)
                .unwrap_or_else(|_| panic!("chromium did not answer {method}"));
            if v["id"] == id {
                assert!(v.get("error").is_none(), "{method}: {v}");
                return v["result"].clone();
            }
        }
    }

    /// Opens `url` in a new page and talks to that page from now on.
    fn open(&mut self, url: &str) {
        let t = self.call("Target.createTarget", json!({"url": url}));
        let target = t["targetId"].as_str().unwrap().to_string();
        let s = self.call(
            "Target.attachToTarget",
            json!({"targetId": target, "flatten": true}),
        );
        self.session = Some(s["sessionId"].as_str().unwrap().to_string());
    }

    /// The value of a JavaScript expression in the page.
    fn eval(&mut self, expr: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({"expression": expr, "returnByValue": true, "awaitPromise": true}),
        );
        assert!(r.get("exceptionDetails").is_none(), "{expr}: {r}");
        r["result"]["value"].clone()
    }

    /// Polls a JavaScript expression until `done` holds for its value.
    fn wait_for_value(&mut self, what: &str, expr: &str, done: impl Fn(&Value) -> bool) -> Value {
        let t0 = Instant::now();
        loop {
            let v = self.eval(expr);
            if done(&v) {
                return v;
            }
            assert!(t0.elapsed() < Duration::from_secs(60), "{what}: still {v}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Polls the picture's state until `done` holds for it.
    fn wait_for(&mut self, what: &str, timeout: Duration, done: impl Fn(&Value) -> bool) -> Value {
        let t0 = Instant::now();
        let mut seen_computing = false;
        loop {
            let v = self.eval(
                "(() => { const i = document.getElementById('picture'); \
                  if (!i) return {state: 'no page yet'}; \
                  return {state: i.dataset.state, hash: i.dataset.hash || null, \
                          query: i.dataset.query || null, retries: Number(i.dataset.retries || 0), \
                          w: i.naturalWidth, h: i.naturalHeight, \
                          status: document.getElementById('status').textContent, \
                          error: document.getElementById('status').className === 'error', \
                          busy: !document.getElementById('busy').hidden, \
                          cancel: !document.getElementById('cancel').classList.contains('hidden'), \
                          hash_of_page: location.hash}; })()",
            );
            if v["state"] == "computing" {
                seen_computing = true;
                // While the table is computed the last picture stays, under a progress bar with
                // Cancel, and the picture is never a broken image.
                assert_eq!(v["busy"], true, "{what}: {v}");
                assert_eq!(v["cancel"], true, "{what}: {v}");
            }
            if done(&v) {
                let mut v = v;
                v["seen_computing"] = json!(seen_computing);
                return v;
            }
            assert!(t0.elapsed() < timeout, "{what}: still {v}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_shows_a_new_picture_when_a_slider_moves() {
    let Some(binary) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    // Every table that is not ready answers 503 at once: the page must retry.
    let server =
        TestServer::start_with_source(dir.path(), Arc::new(LutSource), |c| c.inline_seconds = 0.0)
            .await;
    let base = server.base.clone();

    // The page itself.
    let page = reqwest::get(format!("{base}/")).await.unwrap();
    assert_eq!(page.status(), 200);
    assert_eq!(page.headers()["content-type"], "text/html; charset=utf-8");
    let html = page.text().await.unwrap();
    assert!(html.contains("<option value=\"fog\""));
    assert!(html.contains("/openapi.yaml"));

    let url = format!(
        "{base}/#width=64&height=48&wavelengths_nm=450,550,650&reff_um=4&veff=0.05&fov_deg=30\
         &sun_elevation_deg=15"
    );
    let result = tokio::task::spawn_blocking(move || {
        let mut b = Browser::launch(&binary);
        b.open(&url);
        let first = b.wait_for("the first picture", Duration::from_secs(240), |v| {
            v["state"] == "loaded"
        });
        assert_eq!(
            (first["w"].as_u64(), first["h"].as_u64()),
            (Some(64), Some(48))
        );
        assert!(first["retries"].as_u64().unwrap() >= 1, "{first}");
        assert!(first["seen_computing"].as_bool().unwrap() || first["retries"].as_u64() >= Some(1));
        assert!(
            first["query"]
                .as_str()
                .unwrap()
                .contains("sun_elevation_deg=15")
        );
        let hash1 = first["hash"].as_str().unwrap().to_string();

        // Beside the picture: the table's P11 against γ, the first ring, the picture's colour
        // strip and a link to the table.
        let side = b.wait_for_value(
            "the table's plot",
            "(() => ({points: Number(document.getElementById('p11').dataset.points || 0), \
               ring: document.getElementById('ring').dataset.ringDeg, \
               columns: Number(document.getElementById('strip').dataset.columns || 0), \
               download: document.getElementById('download').getAttribute('href')}))()",
            |v| v["points"].as_u64() > Some(0),
        );
        assert!(
            side["download"]
                .as_str()
                .unwrap()
                .starts_with("/v1/luts/"),
            "{side}"
        );
        assert_eq!(side["columns"], 32, "{side}");
        let ring: f64 = side["ring"].as_str().unwrap().parse().unwrap();
        // 4 µm drops at 550 nm: the first bright ring lies a few degrees out (γ ≈ 0.6 λ/r rad).
        assert!((2.0..12.0).contains(&ring), "{side}");

        // Move the sun-elevation slider as a person would.
        b.eval(
            "(() => { const e = document.getElementById('sun_elevation_deg'); e.value = '30'; \
              e.dispatchEvent(new Event('input', {bubbles: true})); return true; })()",
        );
        let second = b.wait_for("the second picture", Duration::from_secs(120), |v| {
            v["state"] == "loaded" && v["hash"].as_str().is_some_and(|h| h != hash1)
        });
        assert_eq!(
            (second["w"].as_u64(), second["h"].as_u64()),
            (Some(64), Some(48))
        );
        assert!(
            second["query"]
                .as_str()
                .unwrap()
                .contains("sun_elevation_deg=30"),
            "{second}"
        );
        assert!(
            second["hash_of_page"]
                .as_str()
                .unwrap()
                .contains("sun_elevation_deg=30")
        );

        // A bad parameter is shown as the server's problem.
        b.eval(
            "(() => { const e = document.getElementById('wavelengths_nm'); e.value = '300:700:5'; \
              e.dispatchEvent(new Event('input', {bubbles: true})); return true; })()",
        );
        let bad = b.wait_for("the error", Duration::from_secs(30), |v| {
            v["state"] == "error"
        });
        assert!(bad["error"].as_bool().unwrap());
        assert!(
            bad["status"].as_str().unwrap().contains("wavelengths_nm"),
            "{bad}"
        );

        // Choosing a preset gives the controls its values and the picture its droplets.
        b.eval(
            "(() => { const e = document.getElementById('wavelengths_nm'); e.value = '450,550,650'; \
              e.dispatchEvent(new Event('input', {bubbles: true})); \
              const p = document.getElementById('preset'); p.value = 'fog-thin'; \
              p.dispatchEvent(new Event('input', {bubbles: true})); return true; })()",
        );
        let preset = b.wait_for("the preset's picture", Duration::from_secs(240), |v| {
            v["state"] == "loaded" && v["query"].as_str().is_some_and(|q| q.contains("fog-thin"))
        });
        let q = preset["query"].as_str().unwrap();
        assert!(!q.contains("distribution="), "{q}");
        assert!(!q.contains("sun_elevation_deg="), "{q}");
        let reff = b.eval("document.getElementById('reff_um').value");
        assert_eq!(reff, "6", "the fog-thin preset's droplets");
        (first, second)
    })
    .await;
    server.stop().await;
    let (first, second) = result.expect("the browser part passed");
    eprintln!("first: {first}\nsecond: {second}");
}

/// While a long table computes, the page shows the picture's approximate preview under a
/// progress bar with Cancel; clicking Cancel cancels the job (`DELETE /v1/jobs/{id}`: the job
/// ends `cancelled`), stops the retries and leaves the page usable: a next picture loads.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_previews_a_computing_picture_and_cancels_its_job() {
    let Some(binary) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let server = TestServer::start_with_source(dir.path(), Arc::new(LutSource), |c| {
        c.inline_seconds = 0.0;
        c.preview_seconds = 30.0;
    })
    .await;
    let base = server.base.clone();
    // 10 µm droplets at 81 wavelengths, a 30° view: a ring table of a minute or more here, and
    // outside van de Hulst's 10° (the preview's tables are the exact engine at 6 wavelengths).
    let url = format!(
        "{base}/#width=64&height=48&wavelengths_nm=380:780:81&reff_um=10&veff=0.05&fov_deg=30"
    );
    let b_base = base.clone();
    let handle = tokio::runtime::Handle::current();
    let result = tokio::task::spawn_blocking(move || {
        let mut b = Browser::launch(&binary);
        b.open(&url);
        let shown = b.wait_for_value(
            "the approximate preview while the table computes",
            "(() => { const i = document.getElementById('picture'); if (!i) return {}; \
               return {preview: i.dataset.preview || null, state: i.dataset.state, w: i.naturalWidth, \
               note: document.getElementById('previewNote').textContent, \
               busy: !document.getElementById('busy').hidden, \
               cancel: !document.getElementById('cancel').classList.contains('hidden'), \
               job: typeof job === 'string' ? job : null}; })()",
            |v| v["preview"] == "approximate" && v["job"].is_string(),
        );
        assert_eq!(shown["state"], "computing", "{shown}");
        assert_eq!(shown["w"], 64, "{shown}");
        assert_eq!((&shown["busy"], &shown["cancel"]), (&json!(true), &json!(true)));
        assert!(
            shown["note"]
                .as_str()
                .unwrap()
                .starts_with("approximate preview (exact-wavelengths"),
            "{shown}"
        );
        let job = shown["job"].as_str().unwrap().to_string();
        b.eval("(() => { document.getElementById('cancel').click(); return true; })()");
        let cancelled = b.wait_for("the cancelled state", Duration::from_secs(30), |v| {
            v["state"] == "cancelled"
        });
        assert_eq!(cancelled["busy"], false, "{cancelled}");
        assert_eq!(cancelled["error"], false, "{cancelled}");
        assert!(
            cancelled["status"].as_str().unwrap().starts_with("cancelled"),
            "{cancelled}"
        );
        // The job ends cancelled.
        let t0 = Instant::now();
        let state = loop {
            let v: Value = handle.block_on(async {
                reqwest::get(format!("{b_base}{job}"))
                    .await
                    .unwrap()
                    .json()
                    .await
                    .unwrap()
            });
            if v["state"] != "running" && v["state"] != "queued" {
                break v;
            }
            assert!(t0.elapsed() < Duration::from_secs(60), "still {v}");
            std::thread::sleep(Duration::from_millis(200));
        };
        assert_eq!(state["state"], "cancelled", "{state}");
        // No retry loop after Cancel.
        let retries = cancelled["retries"].as_u64();
        std::thread::sleep(Duration::from_secs(3));
        let later = b.wait_for("still cancelled", Duration::from_secs(5), |_| true);
        assert_eq!(later["state"], "cancelled", "{later}");
        assert_eq!(later["retries"].as_u64(), retries, "{later}");
        // A next, small picture loads.
        b.eval(
            "(() => { const e = document.getElementById('wavelengths_nm'); e.value = '450,550,650'; \
              e.dispatchEvent(new Event('input', {bubbles: true})); \
              const r = document.getElementById('reff_um'); r.value = '4'; \
              r.dispatchEvent(new Event('input', {bubbles: true})); return true; })()",
        );
        let next = b.wait_for("the next picture", Duration::from_secs(240), |v| {
            v["state"] == "loaded"
        });
        let preview = b.eval("document.getElementById('picture').dataset.preview");
        assert_eq!(preview, "", "the exact picture is not marked as a preview");
        (state, next)
    })
    .await;
    server.stop().await;
    let (state, next) = result.expect("the browser part passed");
    eprintln!("job: {state}\nnext: {next}");
}
