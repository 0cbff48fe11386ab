//! `graph`: per-step interaction graphs, `particles` (or an imported trajectory) → `edges`; see [`graph::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    shared::cli::main(|| graph::cli::run(graph::cli::Args::parse()))
}
