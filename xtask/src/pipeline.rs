//! `cargo xtask pipeline`: runs the stages in order on one scene, in-process, each
//! reading and writing tables in the run directory.
//!
//! A stage is skipped when all its outputs exist with provenance matching the current
//! scene and the current content of its inputs (`shared::stage::is_up_to_date`). The
//! time of each stage is printed and written to `pipeline.json` in the run directory.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::Serialize;
use shared::Scene;
use shared::stage::table_path;

/// The file in the run directory listing the scene's component plan, one line each
/// (`runs`/`skipped`, the component, why).
pub const COMPONENTS_FILE: &str = "components.txt";

/// Which simulations a stage works on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Once per simulation: the run directory's and, for `split_by = "seed"`, each
    /// held-out one's in its own directory (`shared::stage::seed_runs`).
    EachSimulation,
    /// Once, reading its inputs from every simulation of the split (the learning stage).
    Split,
    /// Once, on the run directory's own simulation.
    Main,
}

/// One stage as the runner sees it.
#[derive(Debug)]
pub struct Stage {
    /// Which simulations it runs on.
    pub scope: Scope,
    /// Stage name (also its binary's name).
    pub name: &'static str,
    /// Tables it reads from the run directory.
    pub inputs: &'static [&'static str],
    /// Tables it writes.
    pub outputs: &'static [&'static str],
    /// Runs it; returns a one-line summary.
    pub run: fn(&Scene, &Path) -> Result<String>,
}

macro_rules! stage {
    ($krate:ident, $scope:ident) => {
        Stage {
            scope: Scope::$scope,
            name: $krate::stage::NAME,
            inputs: $krate::stage::INPUTS,
            outputs: $krate::stage::OUTPUTS,
            run: |scene, dir| Ok($krate::stage::run(scene, dir)?),
        }
    };
}

/// The stages, in pipeline order: the simulator writes the ground truth, the graph stage
/// its interaction graphs, the learning stage (`pinn`: the EGNN-alone baseline and the
/// jointly trained EGNN + refinement) the predicted forces and Table 1, and topology and
/// analysis describe the ground-truth force networks. The standalone `egnn` stage writes
/// the same tables as `pinn` (its baseline), so the pipeline runs `pinn` only.
pub fn stages() -> Vec<Stage> {
    vec![
        stage!(particles, EachSimulation),
        stage!(graph, EachSimulation),
        stage!(pinn, Split),
        stage!(topology, Main),
        stage!(analysis, Main),
    ]
}

/// What happened to one stage.
#[derive(Debug, Clone, Serialize)]
pub struct StageOutcome {
    /// Stage name.
    pub stage: String,
    /// `ran` or `skipped`.
    pub status: String,
    /// Wall time in seconds (0 when skipped).
    pub seconds: f64,
    /// The stage's summary line, or why it was skipped.
    pub summary: String,
}

/// Runs the pipeline on `scene` in `dir`; returns the outcome of every stage.
pub fn run_scene(scene: &Scene, dir: &Path, force: bool) -> Result<Vec<StageOutcome>> {
    run_stages(scene, dir, None, force)
}

/// Runs the stages named in `only` (every stage when `None`) of `scene` in `dir`, in
/// pipeline order, skipping those whose outputs are up to date unless `force`, with a
/// progress bar over the stage runs on stderr and one line per run. A full run also
/// writes `pipeline.json`.
pub fn run_stages(scene: &Scene, dir: &Path, only: Option<&[String]>, force: bool) -> Result<Vec<StageOutcome>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    std::fs::write(dir.join("scene.toml"), scene.to_toml()).with_context(|| format!("writing {}", dir.display()))?;
    // What the scene makes run and what it skips, and why (the report lists it).
    let plan = crate::plan::component_plan(scene)?.lines().join("\n") + "\n";
    std::fs::write(dir.join(COMPONENTS_FILE), plan).with_context(|| format!("writing {}", dir.display()))?;
    let seed_runs = shared::stage::seed_runs(scene, dir)?;
    for run in &seed_runs {
        std::fs::create_dir_all(&run.dir).with_context(|| format!("creating {}", run.dir.display()))?;
        std::fs::write(run.dir.join("scene.toml"), run.scene(scene).to_toml())
            .with_context(|| format!("writing {}", run.dir.display()))?;
    }
    let chosen: Vec<Stage> =
        stages().into_iter().filter(|s| only.is_none_or(|names| names.iter().any(|n| n == s.name))).collect();
    let per_stage = |s: &Stage| if s.scope == Scope::EachSimulation { 1 + seed_runs.len() } else { 1 };
    let bar = shared::cli::progress("pipeline", chosen.iter().map(per_stage).sum::<usize>() as u64);
    let mut outcomes = Vec::new();
    for stage in chosen {
        // (label, scene, directory) of each run of this stage.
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
            record_time(&dir, stage.name, started, seconds)?;
            outcomes.push(StageOutcome { stage: label, status: "ran".into(), seconds, summary });
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    if only.is_none() {
        let json = serde_json::to_string_pretty(&outcomes)?;
        std::fs::write(dir.join("pipeline.json"), json).with_context(|| format!("writing {}", dir.display()))?;
    }
    Ok(outcomes)
}

