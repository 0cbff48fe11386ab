//! `lbm`: runs a fluid-only scene and writes the `fields` table, or the stability sweep; see [`lbm::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    shared::cli::main(|| lbm::cli::run(lbm::cli::Args::parse()))
}
