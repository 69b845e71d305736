//! # glory-cli: the `glory` command line
//!
//! `glory mie` (one sphere), `glory lut build | inspect | fetch`, `glory render`, `glory chart` and
//! `glory plot`. The binary (`src/main.rs`) only calls [`cli::main`]; [`cli`] parses the arguments
//! and wires the crates together, and holds no physics. The charts ([`chart`], [`stability_codes`]) and the seed paper's
//! Fig. 5 ([`fig5`]) are drawn here, with [`plot_font`] for their text, so that no other crate
//! links a plotting library. Errors are one line on stderr and exit code 2.

pub mod chart;
pub mod cli;
pub mod fig5;
pub mod plot_font;
pub mod stability_codes;
