//! The `glory` command line's integration tests, run against the built binary: one test binary,
//! one module per subject.

mod cache_processes;
mod chart;
mod cli_export;
mod cli_lut;
mod cli_mie;
mod cli_render;

/// The `glory` binary this package builds, ready for arguments.
pub fn glory_command() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_glory"))
}

/// Runs `glory` with `args` and waits for it.
pub fn glory(args: &[&str]) -> std::process::Output {
    glory_command().args(args).output().unwrap()
}
