//! `activeforce.run`: the pipeline of `cargo xtask pipeline`, or some of its stages, in
//! process, with a progress bar over the stage runs on stderr.
//!
//! The loop is `xtask::pipeline::run_stages`, the one `cargo xtask pipeline` runs (same
//! stages, same skip rule, same files in the run directory); a full run also writes
//! `pipeline.json` and the report, as the command does.

use std::path::{Path, PathBuf};

use anyhow::Result;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use shared::Scene;
use xtask::pipeline::{StageOutcome, stages};

/// The stage names in pipeline order.
pub fn stage_names() -> Vec<&'static str> {
    stages().iter().map(|s| s.name).collect()
}

/// Runs the chosen stages (all when `only` is `None`); a full run also writes the report.
fn run_stages(scene: &Scene, dir: &Path, only: Option<&[String]>, force: bool) -> Result<Vec<StageOutcome>> {
    xtask::pipeline::prepare_transfer(scene, dir, false)?;
    let outcomes = xtask::pipeline::run_stages(scene, dir, only, force)?;
    if only.is_none() {
        let report = xtask::report::write(dir, None)?;
        eprintln!("pipeline: report in {}", report.display());
    }
    Ok(outcomes)
}

/// Runs the pipeline (or `stages`) on the scene at `scene` (the embedded paper scene when
/// `None`) in `out` (`out/<scene name>` when `None`). Returns the run directory and one
/// `(stage, status, seconds, summary)` per stage run.
#[pyfunction]
#[pyo3(signature = (scene = None, out = None, stages = None, force = false))]
#[allow(clippy::type_complexity)]
pub fn run(
    py: Python<'_>,
    scene: Option<PathBuf>,
    out: Option<PathBuf>,
    stages: Option<Vec<String>>,
    force: bool,
) -> PyResult<(PathBuf, Vec<(String, String, f64, String)>)> {
    let scene = shared::cli::load_scene(scene.as_deref()).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let dir = out.unwrap_or_else(|| shared::cli::default_out(&scene));
    if let Some(names) = &stages {
        let known = stage_names();
        if names.is_empty() {
            return Err(PyValueError::new_err(format!("stages: empty; the stages are {}", known.join(", "))));
        }
        for n in names {
            if !known.contains(&n.as_str()) {
                return Err(PyValueError::new_err(format!(
                    "stages: unknown stage `{n}`; the stages are {}",
                    known.join(", ")
                )));
            }
        }
    }
    let outcomes = py
        .detach(|| -> Result<Vec<StageOutcome>> {
            let _lock = shared::lock::RunLock::acquire(&dir)?;
            run_stages(&scene, &dir, stages.as_deref(), force)
        })
        .map_err(|e| PyRuntimeError::new_err(shared::cli::error_line(&e)))?;
    Ok((dir, outcomes.into_iter().map(|o| (o.stage, o.status, o.seconds, o.summary)).collect()))
}
