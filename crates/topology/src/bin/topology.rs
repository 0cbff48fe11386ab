//! `topology`: persistence diagrams (and optionally the loss) of weighted graphs; see
//! [`topology::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    shared::cli::main(|| topology::cli::run(topology::cli::Args::parse()))
}
