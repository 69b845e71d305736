//! RFC 9457 problem details: the body of every error response.
//!
//! A [`Problem`] is `application/problem+json` with `type`, `title`, `status`, `detail` and
//! `instance`, plus the extensions this service uses: `pointer` and `allowed` for a bad request
//! field, `estimate`, `limit` and `unit` for a refusal on cost, and `request_id`.
//! [`normalize`] turns every other error response (axum's rejections, the timeout layer, a caught
//! panic, an unknown route) into a problem, so that no error leaves the service in another shape.

use axum::body::Body;
use axum::http::{HeaderValue, Response, StatusCode, header};
use axum::response::IntoResponse;
use serde::Serialize;

use glory_request::short_numbers;

use crate::source::FieldError;

/// The media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// One problem document.
#[derive(Debug, Clone, Serialize)]
pub struct Problem {
    /// A URI naming the kind of problem; `about:blank` when the status says it all.
    #[serde(rename = "type")]
    pub kind: String,
    /// A short summary of the kind of problem.
    pub title: String,
    /// The HTTP status.
    pub status: u16,
    /// This occurrence, for a person.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// The request path this occurrence is about.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub instance: Option<String>,
    /// JSON pointer to the request field at fault.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pointer: Option<String>,
    /// The accepted range or values of that field.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub allowed: Option<String>,
    /// The request's estimated cost.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimate: Option<f64>,
    /// The limit it exceeds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limit: Option<f64>,
    /// The unit of `estimate` and `limit`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// An approximate preview of the picture asked for (`/v1/preview.png?…`), on a picture
    /// refused or not ready because its table is not cached.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preview: Option<String>,
    /// Seconds for the `Retry-After` header (not in the body).
    #[serde(skip)]
    pub retry_after: Option<u64>,
}

/// Problem type URIs.
pub mod kinds {
    pub const INVALID_BODY: &str = "urn:glory:problem:invalid-body";
    pub const INVALID_FIELD: &str = "urn:glory:problem:invalid-field";
    pub const OVER_BUDGET: &str = "urn:glory:problem:over-budget";
    pub const BUSY: &str = "urn:glory:problem:busy";
    pub const COMPUTE_FAILED: &str = "urn:glory:problem:compute-failed";
    pub const NOT_FOUND: &str = "urn:glory:problem:not-found";
    pub const STORE_UNAVAILABLE: &str = "urn:glory:problem:store-unavailable";
}

impl Problem {
    /// A problem of kind `kind` with this status and title.
    pub fn new(status: StatusCode, kind: &str, title: impl Into<String>) -> Problem {
        Problem {
            kind: kind.to_string(),
            title: title.into(),
            status: status.as_u16(),
            detail: None,
            instance: None,
            pointer: None,
            allowed: None,
            estimate: None,
            limit: None,
            unit: None,
            preview: None,
            retry_after: None,
        }
    }

    /// `about:blank` with the status's reason phrase as title.
    pub fn status(status: StatusCode) -> Problem {
        Problem::new(
            status,
            "about:blank",
            status.canonical_reason().unwrap_or("Error"),
        )
    }

    /// 422 for a bad request field. Numbers are printed short whoever wrote the message (the
    /// request layer does already; a source of tables may not).
    pub fn field(e: &FieldError) -> Problem {
        let mut p = Problem::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            kinds::INVALID_FIELD,
            "A request field is missing or out of range",
        )
        .detail(short_numbers(&format!(
            "{}: {}",
            display_pointer(&e.pointer),
            e.message
        )));
        p.pointer = Some(e.pointer.clone());
        p.allowed = e.allowed.as_deref().map(short_numbers);
        p
    }

    /// 404 for something that does not exist.
    pub fn not_found(detail: impl Into<String>) -> Problem {
        Problem::new(StatusCode::NOT_FOUND, kinds::NOT_FOUND, "Not found").detail(detail)
    }

    /// Sets `detail`.
    pub fn detail(mut self, detail: impl Into<String>) -> Problem {
        self.detail = Some(detail.into());
        self
    }

    /// Sets `instance`.
    pub fn instance(mut self, instance: impl Into<String>) -> Problem {
        self.instance = Some(instance.into());
        self
    }

    /// Sets `pointer`.
    pub fn pointer(mut self, pointer: impl Into<String>) -> Problem {
        self.pointer = Some(pointer.into());
        self
    }

    /// Sets `Retry-After`, in seconds.
    pub fn retry_after(mut self, seconds: u64) -> Problem {
        self.retry_after = Some(seconds);
        self
    }
}

fn display_pointer(p: &str) -> &str {
    if p.is_empty() { "the body" } else { p }
}

impl IntoResponse for Problem {
    fn into_response(self) -> axum::response::Response {
        let status = StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let body = serde_json::to_vec(&self).unwrap_or_else(|_| b"{}".to_vec());
        let mut resp = Response::new(Body::from(body));
        *resp.status_mut() = status;
        resp.headers_mut()
            .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if status == StatusCode::UNAUTHORIZED {
            resp.headers_mut().insert(
                header::WWW_AUTHENTICATE,
                HeaderValue::from_static("Bearer realm=\"glory\""),
            );
        }
        if let Some(s) = self.retry_after {
            resp.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        resp
    }
}

/// Middleware: replaces the body of every error response that is not already a problem with
/// one built from its status, keeping its other headers (`Allow`, `Retry-After`). It also adds
/// the request id to every problem it writes.
pub async fn normalize(
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> axum::response::Response {
    let path = req.uri().path().to_string();
    let request_id = req
        .headers()
        .get("x-request-id")
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    let resp = next.run(req).await;
    let status = resp.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return resp;
    }
    let is_problem = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if is_problem {
        return resp;
    }
    let (mut parts, body) = resp.into_parts();
    // The original text (axum's rejection message) becomes the detail, when short.
    let detail = axum::body::to_bytes(body, 4096)
        .await
        .ok()
        .and_then(|b| String::from_utf8(b.to_vec()).ok())
        .filter(|s| !s.trim().is_empty());
    let mut p = Problem::status(status).instance(path);
    p.detail = detail;
    if status == StatusCode::INTERNAL_SERVER_ERROR {
        p.detail = Some("internal error; the log has the details".into());
    }
    let body = serde_json::to_vec(&ProblemWithId {
        problem: &p,
        request_id,
    })
    .unwrap_or_default();
    parts
        .headers
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    parts.headers.remove(header::CONTENT_LENGTH);
    Response::from_parts(parts, Body::from(body))
}

#[derive(Serialize)]
struct ProblemWithId<'a> {
    #[serde(flatten)]
    problem: &'a Problem,
    #[serde(skip_serializing_if = "Option::is_none")]
    request_id: Option<String>,
}
