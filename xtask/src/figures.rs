//! `cargo xtask figures [--run DIR] [--step N]`: draws every figure the run's tables
//! allow (PNG and SVG) into `DIR/figures/`, and says which figures were left out and why.

use std::path::{Path, PathBuf};

use analysis::figures::{FigureOptions, FigureSet, RunData, render};
use anyhow::{Context, Result};

/// The run directory used when `--run` is not given: the pipeline's default scene.
pub const DEFAULT_RUN: &str = "out/paper";

/// `dir`, or [`DEFAULT_RUN`].
pub fn run_dir(dir: Option<&Path>) -> PathBuf {
    dir.map_or_else(|| PathBuf::from(DEFAULT_RUN), Path::to_path_buf)
}

/// Renders the figures of `dir` (Figures 2a/2b at `step`, default the last recorded).
pub fn render_run(dir: &Path, step: Option<u64>) -> Result<FigureSet> {
    let data = RunData::load(dir).with_context(|| format!("reading run directory {}", dir.display()))?;
    Ok(render(&data, &FigureOptions { step })?)
}

/// The command.
pub fn run(dir: Option<&Path>, step: Option<u64>) -> Result<()> {
    let dir = run_dir(dir);
    let set = render_run(&dir, step)?;
    for f in &set.figures {
        println!("{}", f.png.display());
        println!("{}", f.svg.display());
    }
    for o in &set.omitted {
        eprintln!("figures: left out {}: {}", o.stem, o.reason);
    }
    eprintln!("figures: {} written to {}, {} left out", set.figures.len(), set.dir.display(), set.omitted.len());
    Ok(())
}
