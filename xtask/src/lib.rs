//! Library half of `cargo xtask`, so end-to-end tests call the same code as the command.

pub mod ablation;
pub mod bench_report;
pub mod ci;
pub mod codegen;
pub mod figures;
pub mod fuzz;
pub mod pareto;
pub mod pipeline;
pub mod plan;
pub mod report;

use std::path::{Path, PathBuf};

/// The workspace root (the folder holding the top-level Cargo.toml).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask sits in the workspace root").to_path_buf()
}
