//! `simulate`: scene → the `particles`, `pairs` and `fields` tables; see [`particles::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    shared::cli::main(|| particles::cli::run(particles::cli::Args::parse()))
}
