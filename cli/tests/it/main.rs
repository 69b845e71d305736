//! The `glory` command line's integration tests, run against the built binary: one test binary,
//! one module per subject.

mod cache_processes;
mod chart;
mod cli_lut;
mod cli_mie;
mod cli_render;
