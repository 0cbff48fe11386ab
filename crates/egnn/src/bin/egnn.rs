//! `egnn`: trains the EGNN stage or predicts with its checkpoint; see [`egnn::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    shared::cli::main(|| egnn::cli::run(egnn::cli::Args::parse()))
}
