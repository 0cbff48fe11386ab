//! Checkpoint IO: the run's fixed files, one folder per completed epoch, the `latest`
//! pointer, exact resume and loading the best weights (layout in the [`super`] module
//! docs).

use std::path::{Path, PathBuf};

use burn::lr_scheduler::{LrScheduler, LrSchedulerRecord};
use burn::prelude::*;
use serde::Serialize;

use super::config::TrainingConfig;
use super::device::seeded_init;
use super::{TrainedModel, TrainingState};
use crate::adamw::AdamW;
use crate::data::{Scaling, Split};
use crate::error::Error;
use crate::model::Egnn;
use crate::optim::CosineWarmRestarts;

/// A checkpoint directory (see the module docs).
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// The checkpoint directory.
    pub dir: PathBuf,
    /// The newest complete epoch folder.
    pub epoch_dir: PathBuf,
}

fn ck_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::checkpoint(path, e)
}

/// Temporary file, fsync, rename: a reader sees the old file or the new one.
fn write_atomic(path: &Path, bytes: &[u8]) -> crate::Result<()> {
    Ok(shared::io::write_atomic(path, bytes)?)
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> crate::Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| ck_err(path, e))?;
    serde_json::from_str(&text).map_err(|e| ck_err(path, e))
}

fn to_json<T: Serialize>(value: &T) -> String {
    serde_json::to_string_pretty(value).expect("plain data serialises")
}

impl Checkpoint {
    /// The newest complete checkpoint in `dir`, if any.
    pub fn latest(dir: &Path) -> crate::Result<Option<Self>> {
        let pointer = dir.join("latest");
        if !pointer.exists() {
            return Ok(None);
        }
        let name = std::fs::read_to_string(&pointer).map_err(|e| ck_err(&pointer, e))?;
        let name = name.trim();
        // One folder name of this directory: no separators, no control characters.
        if name.is_empty() || name.starts_with('.') || name.contains(['/', '\\']) || name.chars().any(char::is_control)
        {
            return Err(ck_err(&pointer, format!("names {name:?}, not an epoch folder of {}", dir.display())));
        }
        let epoch_dir = dir.join(name);
        if !epoch_dir.is_dir() {
            return Err(ck_err(&pointer, format!("points at missing folder {}", epoch_dir.display())));
        }
        Ok(Some(Self { dir: dir.to_path_buf(), epoch_dir }))
    }

    /// Clears `dir` of earlier checkpoints and writes the run's fixed files.
    pub(super) fn start(dir: &Path, config: &TrainingConfig, scaling: &Scaling, split: &Split) -> crate::Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| ck_err(dir, e))?;
        let pointer = dir.join("latest");
        if pointer.exists() {
            std::fs::remove_file(&pointer).map_err(|e| ck_err(&pointer, e))?;
        }
        remove_epoch_dirs(dir, None)?;
        write_atomic(&dir.join("config.json"), burn::config::config_to_json(config).as_bytes())?;
        write_atomic(&dir.join("scaling.json"), to_json(scaling).as_bytes())?;
        write_atomic(&dir.join("split.json"), to_json(split).as_bytes())
    }

    pub(super) fn save(
        dir: &Path,
        model: &Egnn,
        best: &Egnn,
        optim: &AdamW,
        scheduler: &CosineWarmRestarts,
        state: &TrainingState,
    ) -> crate::Result<()> {
        let name = format!("epoch-{:06}", state.epochs_done);
        let ed = dir.join(&name);
        if ed.exists() {
            std::fs::remove_dir_all(&ed).map_err(|e| ck_err(&ed, e))?;
        }
        std::fs::create_dir_all(&ed).map_err(|e| ck_err(&ed, e))?;
        let p = ed.join("model.bpk");
        model.clone().save_file(&p).map_err(|e| ck_err(&p, e))?;
        let p = ed.join("best.bpk");
        best.clone().save_file(&p).map_err(|e| ck_err(&p, e))?;
        optim.save(&ed.join("optimizer.bin"))?;
        let p = ed.join("scheduler.bpk");
        scheduler.to_record().save(&p).map_err(|e| ck_err(&p, e))?;
        write_atomic(&ed.join("state.json"), to_json(state).as_bytes())?;
        write_atomic(&dir.join("latest"), name.as_bytes())?;
        remove_epoch_dirs(dir, Some(&name))
    }

    /// The saved training configuration.
    pub fn config(&self) -> crate::Result<TrainingConfig> {
        let p = self.dir.join("config.json");
        <TrainingConfig as burn::config::Config>::load(&p).map_err(|e| ck_err(&p, e))
    }

    /// The saved scaling.
    pub fn scaling(&self) -> crate::Result<Scaling> {
        read_json(&self.dir.join("scaling.json"))
    }

    /// The saved split.
    pub fn split(&self) -> crate::Result<Split> {
        read_json(&self.dir.join("split.json"))
    }

    /// The saved training state.
    pub fn state(&self) -> crate::Result<TrainingState> {
        read_json(&self.epoch_dir.join("state.json"))
    }

    pub(super) fn check_config(&self, config: &TrainingConfig) -> crate::Result<()> {
        // Only the epoch budget may change between an interrupted run and its resumption.
        let saved = self.config()?.with_epochs(0);
        let (a, b) =
            (burn::config::config_to_json(&saved), burn::config::config_to_json(&config.clone().with_epochs(0)));
        if a != b {
            return Err(ck_err(
                &self.dir.join("config.json"),
                "the saved training configuration differs from this run's (other than `epochs`); \
                 train without resume to start over",
            ));
        }
        write_atomic(&self.dir.join("config.json"), burn::config::config_to_json(config).as_bytes())
    }

    /// Loads the best-validation model for inference on `device`.
    pub fn load_best(&self, device: &Device) -> crate::Result<TrainedModel> {
        let config = self.config()?;
        let p = self.epoch_dir.join("best.bpk");
        let model =
            seeded_init(device, 0, || config.model.init(device)).try_load_file(&p).map_err(|e| ck_err(&p, e))?;
        Ok(TrainedModel { model, scaling: self.scaling()?, config, split: self.split()?, state: self.state()? })
    }

    pub(super) fn load_training(
        &self,
        template: &Egnn,
        optim: AdamW,
        mut scheduler: CosineWarmRestarts,
        base: &Device,
    ) -> crate::Result<(Egnn, AdamW, CosineWarmRestarts, Egnn, TrainingState)> {
        let p = self.epoch_dir.join("model.bpk");
        let model = template.clone().try_load_file(&p).map_err(|e| ck_err(&p, e))?;
        let optim = optim.load(&self.epoch_dir.join("optimizer.bin"))?;
        let p = self.epoch_dir.join("scheduler.bpk");
        scheduler.load_record(LrSchedulerRecord::load(&p).map_err(|e| ck_err(&p, e))?);
        let p = self.epoch_dir.join("best.bpk");
        let config = self.config()?;
        let best = seeded_init(base, 0, || config.model.init(base)).try_load_file(&p).map_err(|e| ck_err(&p, e))?;
        Ok((model, optim, scheduler, best, self.state()?))
    }
}

fn remove_epoch_dirs(dir: &Path, keep: Option<&str>) -> crate::Result<()> {
    let entries = std::fs::read_dir(dir).map_err(|e| ck_err(dir, e))?;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if name.starts_with("epoch-") && Some(name.as_str()) != keep {
            std::fs::remove_dir_all(entry.path()).map_err(|e| ck_err(&entry.path(), e))?;
        }
    }
    Ok(())
}
