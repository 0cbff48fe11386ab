//! `cargo xtask report [--run DIR] [--step N]`: renders the figures and writes
//! `DIR/report.html` (Tables 1–3, the figures, the scene, provenance, stage timings).

use std::path::{Path, PathBuf};

use analysis::figures::FigureOptions;
use anyhow::{Context, Result};

/// Writes the report of `dir` and returns its path.
pub fn write(dir: &Path, step: Option<u64>) -> Result<PathBuf> {
    analysis::report::write_report(dir, &FigureOptions { step })
        .with_context(|| format!("writing the report of {}", dir.display()))
}

/// The command: writes the report and prints its path.
pub fn run(dir: Option<&Path>, step: Option<u64>) -> Result<()> {
    let path = write(&crate::figures::run_dir(dir), step)?;
    println!("{}", path.display());
    Ok(())
}
