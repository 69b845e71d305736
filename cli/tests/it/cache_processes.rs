//! Several `glory` processes on one cache directory, and `glory lut fetch`, against a real server
//! on loopback (the exact builder): one valid entry, no temporary files, the server's one
//! computation for all.

use glory_client::{ServerOptions, Tables};
use glory_tests::{TestServer, file_names as names, local, mono_spec as spec};

fn server(url: &str) -> glory_client::Server {
    glory_client::Server::new(url, ServerOptions::default()).unwrap()
}

/// Runs `glory` `n` times at once with `args(i)`.
fn glory_at_once(n: usize, args: impl Fn(usize) -> Vec<String>) -> Vec<std::process::Output> {
    let children: Vec<_> = (0..n)
        .map(|i| {
            crate::glory_command()
                .args(args(i))
                .env_remove("GLORY_SERVER")
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    children
        .into_iter()
        .map(|c| c.wait_with_output().unwrap())
        .collect()
}

#[test]
fn eight_glory_processes_on_one_cache_dir_leave_one_valid_entry_and_no_temp_files() {
    let srv = TestServer::start(|_| {});
    let s = spec("420,520,620");
    let (id, bytes) = local(&s);
    for server in [Some(srv.url.clone()), None] {
        let cache = tempfile::tempdir().unwrap();
        let out = tempfile::tempdir().unwrap();
        let outs = glory_at_once(8, |i| {
            let mut a: Vec<String> = [
                "lut",
                "build",
                "--distribution",
                "mono:r_um=1",
                "--wavelengths-nm",
                "420,520,620",
                "--angles-deg",
                "170:180:5",
                "--cache-dir",
                cache.path().to_str().unwrap(),
                "-o",
            ]
            .map(String::from)
            .to_vec();
            a.push(
                out.path()
                    .join(format!("{i}.glorylut"))
                    .display()
                    .to_string(),
            );
            if let Some(u) = &server {
                a.extend(["--server".into(), u.clone()]);
            }
            a
        });
        for o in &outs {
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let line = String::from_utf8_lossy(&o.stdout);
            assert!(line.starts_with(id.as_str()), "{line}");
        }
        assert_eq!(names(cache.path()), vec![format!("{id}.glorylut")]);
        assert_eq!(
            std::fs::read(cache.path().join(format!("{id}.glorylut"))).unwrap(),
            bytes
        );
        for i in 0..8 {
            assert_eq!(
                std::fs::read(out.path().join(format!("{i}.glorylut"))).unwrap(),
                bytes
            );
        }
    }
    // The server computed the table once for the eight (its requests share one computation).
    assert_eq!(srv.metric("glory_tables_computed_total"), 1.0);
}

#[test]
fn glory_lut_fetch_writes_a_table_by_id_from_the_server() {
    let srv = TestServer::start(|_| {});
    let s = spec("430,530,630");
    let (id, bytes) = local(&s);
    // Put it on the server, then fetch it by id with a fresh cache.
    Tables::offline()
        .with_server(server(&srv.url))
        .get(&s, &|_| {})
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("t.glorylut");
    let cache = dir.path().join("cache");
    let o = glory_at_once(1, |_| {
        vec![
            "lut".into(),
            "fetch".into(),
            id.to_string(),
            "--server".into(),
            srv.url.clone(),
            "--cache-dir".into(),
            cache.display().to_string(),
            "-o".into(),
            file.display().to_string(),
        ]
    })
    .remove(0);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("from the server"));
    assert_eq!(std::fs::read(&file).unwrap(), bytes);
    assert_eq!(names(&cache), vec![format!("{id}.glorylut")]);
}
