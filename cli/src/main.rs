//! The `glory` command-line tool; see `glory --help`.
fn main() -> std::process::ExitCode {
    glory_cli::cli::main()
}
