//! The manifest: the runs a scene expands to ([`plan`]), written as `manifest.csv` beside
//! the resolved `scene.toml`, and read back with every row checked.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use shared::Scene;
use shared::scene::RunSpec;
use shared::scene::manifest_csv;

use super::{MANIFEST, SCENE};

/// The runs of `scene`, with `seeds` overriding `ablation.seeds`. A fixed
/// `learning.lambda_topo` must be among `ablation.lambdas` (the full model there is the
/// reference of the paired tests); with `"auto"` the reference is, per seed, the full
/// model at the λ of lowest validation data loss.
pub fn plan(scene: &Scene, seeds: Option<usize>) -> Result<Vec<RunSpec>> {
    ensure!(
        scene.learning.split_by == shared::scene::SplitBy::Step,
        "learning.split_by = \"seed\": the ablation trains every run on one simulated data set split by \
         step (its seeds are training seeds); set learning.split_by = \"step\""
    );
    if let Some(reference) = scene.learning.lambda_topo.fixed()
        && !scene.ablation.lambdas.contains(&reference)
    {
        bail!(
            "learning.lambda_topo = {reference} is not in ablation.lambdas {:?}: the full model at it is the \
             reference of the paired tests",
            scene.ablation.lambdas
        );
    }
    Ok(scene.ablation.runs(scene.seed, seeds.unwrap_or(scene.ablation.seeds), scene.topology.loss)?)
}

/// Writes `scene.toml` and `manifest.csv` into `dir`.
pub fn write_plan(dir: &Path, scene: &Scene, runs: &[RunSpec]) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    shared::io::write_atomic(&dir.join(SCENE), scene.to_toml().as_bytes())?;
    shared::io::write_atomic(&dir.join(MANIFEST), manifest_csv(runs).as_bytes())?;
    Ok(())
}

/// The output folder of a manifest: the folder holding it.
pub(super) fn manifest_dir(manifest: &Path) -> PathBuf {
    match manifest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
