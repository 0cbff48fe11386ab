//! Provenance: where a table came from, stored as JSON in the Parquet footer under the
//! key [`PROVENANCE_KEY`] so that any Parquet reader can see it.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Footer key-value metadata key holding the provenance JSON.
pub const PROVENANCE_KEY: &str = "activeforce.provenance";

/// What produced a table: the stage, its version, the scene and the inputs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct Provenance {
    /// The stage that wrote the table (`simulate`, `graph`, ...).
    pub stage: String,
    /// Version of the crate that wrote it.
    pub crate_version: String,
    /// Hash of the stage's configuration (the scene hash, or the hash of the options
    /// of a stage run without a scene).
    pub scene_hash: String,
    /// Master seed.
    pub seed: u64,
    /// Input file name → content hash (hex BLAKE3).
    pub inputs: BTreeMap<String, String>,
}

impl Provenance {
    /// Provenance for `stage` with no inputs yet.
    pub fn new(stage: &str, crate_version: &str, scene_hash: &str, seed: u64) -> Self {
        Self {
            stage: stage.into(),
            crate_version: crate_version.into(),
            scene_hash: scene_hash.into(),
            seed,
            inputs: BTreeMap::new(),
        }
    }

    /// Records an input file by the hash of its content, under its file name.
    pub fn with_input(self, path: &Path) -> Result<Self> {
        let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into());
        self.with_input_as(name, path)
    }

    /// Records an input file by the hash of its content, under `name`.
    pub fn with_input_as(mut self, name: String, path: &Path) -> Result<Self> {
        self.inputs.insert(name, file_hash(path)?);
        Ok(self)
    }

    /// The JSON text stored in the footer.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("provenance always serialises")
    }
}

/// Hex BLAKE3 hash of a file's bytes.
pub fn file_hash(path: &Path) -> Result<String> {
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut hasher = blake3::Hasher::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buf).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher.finalize().to_hex().to_string())
}

/// Hex BLAKE3 hash of a value's JSON serialisation (field order is declaration order,
/// so the hash is stable for a given struct definition).
pub fn hash_json<T: Serialize>(value: &T) -> String {
    let json = serde_json::to_vec(value).expect("value serialises to JSON");
    blake3::hash(&json).to_hex().to_string()
}
