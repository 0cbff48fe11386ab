//! The training data of the study: the `simulate` and `graph` stages run once into
//! `data/`, with `[learning]` and `[ablation]` at their defaults ([`data_scene`]), since
//! neither section changes the simulation or the graph; editing the sweep or the
//! training settings therefore does not re-simulate.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, ensure};
use shared::Scene;
use shared::provenance::file_hash;
use shared::scene::AblationConfig;
use shared::stage::table_path;

use crate::pipeline::{Stage, StageOutcome};

/// The scene the data tables are simulated with: `[learning]` and `[ablation]` at
/// their defaults (neither changes the simulate or graph stages).
pub fn data_scene(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    s.learning = Default::default();
    s.ablation = AblationConfig::default();
    s
}

/// The stages that produce the training data, in order (`simulate`, `graph`).
pub fn data_stages() -> Vec<Stage> {
    crate::pipeline::stages()
        .into_iter()
        .filter(|s| s.name == particles::stage::NAME || s.name == graph::stage::NAME)
        .collect()
}

fn stage_paths(dir: &Path, tables: &[&str]) -> Vec<PathBuf> {
    tables.iter().map(|t| table_path(dir, t)).collect()
}

fn stage_is_current(stage: &Stage, scene: &Scene, dir: &Path) -> bool {
    let inputs = stage_paths(dir, stage.inputs);
    let outputs = stage_paths(dir, stage.outputs);
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let outputs: Vec<&Path> = outputs.iter().map(PathBuf::as_path).collect();
    shared::stage::is_up_to_date(stage.name, scene, &inputs, &outputs)
}

/// True when every data table in `data_dir` is up to date with `scene`.
pub fn data_is_current(scene: &Scene, data_dir: &Path) -> bool {
    let scene = data_scene(scene);
    data_stages().iter().all(|s| stage_is_current(s, &scene, data_dir))
}

/// Runs the data stages into `data_dir`, skipping those that are up to date.
pub fn prepare_data(scene: &Scene, data_dir: &Path) -> Result<Vec<StageOutcome>> {
    let scene = data_scene(scene);
    std::fs::create_dir_all(data_dir).with_context(|| format!("creating {}", data_dir.display()))?;
    let mut outcomes = Vec::new();
    for stage in data_stages() {
        if stage_is_current(&stage, &scene, data_dir) {
            eprintln!("{:<10} skipped (outputs up to date)", stage.name);
            outcomes.push(StageOutcome {
                stage: stage.name.into(),
                status: "skipped".into(),
                seconds: 0.0,
                summary: "outputs up to date".into(),
            });
            continue;
        }
        let started = Instant::now();
        let summary = (stage.run)(&scene, data_dir).with_context(|| format!("stage `{}`", stage.name))?;
        let seconds = started.elapsed().as_secs_f64();
        eprintln!("{:<10} {seconds:>8.2} s  {summary}", stage.name);
        outcomes.push(StageOutcome { stage: stage.name.into(), status: "ran".into(), seconds, summary });
    }
    Ok(outcomes)
}

/// Hashes of the data tables present in `data_dir` (file name → hash); an error when
/// there are none.
pub fn data_inputs(data_dir: &Path) -> Result<BTreeMap<String, String>> {
    let mut inputs = BTreeMap::new();
    for stage in data_stages() {
        for table in stage.outputs {
            let path = table_path(data_dir, table);
            if path.exists() {
                inputs.insert(format!("{table}.parquet"), file_hash(&path)?);
            }
        }
    }
    ensure!(!inputs.is_empty(), "no data tables in {}: prepare the data first (`--prepare`)", data_dir.display());
    Ok(inputs)
}
