//! Get a table by its parameters: from the shared cache, else a glory server when `GLORY_SERVER` is
//! set, else built here; then read a value from it.
//!
//! ```sh
//! cargo run -p glory-client --example fetch_table
//! GLORY_SERVER=http://127.0.0.1:8080 cargo run -p glory-client --example fetch_table
//! ```

use glory_client::{Progress, ServerOptions, TableCache, Tables};
use glory_request::{StrOr, TableSpec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let spec = TableSpec {
        distribution: StrOr::Str("gamma:reff_um=10,veff=0.1".into()),
        wavelengths_nm: StrOr::Str("450,550,650".into()),
        angles_deg: StrOr::Str("170:180:11".into()),
        index: StrOr::Str("water".into()),
        temperature_c: None,
        medium_index: None,
        tolerance: Some(1e-2),
        precision: None,
    };
    let mut tables = Tables::offline().with_cache(TableCache::open_default()?);
    if let Ok(url) = std::env::var("GLORY_SERVER") {
        tables = tables.with_server(glory_client::Server::new(&url, ServerOptions::default())?);
    }
    let got = tables.get(&spec, &|p| {
        if let Progress::Building { fraction, .. } = p {
            eprint!("\rbuilding {:3.0} %", 100.0 * fraction);
        }
    })?;
    eprintln!();
    let angles = &got.table.angles_deg;
    println!(
        "{} (from the {}): P11(550 nm, {}°) = {:.4}",
        got.table.id,
        got.origin.as_str(),
        angles[angles.len() - 1],
        got.table.p11_row(1)[angles.len() - 1]
    );
    Ok(())
}
