//! `pinn`: trains the learning stage, predicts from its checkpoints, or runs learned-force rollouts; see [`pinn::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    shared::cli::main(|| pinn::cli::run(pinn::cli::Args::parse()))
}
