//! The one error of a request that fails its checks: the field, what is wrong, what is allowed.
//! Tables and pictures, over the CLI and over HTTP, all report through it.

/// A request that failed validation: which field (a JSON pointer into the request), what is wrong,
/// and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// JSON pointer (RFC 6901) to the field, `""` for the whole request.
    pub pointer: String,
    /// What is wrong, for a person.
    pub message: String,
    /// The accepted range or values, e.g. `"1 to 3"` or `"f32, f64"`.
    pub allowed: Option<String>,
}

impl FieldError {
    /// An error at `pointer` (a JSON pointer, `""` for the whole request).
    pub fn new(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        FieldError {
            pointer: pointer.into(),
            message: message.into(),
            allowed: None,
        }
    }

    /// The same error, naming what is accepted.
    pub fn allowed(mut self, allowed: impl Into<String>) -> Self {
        self.allowed = Some(allowed.into());
        self
    }

    /// The same error at another pointer.
    pub fn at(mut self, pointer: impl Into<String>) -> Self {
        self.pointer = pointer.into();
        self
    }
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let field = self.pointer.trim_start_matches('/');
        write!(f, "{field}: {}", self.message)?;
        if let Some(a) = &self.allowed {
            write!(f, " (allowed: {a})")?;
        }
        Ok(())
    }
}

pub(crate) fn field_err(
    pointer: &str,
    message: impl Into<String>,
    allowed: Option<&str>,
) -> FieldError {
    FieldError {
        pointer: pointer.into(),
        message: message.into(),
        allowed: allowed.map(str::to_owned),
    }
}

impl std::error::Error for FieldError {}
