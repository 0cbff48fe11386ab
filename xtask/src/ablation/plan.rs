//! The manifest: the runs a scene expands to ([`plan`]), written as `manifest.csv` beside
//! the resolved `scene.toml`, and read back with every row checked.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use shared::Scene;
use shared::scene::{Condition, RunSpec};

use super::{MANIFEST, MANIFEST_HEADER, SCENE};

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

/// The manifest as CSV text.
pub fn manifest_csv(runs: &[RunSpec]) -> String {
    let mut s = format!("{MANIFEST_HEADER}\n");
    for r in runs {
        let _ = writeln!(s, "{},{},{},{},{}", r.row, r.condition, r.lambda, r.seed, r.dir());
    }
    s
}

/// Writes `scene.toml` and `manifest.csv` into `dir`.
pub fn write_plan(dir: &Path, scene: &Scene, runs: &[RunSpec]) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    shared::io::write_atomic(&dir.join(SCENE), scene.to_toml().as_bytes())?;
    shared::io::write_atomic(&dir.join(MANIFEST), manifest_csv(runs).as_bytes())?;
    Ok(())
}

/// Reads a manifest, checking the header, that rows are numbered 0, 1, … in order,
/// and that each `dir` is the one its condition, λ and seed give.
pub fn read_manifest(path: &Path) -> Result<Vec<RunSpec>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading manifest {}", path.display()))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    ensure!(header == MANIFEST_HEADER, "{}: line 1 is `{header}`, expected `{MANIFEST_HEADER}`", path.display());
    let mut runs = Vec::new();
    for (k, line) in lines.enumerate() {
        let at = || format!("{}: line {}", path.display(), k + 2);
        let fields: Vec<&str> = line.split(',').collect();
        ensure!(fields.len() == 5, "{}: {} fields, expected 5 ({MANIFEST_HEADER})", at(), fields.len());
        let row: usize = fields[0].parse().with_context(|| format!("{}: column `row` = `{}`", at(), fields[0]))?;
        ensure!(row == runs.len(), "{}: column `row` = {row}, expected {} (rows in order from 0)", at(), runs.len());
        let condition = Condition::from_name(fields[1]).with_context(|| {
            let names: Vec<&str> = Condition::ALL.iter().map(|c| c.name()).collect();
            format!("{}: column `condition` = `{}` is not one of {names:?}", at(), fields[1])
        })?;
        let lambda: f64 = fields[2].parse().with_context(|| format!("{}: column `lambda` = `{}`", at(), fields[2]))?;
        ensure!(lambda.is_finite() && lambda >= 0.0, "{}: column `lambda` = {lambda} must be finite and >= 0", at());
        let seed: u64 = fields[3].parse().with_context(|| format!("{}: column `seed` = `{}`", at(), fields[3]))?;
        let run = RunSpec { row, condition, lambda, seed };
        ensure!(fields[4] == run.dir(), "{}: column `dir` = `{}`, expected `{}`", at(), fields[4], run.dir());
        runs.push(run);
    }
    Ok(runs)
}

/// The output folder of a manifest: the folder holding it.
pub(super) fn manifest_dir(manifest: &Path) -> PathBuf {
    match manifest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
