//! The optional bearer token: reading it, comparing it, and the 401 without it.
//!
//! With `--auth-token` (or `GLORY_AUTH_TOKEN`) set, every request with a method other than
//! `GET`, `HEAD` and `OPTIONS` (`POST /v1/luts`) must carry `Authorization: Bearer <token>`;
//! without it, or with another token, the answer is 401 `application/problem+json` with
//! `WWW-Authenticate: Bearer`. A `GET` that would start a computation (a picture whose table
//! is not cached) is held to the token by the admission policy (`admission.rs`, `--anonymous`).
//! Reading tables, jobs, health, metrics and the API document stays public, so caches and
//! probes need no secret. Without a token configured nothing is checked.
//!
//! The token travels in clear inside the request: terminate TLS at the load balancer
//! (deploy/README.md). Tokens are compared in constant time.

use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::response::{IntoResponse, Response};

use crate::problem::Problem;

/// The problem type of a missing or wrong token.
pub const UNAUTHORIZED: &str = "urn:glory:problem:unauthorized";

/// Whether `method` is one of the public, read-only methods.
pub fn is_public(method: &Method) -> bool {
    matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
}

/// The token an `Authorization: Bearer <token>` header gives, if any.
pub fn given_token(headers: &axum::http::HeaderMap) -> Option<&str> {
    headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(bearer_token)
}

/// The 401 of a request that gave `given` (or nothing) where `want` is needed.
pub fn refuse(path: &str, given: Option<&str>, want: &str) -> Response {
    let detail = match given {
        Some(t) if !constant_time_eq(t.as_bytes(), want.as_bytes()) => {
            "the bearer token is not the configured one"
        }
        _ => "this route needs `Authorization: Bearer <token>`",
    };
    unauthorized(path, detail)
}

/// The token of an `Authorization: Bearer <token>` value (scheme case-insensitive, RFC 6750 §2.1).
pub fn bearer_token(value: &str) -> Option<&str> {
    let (scheme, token) = value.trim().split_once(' ')?;
    let token = token.trim();
    (scheme.eq_ignore_ascii_case("bearer") && !token.is_empty()).then_some(token)
}

/// Equality whose time depends on the lengths only, not on where the bytes differ.
pub fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn unauthorized(path: &str, detail: &str) -> Response {
    let mut resp = Problem::new(
        StatusCode::UNAUTHORIZED,
        UNAUTHORIZED,
        "A bearer token is required",
    )
    .detail(detail)
    .instance(path)
    .into_response();
    resp.headers_mut().insert(
        header::WWW_AUTHENTICATE,
        HeaderValue::from_static("Bearer realm=\"glory\""),
    );
    resp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_bearer() {
        assert_eq!(bearer_token("Bearer abc"), Some("abc"));
        assert_eq!(bearer_token("bearer  abc "), Some("abc"));
        assert_eq!(bearer_token("Basic abc"), None);
        assert_eq!(bearer_token("Bearer "), None);
        assert_eq!(bearer_token("Bearer"), None);
    }

    #[test]
    fn compares() {
        assert!(constant_time_eq(b"secret", b"secret"));
        assert!(!constant_time_eq(b"secret", b"secreT"));
        assert!(!constant_time_eq(b"secret", b"secret1"));
        assert!(constant_time_eq(b"", b""));
    }

    #[test]
    fn public_methods() {
        assert!(is_public(&Method::GET));
        assert!(is_public(&Method::HEAD));
        assert!(!is_public(&Method::POST));
        assert!(!is_public(&Method::PUT));
    }
}
