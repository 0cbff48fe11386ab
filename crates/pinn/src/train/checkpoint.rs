//! Checkpoint IO: the run's fixed files, the best weights (replaced atomically when they
//! improve), `state.json` after every epoch, and loading a trained model (layout in the
//! [`super`] module docs).

use std::path::Path;

use burn::module::Module;
use egnn::{Scaling, Split};
use serde::Serialize;

use super::config::PinnConfig;
use super::{Trained, TrainingState, device};
use crate::batch::PhysicsScaling;
use crate::error::{Error, Result};
use crate::fourier::FourierMap;
use crate::model::Joint;

/// Clears `dir` of an earlier run's `best.bpk` and `state.json` and writes the run's
/// fixed files.
pub(super) fn start(
    dir: &Path,
    config: &PinnConfig,
    scaling: &Scaling,
    scales: &PhysicsScaling,
    fourier: &Option<FourierMap>,
    split: &Split,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::checkpoint(dir, e))?;
    for stale in ["best.bpk", "state.json"] {
        let p = dir.join(stale);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| Error::checkpoint(&p, e))?;
        }
    }
    write_json(&dir.join("config.json"), config)?;
    write_json(&dir.join("scaling.json"), scaling)?;
    write_json(&dir.join("physics.json"), scales)?;
    write_json(&dir.join("fourier.json"), fourier)?;
    write_json(&dir.join("split.json"), split)
}

pub(super) fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::checkpoint(path, e))?;
    Ok(shared::io::write_atomic(path, text.as_bytes())?)
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::checkpoint(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::checkpoint(path, e))
}

pub(super) fn save_best(dir: &Path, model: &Joint) -> Result<()> {
    let tmp = dir.join("best-next.bpk");
    model.clone().save_file(&tmp).map_err(|e| Error::checkpoint(&tmp, e))?;
    let path = dir.join("best.bpk");
    std::fs::rename(&tmp, &path).map_err(|e| Error::checkpoint(&path, e))
}

/// Loads a trained model from its checkpoint directory.
pub fn load(dir: &Path) -> Result<Trained> {
    let config: PinnConfig = read_json(&dir.join("config.json"))?;
    let scaling: Scaling = read_json(&dir.join("scaling.json"))?;
    let physics: PhysicsScaling = read_json(&dir.join("physics.json"))?;
    let fourier: Option<FourierMap> = read_json(&dir.join("fourier.json"))?;
    let split: Split = read_json(&dir.join("split.json"))?;
    let state: TrainingState = read_json(&dir.join("state.json"))?;
    let features = fourier.as_ref().map_or(0, FourierMap::outputs);
    let path = dir.join("best.bpk");
    let device = device();
    let model = egnn::train::seeded_init(&device, 0, || config.model.init(features, &device))
        .try_load_file(&path)
        .map_err(|e| Error::checkpoint(&path, e))?;
    Ok(Trained { model, config, scaling, physics, fourier, split, state, trace: Vec::new() })
}
