//! `GET /`: a small page to set a picture's parameters with sliders and see it, from
//! `GET /v1/render.png` (`server/assets/index.html`, plain HTML and JavaScript, no build step).
//!
//! The preset list is filled in from [`glory_render::presets::PRESETS`] when the page is first
//! served, so a new preset shows up without editing the page.

use std::sync::LazyLock;

use axum::http::header;
use axum::response::IntoResponse;

/// The page as written, with `<!--PRESETS-->` where the preset options go.
pub const INDEX_HTML: &str = include_str!("../../assets/index.html");

static PAGE: LazyLock<String> = LazyLock::new(|| {
    let options: String = glory_render::presets::PRESETS
        .iter()
        .map(|p| {
            format!(
                "<option value=\"{}\" title=\"{}\">{}</option>",
                escape(p.name),
                escape(p.description),
                escape(p.name)
            )
        })
        .collect();
    INDEX_HTML.replace("<!--PRESETS-->", &options)
});

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page.
pub async fn get() -> impl IntoResponse {
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        PAGE.as_str(),
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_preset_is_offered() {
        for p in glory_render::presets::PRESETS {
            assert!(super::PAGE.contains(&format!("<option value=\"{}\"", p.name)));
        }
        assert!(!super::PAGE.contains("<!--PRESETS-->"));
    }
}
