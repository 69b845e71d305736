//! The renderer's integration tests: one test binary, one module per subject.

mod colour_science;
mod colour_tone;
mod mitsuba_vs_glory;
mod multiple_vs_disort;
mod polarisation;
mod render;
mod render_output;
mod render_presets;
mod sizing;
