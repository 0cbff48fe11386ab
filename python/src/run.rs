//! `activeforce.run`: the pipeline of `cargo xtask pipeline`, or some of its stages, in
//! process, with a progress bar over the stage runs on stderr.
//!
//! The loop is `xtask::pipeline::run_scene`'s (same stages from `xtask::pipeline::stages`,
//! same skip rule, same files in the run directory) with a filter on the stage names and
//! the bar; a full run also writes `pipeline.json` and the report, as the command does.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use shared::Scene;
use shared::stage::table_path;
use xtask::pipeline::{COMPONENTS_FILE, Scope, StageOutcome, stages};

/// The stage names in pipeline order.
pub fn stage_names() -> Vec<&'static str> {
    stages().iter().map(|s| s.name).collect()
}

/// Runs the chosen stages (all when `only` is `None`) of `scene` in `dir`.
fn run_stages(scene: &Scene, dir: &Path, only: Option<&[String]>, force: bool) -> Result<Vec<StageOutcome>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    std::fs::write(dir.join("scene.toml"), scene.to_toml()).with_context(|| format!("writing {}", dir.display()))?;
    let plan = xtask::plan::component_plan(scene)?.lines().join("\n") + "\n";
    std::fs::write(dir.join(COMPONENTS_FILE), plan).with_context(|| format!("writing {}", dir.display()))?;
    let seed_runs = shared::stage::seed_runs(scene, dir)?;
    for run in &seed_runs {
        std::fs::create_dir_all(&run.dir).with_context(|| format!("creating {}", run.dir.display()))?;
        std::fs::write(run.dir.join("scene.toml"), run.scene(scene).to_toml())
            .with_context(|| format!("writing {}", run.dir.display()))?;
    }
    let chosen: Vec<_> =
        stages().into_iter().filter(|s| only.is_none_or(|names| names.iter().any(|n| n == s.name))).collect();
    let per_stage = |s: &xtask::pipeline::Stage| if s.scope == Scope::EachSimulation { 1 + seed_runs.len() } else { 1 };
    let total: usize = chosen.iter().map(per_stage).sum();
    let bar = shared::cli::progress("pipeline", total as u64);
    let mut outcomes = Vec::new();
    for stage in chosen {
        let mut runs = vec![(stage.name.to_string(), scene.clone(), dir.to_path_buf())];
        if stage.scope == Scope::EachSimulation {
            for r in &seed_runs {
                runs.push((format!("{} ({} set, seed {})", stage.name, r.set, r.seed), r.scene(scene), r.dir.clone()));
            }
        }
        for (label, scene, dir) in runs {
            bar.set_message(format!("pipeline: {label}"));
            let inputs: Vec<PathBuf> = match stage.scope {
                Scope::Split => shared::stage::learning_inputs(&scene, &dir, stage.inputs)?,
                _ => stage.inputs.iter().map(|t| table_path(&dir, t)).collect(),
            };
            let outputs: Vec<PathBuf> = stage.outputs.iter().map(|t| table_path(&dir, t)).collect();
            for path in &inputs {
                if !path.exists() {
                    bail!("stage `{label}` needs {}, which no earlier stage wrote", path.display());
                }
            }
            let input_refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
            let output_refs: Vec<&Path> = outputs.iter().map(PathBuf::as_path).collect();
            if !force && shared::stage::is_up_to_date(stage.name, &scene, &input_refs, &output_refs) {
                bar.suspend(|| eprintln!("{label:<10} skipped (outputs up to date)"));
                outcomes.push(StageOutcome {
                    stage: label,
                    status: "skipped".into(),
                    seconds: 0.0,
                    summary: "outputs up to date".into(),
                });
                bar.inc(1);
                continue;
            }
            let started = Instant::now();
            let summary = (stage.run)(&scene, &dir).with_context(|| format!("stage `{label}`"))?;
            let seconds = started.elapsed().as_secs_f64();
            bar.suspend(|| eprintln!("{label:<10} {seconds:>8.2} s  {summary}"));
            outcomes.push(StageOutcome { stage: label, status: "ran".into(), seconds, summary });
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    if only.is_none() {
        let json = serde_json::to_string_pretty(&outcomes)?;
        std::fs::write(dir.join("pipeline.json"), json).with_context(|| format!("writing {}", dir.display()))?;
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
    let origin = scene.as_deref().map_or("<embedded paper.toml>".into(), |p| p.display().to_string());
    let scene = Scene::load_or_default(scene.as_deref()).map_err(|e| PyValueError::new_err(e.to_string()))?;
    shared::budget::check_scene(&scene, &origin).map_err(|e| PyValueError::new_err(e.to_string()))?;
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
