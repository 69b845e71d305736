//! The service's integration tests over real HTTP on loopback: one test binary, one module per
//! subject, with the shared harness in [`support`].

mod admission;
mod connections;
mod deploy_auth;
mod deploy_local;
mod family;
mod http;
mod http_extras;
mod isolation;
mod jobs;
mod listing;
mod memory;
mod openapi;
mod page_chromium;
mod preview;
mod real_source;
mod render;
mod schemathesis;
mod store;
mod support;
