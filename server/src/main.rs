//! `glory-server`: parses its configuration and runs the service with the exact table builder.

use std::sync::Arc;

use clap::Parser;
use glory_server::Config;

/// The glory HTTP service: computes, caches and serves scattering tables.
#[derive(Parser, Debug)]
#[command(name = "glory-server", version, about)]
struct Args {
    #[command(flatten)]
    config: Config,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    glory_server::run(args.config, Arc::new(glory_server::lut_source::LutSource))
}
