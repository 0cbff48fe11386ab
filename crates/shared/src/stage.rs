//! The contract between stages and the pipeline runner.
//!
//! A run directory holds one Parquet file per table, named `<table>.parquet`. A stage
//! reads its input tables from the directory and writes its output tables there, each
//! with provenance naming the scene hash and the hash of every input file. The runner
//! skips a stage whose outputs all exist with provenance matching the current scene
//! and inputs ([`is_up_to_date`]).
//!
//! With `learning.split_by = "seed"` the learning stages train on the run directory's
//! own simulation and validate and test on independent simulations of the same scene
//! with other seeds, each in its own run directory under `seeds/` ([`seed_runs`]); the
//! pipeline simulates them and builds their graphs like the main run's.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::provenance::{Provenance, file_hash};
use crate::scene::{Scene, SplitBy};

/// The file of table `name` in run directory `dir`.
pub fn table_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.parquet"))
}

/// Provenance for the outputs of `stage`, recording the scene and each input file: by
/// file name, or as `seeds/<seed>/<file>` for a table of a held-out simulation
/// ([`seed_runs`]), so that the record does not depend on where the run directory is.
pub fn provenance(stage: &str, crate_version: &str, scene: &Scene, inputs: &[&Path]) -> Result<Provenance> {
    let mut prov = Provenance::new(stage, crate_version, &scene.hash(), scene.seed);
    for input in inputs {
        prov = match seed_run_key(input) {
            Some(key) => prov.with_input_as(key, input)?,
            None => prov.with_input(input)?,
        };
    }
    Ok(prov)
}

/// `seeds/<seed>/<file>` when `path` is `<anything>/seeds/<seed>/<file>`.
fn seed_run_key(path: &Path) -> Option<String> {
    let file = path.file_name()?.to_str()?;
    let run = path.parent()?;
    let seed = run.file_name()?.to_str()?;
    let seeds = run.parent()?.file_name()?;
    (seeds == SEEDS_DIR && seed.parse::<u64>().is_ok()).then(|| format!("{SEEDS_DIR}/{seed}/{file}"))
}

/// The folder of a run directory that holds its held-out simulations ([`seed_runs`]).
pub const SEEDS_DIR: &str = "seeds";

/// True when every output exists and carries provenance from `stage` with the current
/// scene hash and the current hashes of `inputs`, and every table output has the
/// current schema (so a run directory written before a column was added is redone).
/// Any unreadable file counts as stale.
pub fn is_up_to_date(stage: &str, scene: &Scene, inputs: &[&Path], outputs: &[&Path]) -> bool {
    if outputs.is_empty() {
        return false;
    }
    let Ok(expected) = provenance(stage, "", scene, inputs) else { return false };
    outputs.iter().all(|out| match crate::io::read_provenance(out) {
        Ok(Some(p)) => {
            p.stage == expected.stage
                && p.scene_hash == expected.scene_hash
                && p.inputs == expected.inputs
                && schema_is_current(out)
        }
        _ => false,
    })
}

/// A table output (`<name>.parquet` with a known table name) must have the current
/// schema; other outputs pass.
fn schema_is_current(path: &Path) -> bool {
    let Some(name) = path.file_stem().and_then(|s| s.to_str()) else { return true };
    if crate::tables::schema_of(name).is_none() {
        return true;
    }
    crate::io::has_current_schema(path, name)
}

/// Hash of an input file, re-exported for stages that record non-table inputs.
pub fn input_hash(path: &Path) -> Result<String> {
    file_hash(path)
}

/// One independent simulation of a `split_by = "seed"` split: the scene with another
/// seed, in its own run directory.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedRun {
    /// The set it holds: `"validation"` or `"test"`.
    pub set: &'static str,
    /// Its seed: `seed + 1` for validation, `seed + 2` for test.
    pub seed: u64,
    /// Its run directory, `<dir>/seeds/<seed>`.
    pub dir: PathBuf,
}

impl SeedRun {
    /// The scene of this simulation: `scene` with `seed` replaced.
    pub fn scene(&self, scene: &Scene) -> Scene {
        Scene { seed: self.seed, ..scene.clone() }
    }
}

