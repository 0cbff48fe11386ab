//! `analysis`: network descriptors, node centralities and edge curvature per step; see [`analysis::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    shared::cli::main(|| analysis::cli::run(analysis::cli::Args::parse()))
}
