//! # glory-testkit: what glory's tests share
//!
//! Some tests drive programs nobody here wrote: Python with colour-science or miepython, Chromium,
//! nginx, SeaweedFS. A plain `cargo test` on a machine with only the Rust toolchain must still pass,
//! so such a test *skips* when its program is missing, printing one line that says what is missing
//! and how `scripts/test.sh` provides it. The full suite (`scripts/test.sh`, which `.ci/run` runs)
//! sets `GLORY_REQUIRE_ALL=1`, and there a missing program is an error, never a skip.
//!
//! ```no_run
//! // In a test: returns early (one line on stderr) when the interpreter is missing, panics under
//! // GLORY_REQUIRE_ALL=1.
//! let Some(python) = glory_testkit::python(&["msgpack", "zstandard"]) else { return };
//! ```

use std::path::{Path, PathBuf};
use std::process::Command;

/// The variable that turns every skip into a failure (set by `scripts/test.sh`).
pub const REQUIRE_ALL: &str = "GLORY_REQUIRE_ALL";

/// Whether a missing outside program must fail the test rather than skip it.
pub fn require_all() -> bool {
    std::env::var(REQUIRE_ALL).is_ok_and(|v| !v.is_empty() && v != "0")
}

/// Skips the calling test (one line on stderr) or, under [`REQUIRE_ALL`], fails it. `what` says what
/// is missing; `how` how to get it. Always returns `None`, so that a finder can end in it.
pub fn missing<T>(what: &str, how: &str) -> Option<T> {
    let line = format!("{what} is missing: {how}");
    if require_all() {
        panic!("{line} ({REQUIRE_ALL} is set, so a missing program is an error)");
    }
    // Straight to the process's stderr: the test harness captures `eprintln!` of passing tests,
    // and a skip must be seen.
    let _ = std::io::Write::write_all(
        &mut std::io::stderr(),
        format!("skipped: {line}\n").as_bytes(),
    );
    None
}

/// The workspace root (the folder holding the top `Cargo.toml`).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("testkit sits inside the workspace")
        .to_path_buf()
}

/// The default venv of `scripts/test.sh` (`$GLORY_VENV`, else `~/.cache/glory/venv`).
pub fn default_venv() -> Option<PathBuf> {
    if let Some(v) = std::env::var_os("GLORY_VENV").filter(|v| !v.is_empty()) {
        return Some(PathBuf::from(v));
    }
    let cache = std::env::var_os("XDG_CACHE_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(cache.join("glory").join("venv"))
}

/// A Python interpreter that can import every module in `modules`: `$GLORY_PYTHON`, else the venv
/// `scripts/test.sh` makes, else `python3`. Skips (or fails under [`REQUIRE_ALL`]) when none can.
pub fn python(modules: &[&str]) -> Option<PathBuf> {
    let mut candidates: Vec<PathBuf> = Vec::new();
    if let Some(p) = std::env::var_os("GLORY_PYTHON").filter(|p| !p.is_empty()) {
        candidates.push(PathBuf::from(p));
    } else {
        if let Some(v) = default_venv() {
            candidates.push(v.join("bin").join("python"));
        }
        candidates.push(PathBuf::from("python3"));
    }
    let import = if modules.is_empty() {
        "pass".to_string()
    } else {
        format!("import {}", modules.join(", "))
    };
    for c in &candidates {
        let ok = Command::new(c)
            .args(["-c", &import])
            .output()
            .is_ok_and(|o| o.status.success());
        if ok {
            return Some(c.clone());
        }
    }
    missing(
        &format!("a Python that imports {}", modules.join(", ")),
        "scripts/test.sh installs scripts/requirements-test.txt into a venv (or set GLORY_PYTHON)",
    )
}

/// The first existing program among `$env_var` and `candidates` (absolute paths, or names looked up
/// on `PATH`). Skips (or fails under [`REQUIRE_ALL`]) when none exists; `how` says how to get it.
pub fn program(env_var: &str, candidates: &[&str], how: &str) -> Option<PathBuf> {
    if let Some(p) = std::env::var_os(env_var).filter(|p| !p.is_empty()) {
        let p = PathBuf::from(p);
        if p.is_file() {
            return Some(p);
        }
        return missing(&format!("{} (from {env_var})", p.display()), how);
    }
    for c in candidates {
        if let Some(p) = find_program(c) {
            return Some(p);
        }
    }
    missing(&candidates.join(" or "), how)
}

/// `name` as a path if it names a file, else looked up on `PATH`.
pub fn find_program(name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.components().count() > 1 {
        return p.is_file().then(|| p.to_path_buf());
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|f| f.is_file())
}

/// The project's shared/ folder (reference data): `$GLORY_SHARED`, or `../shared` beside the
/// workspace root (where CI puts it). Skips (or fails under [`REQUIRE_ALL`]) when neither exists.
pub fn shared_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("GLORY_SHARED").filter(|p| !p.is_empty()) {
        Some(p) => PathBuf::from(p),
        None => workspace_root()
            .parent()
            .expect("the workspace has a parent folder")
            .join("shared"),
    };
    if dir.join("reference").is_dir() {
        Some(dir)
    } else {
        missing(
            &format!("the project's shared/ folder ({})", dir.display()),
            "CI lays it beside the repository; elsewhere set GLORY_SHARED",
        )
    }
}

/// What a Python check printed and how it ended.
#[derive(Debug)]
pub struct PythonRun {
    pub status: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `script` with `python`, writing `input` as JSON to a temporary file given as the script's
/// first argument (followed by `args`). Panics if the interpreter cannot be started.
pub fn run_python_json(
    python: &Path,
    script: &Path,
    input: &serde_json::Value,
    args: &[&str],
) -> PythonRun {
    let dir = std::env::temp_dir().join(format!(
        "glory-testkit-{}-{}",
        std::process::id(),
        script
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    ));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let json = dir.join("input.json");
    std::fs::write(&json, serde_json::to_vec_pretty(input).expect("JSON")).expect("input file");
    let out = Command::new(python)
        .arg(script)
        .arg(&json)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("could not run {}: {e}", python.display()));
    let run = PythonRun {
        status: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    if run.status == Some(0) {
        let _ = std::fs::remove_dir_all(&dir);
    }
    run
}