/// The simulations a `split_by = "seed"` split validates and tests on, beside the run
/// directory `dir`'s own (the training set): seed + 1 for validation (left out when
/// `learning.validation_fraction` is 0) and seed + 2 for test. Each set is one whole
/// simulation, so the fractions do not apply. Empty for `split_by = "step"`. An error
/// if seed + 2 overflows u64.
pub fn seed_runs(scene: &Scene, dir: &Path) -> Result<Vec<SeedRun>> {
    if scene.learning.split_by == SplitBy::Step {
        return Ok(vec![]);
    }
    let Some(test_seed) = scene.seed.checked_add(2) else {
        return Err(Error::invalid("seed", scene.seed, "split_by = \"seed\" needs seed + 2 to fit in u64"));
    };
    let run = |set, seed: u64| SeedRun { set, seed, dir: dir.join(SEEDS_DIR).join(seed.to_string()) };
    let mut runs = Vec::new();
    if scene.learning.validation_fraction > 0.0 {
        runs.push(run("validation", scene.seed + 1));
    }
    runs.push(run("test", test_seed));
    Ok(runs)
}

/// The tables a learning stage reads: `tables` in `dir` and, for a seed split, in every
/// [`seed_runs`] directory (the inputs its provenance records).
pub fn learning_inputs(scene: &Scene, dir: &Path, tables: &[&str]) -> Result<Vec<PathBuf>> {
    let mut dirs = vec![dir.to_path_buf()];
    dirs.extend(seed_runs(scene, dir)?.into_iter().map(|r| r.dir));
    Ok(dirs.iter().flat_map(|d| tables.iter().map(move |t| table_path(d, t))).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_runs_name_one_simulation_per_held_out_set() {
        let mut scene = Scene::embedded_default();
        let dir = Path::new("out/x");
        assert!(seed_runs(&scene, dir).unwrap().is_empty());
        scene.learning.split_by = SplitBy::Seed;
        scene.seed = 7;
        let runs = seed_runs(&scene, dir).unwrap();
        let sets: Vec<_> = runs.iter().map(|r| (r.set, r.seed, r.dir.clone())).collect();
        assert_eq!(
            sets,
            vec![("validation", 8, PathBuf::from("out/x/seeds/8")), ("test", 9, PathBuf::from("out/x/seeds/9"))]
        );
        assert_eq!(runs[1].scene(&scene).seed, 9);
        assert_eq!(runs[1].scene(&scene).particles, scene.particles);
        let inputs = learning_inputs(&scene, dir, &["edges"]).unwrap();
        assert_eq!(inputs.len(), 3);
        assert_eq!(inputs[2], PathBuf::from("out/x/seeds/9/edges.parquet"));
        scene.learning.validation_fraction = 0.0;
        let runs = seed_runs(&scene, dir).unwrap();
        assert_eq!(runs.iter().map(|r| (r.set, r.seed)).collect::<Vec<_>>(), vec![("test", 9)]);
        scene.seed = u64::MAX - 1;
        let e = seed_runs(&scene, dir).unwrap_err().to_string();
        assert!(e.contains("seed") && e.contains("u64"), "{e}");
    }

    #[test]
    fn an_output_with_an_older_schema_is_not_up_to_date() {
        use crate::tables::{PairsTable, ParticlesTable};
        let dir = tempfile::tempdir().unwrap();
        let scene = Scene::embedded_default();
        let path = dir.path().join("particles.parquet");
        let prov = provenance("simulate", "0", &scene, &[]).unwrap();
        crate::io::write_table(&path, &ParticlesTable::default(), &prov).unwrap();
        assert!(is_up_to_date("simulate", &scene, &[], &[&path]));
        // The same provenance over other columns (as a file from before a column was
        // added would have) is stale.
        crate::io::write_table(&path, &PairsTable::default(), &prov).unwrap();
        assert!(!is_up_to_date("simulate", &scene, &[], &[&path]));
        // Files that are not tables are judged by their provenance alone.
        let other = dir.path().join("notes.parquet");
        crate::io::write_table(&other, &PairsTable::default(), &prov).unwrap();
        assert!(is_up_to_date("simulate", &scene, &[], &[&other]));
    }
}