/// Appends the stage's time to `components.txt`, beside its estimate when the stage wrote
/// one during this run (`<dir>/<stage>/estimate.json`, the learning stage's).
fn record_time(dir: &Path, stage: &str, started: Instant, seconds: f64) -> Result<()> {
    let path = dir.join(stage).join(pinn::stage::ESTIMATE_FILE);
    let fresh = std::fs::metadata(&path)
        .and_then(|m| m.modified())
        .is_ok_and(|t| t.elapsed().is_ok_and(|age| age.as_secs_f64() <= started.elapsed().as_secs_f64()));
    let estimate = if fresh {
        let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
        let e: pinn::stage::Estimate =
            serde_json::from_str(&text).with_context(|| format!("reading {}", path.display()))?;
        format!(
            "estimated {} ({:.2} s per epoch × {} epochs), ",
            shared::cli::duration(e.seconds()),
            e.per_epoch,
            e.epochs
        )
    } else {
        String::new()
    };
    let line = format!("time    {stage}: {estimate}took {}\n", shared::cli::duration(seconds));
    let file = dir.join(COMPONENTS_FILE);
    let mut text = std::fs::read_to_string(&file).unwrap_or_default();
    text.push_str(&line);
    std::fs::write(&file, text).with_context(|| format!("writing {}", file.display()))
}

/// With `learning.transfer_from` naming a scene whose run has no trained EGNN yet, runs
/// that scene's simulation, graph and learning stages in its own run directory first.
pub fn prepare_transfer(scene: &Scene, dir: &Path, force: bool) -> Result<()> {
    let Some(from) = &scene.learning.transfer_from else { return Ok(()) };
    let source = pinn::transfer::Source::resolve(from, dir)?;
    if let pinn::transfer::Source::Scene { scene: source_scene, run } = &source
        && (force || !source.checkpoint().join("best.bpk").exists())
    {
        shared::budget::check_scene(source_scene, &format!("learning.transfer_from = \"{from}\""))?;
        eprintln!(
            "pipeline: learning.transfer_from = \"{from}\": training scene `{}` in {} first",
            source_scene.name,
            run.display()
        );
        let _lock = shared::lock::RunLock::acquire(run)?;
        let only: Vec<String> = ["simulate", "graph", "pinn"].map(String::from).to_vec();
        run_stages(source_scene, run, Some(&only), false)?;
    }
    Ok(())
}

/// The command: loads the scene (or the embedded default), checks its memory estimate,
/// and runs every stage.
pub fn run(common: &shared::cli::SceneArgs, force: bool) -> Result<()> {
    let (scene, dir) = common.resolve()?;
    let _lock = shared::lock::RunLock::acquire(&dir)?;
    if stages().is_empty() {
        bail!("no stages are built yet");
    }
    let started = Instant::now();
    prepare_transfer(&scene, &dir, false)?;
    let outcomes = run_scene(&scene, &dir, force)?;
    let ran = outcomes.iter().filter(|o| o.status == "ran").count();
    eprintln!(
        "pipeline: {ran} stage(s) ran, {} skipped, {:.2} s in all; tables in {}",
        outcomes.len() - ran,
        started.elapsed().as_secs_f64(),
        dir.display()
    );
    let report = crate::report::write(&dir, None)?;
    eprintln!("pipeline: report in {}", report.display());
    Ok(())
}
