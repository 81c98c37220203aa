//! `quadsitl` command-line entry point: parsing and tracing setup only.
mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
