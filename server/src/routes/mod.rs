//! The routes, one file per group, and the table they are assembled from.
//!
//! [`ROUTES`] lists every path and method the router serves; [`router`] builds the router from
//! [`handlers`], which must follow it, and a test checks both against openapi.yaml. Adding a
//! route is one line in each.

pub mod health;
pub mod jobs;
pub mod listing;
pub mod luts;
pub mod openapi;
pub mod page;
pub mod preview;
pub mod render;

use axum::Router;
use axum::routing::{MethodRouter, get};

use crate::AppState;
use crate::problem::Problem;

/// Every route: its path (axum and OpenAPI spell templates alike) and methods. `GET` routes
/// also answer `HEAD`; only `/v1/luts/{id}` documents it.
pub const ROUTES: &[(&str, &[&str])] = &[
    ("/v1/luts", &["get", "post"]),
    ("/v1/luts/{id}", &["get", "head"]),
    ("/v1/jobs/{job}", &["get", "delete"]),
    ("/v1/render.png", &["get"]),
    ("/v1/preview.png", &["get"]),
    ("/", &["get"]),
    ("/healthz", &["get"]),
    ("/readyz", &["get"]),
    ("/metrics", &["get"]),
    ("/openapi.yaml", &["get"]),
];

/// The handlers, in the order of [`ROUTES`].
fn handlers() -> Vec<(&'static str, MethodRouter<AppState>)> {
    vec![
        ("/v1/luts", get(listing::list).post(luts::create)),
        ("/v1/luts/{id}", get(luts::get)),
        ("/v1/jobs/{job}", get(jobs::get).delete(jobs::delete)),
        ("/v1/render.png", get(render::get)),
        ("/v1/preview.png", get(preview::get)),
        ("/", get(page::get)),
        ("/healthz", get(health::healthz)),
        ("/readyz", get(health::readyz)),
        ("/metrics", get(health::metrics)),
        ("/openapi.yaml", get(openapi::get)),
    ]
}

/// The router of [`ROUTES`], with a problem for unknown paths.
pub fn router(state: AppState) -> Router {
    let mut r = Router::new();
    let hs = handlers();
    debug_assert_eq!(hs.len(), ROUTES.len());
    for ((path, h), (listed, _)) in hs.into_iter().zip(ROUTES) {
        debug_assert_eq!(path, *listed, "handlers() must follow ROUTES");
        r = r.route(path, h);
    }
    r.fallback(fallback).with_state(state)
}

async fn fallback(uri: axum::http::Uri) -> Problem {
    Problem::not_found(format!("no route {}", uri.path())).instance(uri.path())
}
