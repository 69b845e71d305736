//! `GET /`: a small page to set a picture's parameters with sliders and see it, from
//! `GET /v1/render.png` (`server/assets/index.html`, plain HTML and JavaScript, no build step).
//!
//! The preset list, and each preset's own sun, droplets, fog and field of view (so that the
//! controls take on its values when it is chosen), are filled in from
//! [`glory_render::presets::PRESETS`] when the page is first served, so a new preset shows up
//! without editing the page.

use std::sync::LazyLock;

use axum::http::header;
use axum::response::IntoResponse;

/// The page as written, with `<!--PRESETS-->` where the preset options go and `<!--PRESETS_JSON-->`
/// where their values go.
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
    // `</` cannot occur in the JSON below (names and descriptions are ours), so it is safe inside
    // a script element; escape it anyway.
    let values = serde_json::to_string(&preset_values())
        .unwrap_or_else(|_| "[]".into())
        .replace("</", "<\\/");
    INDEX_HTML
        .replace("<!--PRESETS-->", &options)
        .replace("<!--PRESETS_JSON-->", &values)
});

/// Each preset's values for the page's controls: the sun, the droplets (when they are a gamma
/// distribution, as the page's sliders are), the visibility (when the preset gives its fog that
/// way), the field of view, and the place (for a preset that has one).
fn preset_values() -> Vec<serde_json::Value> {
    use glory_render::scene::Density;
    glory_render::presets::PRESETS
        .iter()
        .map(|p| {
            let scene = (p.scene)();
            let gamma = |key: &str| -> Option<f64> {
                let rest = p.distribution.strip_prefix("gamma:")?;
                rest.split(',')
                    .find_map(|kv| kv.strip_prefix(key)?.strip_prefix('=')?.parse().ok())
            };
            let visibility = match scene.fog.density {
                Density::VisibilityM(v) => Some(v),
                Density::NumberPerCm3(_) => None,
            };
            serde_json::json!({
                "name": p.name,
                "description": p.description,
                "distribution": p.distribution,
                "reff_um": gamma("reff_um"),
                "veff": gamma("veff"),
                "sun_elevation_deg": scene.sun.elevation_deg,
                "sun_azimuth_deg": scene.sun.azimuth_deg,
                "visibility_m": visibility,
                "fov_deg": scene.camera.fov_deg,
                "place": p.place.map(|pl| format!("{},{}", pl.latitude_deg, pl.longitude_deg)),
            })
        })
        .collect()
}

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
        assert!(!super::PAGE.contains("<!--PRESETS_JSON-->"));
    }

    #[test]
    fn each_preset_gives_its_own_values() {
        let v = super::preset_values();
        assert_eq!(v.len(), glory_render::presets::PRESETS.len());
        let by = |name: &str| v.iter().find(|p| p["name"] == name).unwrap().clone();
        let (fog, dense) = (by("fog"), by("fog-dense"));
        assert_eq!(fog["reff_um"], 10.0);
        assert_eq!(dense["reff_um"], 12.0);
        assert_ne!(fog["visibility_m"], dense["visibility_m"]);
        assert!(by("emei-3pm")["place"].as_str().unwrap().contains(','));
        for p in &v {
            let e = p["sun_elevation_deg"].as_f64().unwrap();
            assert!((0.5..=89.5).contains(&e), "{p}");
        }
    }
}
