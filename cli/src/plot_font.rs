//! The font that plotters draws text with (`glory chart`'s PNGs and `glory plot`'s SVGs): its
//! `ab_glyph` backend rasterises a TrueType file read at run time, so nothing links fontconfig or
//! FreeType at build time.

use std::path::PathBuf;

use plotters::style::FontStyle;

/// Where Debian (and other distributions) put DejaVu Sans or Liberation Sans, in the order tried.
pub const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Make a TrueType font available to plotters: `GLORY_CHART_FONT`, or DejaVu Sans / Liberation Sans
/// where Debian puts them (package fonts-dejavu-core).
pub fn register() -> Result<(), String> {
    use std::sync::OnceLock;
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let mut candidates: Vec<PathBuf> = Vec::new();
        if let Ok(p) = std::env::var("GLORY_CHART_FONT") {
            candidates.push(p.into());
        }
        candidates.extend(FONT_PATHS.iter().map(PathBuf::from));
        for p in &candidates {
            if let Ok(bytes) = std::fs::read(p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                return plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                    .map_err(|_| format!("{}: not a usable TrueType font", p.display()));
            }
        }
        Err(
            "no TrueType font for the chart's text: install fonts-dejavu-core or set \
             GLORY_CHART_FONT to a .ttf file"
                .into(),
        )
    })
    .clone()
}
