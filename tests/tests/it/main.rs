//! Cross-crate integration tests: one test binary, one module per subject.

mod client_server;
mod interpolation;
