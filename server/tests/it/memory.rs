//! Memory bounded end to end: the real `glory-server` binary as a child process, four heavy
//! tables asked for at once, and the child's peak resident set (`VmHWM`) above what it held
//! before. Under a compute memory budget that holds one of them (by the builder's estimated peak)
//! the peak stays under the budget; the same four are measured without the budget too, and
//! their peak must be clearly higher, so that the budget is seen to be what holds it.
//!
//! The setup makes the difference large: four tables at once (with three, whose peaks overlapped
//! only sometimes, the two peaks were close in some runs), each of two wavelengths (one group of
//! the builder: one peak per build, not one per group at phases that drift apart), identical in
//! work (four temperatures), on the two build threads the peak-memory model was fitted with.
//! Measured (BENCHMARKS.md §13 and the suite): 54–64 MB with the budget of 81 MB, 78–123 MB
//! without.
use std::io::BufRead;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use glory_server::lut_source::peak_bytes_of;
use serde_json::{Value, json};

/// One table per temperature, asked for at once.
const TEMPERATURES: [u32; 4] = [10, 11, 12, 13];

/// The tables: 2 wavelengths × 901 angles of fog droplets (about 65 MB at the peak of one, a few
/// seconds to build), one per temperature.
fn body(t: u32) -> Value {
    json!({"distribution": "gamma:reff_um=10,veff=0.05", "wavelengths_nm": "450,650",
           "angles_deg": "90:180:901", "tolerance": 1e-2, "temperature_c": t, "precision": "f32"})
}

fn vm_hwm_bytes(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    let kb: u64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    kb * 1024
}

struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The peak resident set, bytes, that a fresh server reaches above its start while it builds the
/// tables at once under a compute memory budget of `budget` bytes.
async fn peak_of_all(budget: u64) -> u64 {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_glory-server"))
        .args(["--listen", "127.0.0.1:0", "--store"])
        .arg(dir.path())
        .args([
            "--inline-seconds",
            "0",
            "--workers",
            "4",
            "--compute-threads",
            "2",
        ])
        .arg("--compute-memory-budget-bytes")
        .arg(budget.to_string())
        .args(["--log-format", "json"])
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id();
    // The address from the log line `glory-server listening` (its `addr` field); the rest of
    // the log is read and dropped, so that the server never blocks on a full pipe.
    let stdout = child.stdout.take().unwrap();
    let server = Server(child);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stdout).lines() {
            let Ok(line) = line else { return };
            if let Ok(v) = serde_json::from_str::<Value>(&line) {
                if let Some(a) = v["fields"]["addr"].as_str() {
                    let _ = tx.send(a.to_string());
                }
            }
        }
    });
    let addr = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("the server says where it listens");
    let base = format!("http://{addr}");
    let http = reqwest::Client::new();
    let before = vm_hwm_bytes(pid);
    let mut jobs = Vec::new();
    for t in TEMPERATURES {
        let r = http
            .post(format!("{base}/v1/luts"))
            .json(&body(t))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 202);
        jobs.push(r.headers()["location"].to_str().unwrap().to_string());
    }
    let t0 = Instant::now();
    for job in &jobs {
        loop {
            let v: Value = http
                .get(format!("{base}{job}"))
                .send()
                .await
                .unwrap()
                .json()
                .await
                .unwrap();
            if v["state"] == "done" {
                break;
            }
            assert_ne!(v["state"], "failed", "{v}");
            assert!(t0.elapsed() < Duration::from_secs(300), "not done: {v}");
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }
    let peak = vm_hwm_bytes(pid) - before;
    drop(server);
    peak
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_heavy_build_stays_under_the_compute_memory_budget() {
    if !std::path::Path::new("/proc/self/status").exists() {
        eprintln!("skipped: no /proc (VmHWM is Linux's)");
        return;
    }
    let plan =
        glory_request::prepare(&glory_request::TableSpec::from_body(&body(10)).unwrap()).unwrap();
    let one = peak_bytes_of(&plan);
    // Room for one at a time.
    let budget = one.ceil() as u64;
    let bounded = peak_of_all(budget).await;
    // Without the budget (ten times larger), the same four side by side.
    let unbounded = peak_of_all(10 * budget).await;
    eprintln!(
        "estimate of one table {one:.0} bytes, budget {budget}: peak {bounded} bytes with it, \
         {unbounded} without"
    );
    assert!(
        bounded <= budget,
        "peak {bounded} bytes over the budget {budget} (one table estimated at {one:.0})"
    );
    // The budget is what holds the peak: without it the same four reach a clearly higher one
    // (1.44–2.2× in the runs of BENCHMARKS.md §13 and of the suite). Whether that higher peak also
    // passes the budget depends on how the four builds' peaks overlap, which the scheduler of a
    // loaded machine decides (78 MB against the budget of 81 MB in one suite run), so it is not
    // asserted.
    assert!(
        unbounded as f64 > 1.2 * bounded as f64,
        "without the budget the peak {unbounded} bytes is not clearly above the {bounded} bytes \
         with it: the budget made no difference"
    );
}
