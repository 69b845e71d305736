//! # glory-python: the `glory` Python package's compiled half
//!
//! The extension module `glory._glory`, which the pure-Python package `glory` (python/glory/)
//! wraps: it takes numpy arrays and plain Python values, releases the GIL around every
//! computation, and hands back numpy arrays and [`table::Table`] objects. What it calls is the
//! Rust crates' own code, never a second copy of it:
//!
//! * [`mie`]: `glory_optics::mie`'s batch engine over an array of size parameters;
//! * [`table`]: tables built here (`glory_client::Tables` in offline mode), read from a
//!   `.glorylut` file (`glory_format::decode`) or fetched from a glory server (the client's
//!   remote code, jobs followed);
//! * [`render`]: pictures from `glory_render::picture`, the same plan the CLI and the server use;
//! * [`export`]: tables in the formats of `glory-export` (`glory lut export`), the CLI's bytes.
//!
//! Errors ([`errors`]) become the Python exceptions of `glory._errors`, with the CLI's one-line
//! messages (a keyword argument named where the CLI names its flag).

use pyo3::prelude::*;

mod errors;
mod export;
mod mie;
mod render;
mod table;

/// The extension module `glory._glory`.
#[pymodule]
fn _glory(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ENGINE_VERSION", glory_optics::ENGINE_VERSION)?;
    m.add(
        "FORMAT_VERSION",
        format!(
            "{}.{}",
            glory_format::FORMAT_MAJOR,
            glory_format::FORMAT_MINOR
        ),
    )?;
    m.add_function(wrap_pyfunction!(mie::mie_batch, m)?)?;
    m.add_function(wrap_pyfunction!(table::get_table, m)?)?;
    m.add_function(wrap_pyfunction!(table::get_table_by_id, m)?)?;
    m.add_function(wrap_pyfunction!(table::get_family, m)?)?;
    m.add_function(wrap_pyfunction!(table::check_server, m)?)?;
    m.add_function(wrap_pyfunction!(table::table_id, m)?)?;
    m.add_function(wrap_pyfunction!(table::open_table, m)?)?;
    m.add_function(wrap_pyfunction!(table::table_from_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(table::table_id, m)?)?;
    m.add_function(wrap_pyfunction!(render::render_picture, m)?)?;
    m.add_function(wrap_pyfunction!(export::export_tables, m)?)?;
    m.add_class::<table::Table>()?;
    Ok(())
}
