//! The contract between stages and the pipeline runner.
//!
//! A run directory holds one Parquet file per table, named `<table>.parquet`. A stage
//! reads its input tables from the directory and writes its output tables there, each
//! with provenance naming the scene hash and the hash of every input file. The runner
//! skips a stage whose outputs all exist with provenance matching the current scene
//! and inputs ([`is_up_to_date`]).

use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::provenance::{Provenance, file_hash};
use crate::scene::Scene;

/// The file of table `name` in run directory `dir`.
pub fn table_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.parquet"))
}

/// Provenance for the outputs of `stage`, recording the scene and each input file.
pub fn provenance(stage: &str, crate_version: &str, scene: &Scene, inputs: &[&Path]) -> Result<Provenance> {
    let mut prov = Provenance::new(stage, crate_version, &scene.hash(), scene.seed);
    for input in inputs {
        prov = prov.with_input(input)?;
    }
    Ok(prov)
}

/// True when every output exists and carries provenance from `stage` with the current
/// scene hash and the current hashes of `inputs`. Any unreadable file counts as stale.
pub fn is_up_to_date(stage: &str, scene: &Scene, inputs: &[&Path], outputs: &[&Path]) -> bool {
    if outputs.is_empty() {
        return false;
    }
    let Ok(expected) = provenance(stage, "", scene, inputs) else { return false };
    outputs.iter().all(|out| match crate::io::read_provenance(out) {
        Ok(Some(p)) => p.stage == expected.stage && p.scene_hash == expected.scene_hash && p.inputs == expected.inputs,
        _ => false,
    })
}

/// Hash of an input file, re-exported for stages that record non-table inputs.
pub fn input_hash(path: &Path) -> Result<String> {
    file_hash(path)
}
