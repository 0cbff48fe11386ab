//! Online training: learn while `simulate` produces snapshots (the study trains online).
//!
//! The simulation runs on its own thread and sends every recorded snapshot, as soon as it
//! is recorded, to the trainer over a bounded channel. The split is the scene's, by step:
//! the number of recorded steps is known from `[record]`, so each arriving snapshot's set
//! (train, validation, test) is known at once. Training
//!
//! 1. waits for the first `batch_size` training snapshots and fits the input/output
//!    scalings and the Fourier map on them (an online learner cannot see later data);
//! 2. runs one epoch per newly recorded snapshot over the training snapshots received so
//!    far (waiting for each, so the result does not depend on how fast the simulation
//!    runs relative to training: same seed, same model), with model selection on the validation snapshots received so
//!    far (on the training ones until the first validation snapshot arrives; the best
//!    model is re-selected whenever the validation set grows, since losses on different
//!    sets do not compare);
//! 3. once the simulation is done, goes on with ordinary epochs over the complete split
//!    until the epoch budget or early stopping ends it.
//!
//! Epochs count towards `epochs` from the first one, so an online run and an offline run
//! of the same scene do the same number of epochs; the online run's early epochs see fewer
//! snapshots. The result is the same kind as [`crate::train::train`]'s (a checkpoint and
//! a [`Trained`]), plus the simulated tables, which the stage writes like `simulate` does.

use std::sync::mpsc;

use egnn::data::minimum_image;
use egnn::{Snapshot, Split};
use particles::Simulation;
use particles::record::{Recorder, Tables};
use particles::run::is_recorded;

use crate::error::{Error, Result};
use crate::train::{Domain, EpochReport, PinnConfig, TrainOptions, Trained, Trainer};

/// Number of steps the scene records.
pub fn recorded_steps(scene: &shared::Scene) -> usize {
    (0..=scene.time.steps).filter(|&n| is_recorded(scene, n)).count()
}

/// The snapshot of the rows recorded last: particles rows `p0..` and pairs rows `q0..`.
fn snapshot_of(tables: &Tables, p0: usize, q0: usize, side: f64) -> Snapshot {
    let t = &tables.particles;
    let rows = p0..t.step.len();
    let positions: Vec<[f64; 2]> = rows.clone().map(|r| [t.x[r], t.y[r]]).collect();
    let pick = |a: &[f64], b: &[f64]| -> Vec<[f64; 2]> { rows.clone().map(|r| [a[r], b[r]]).collect() };
    let pr = &tables.pairs;
    let pairs: Vec<[u32; 2]> = (q0..pr.step.len()).map(|k| [pr.i[k], pr.j[k]]).collect();
    let r_ij = pairs.iter().map(|&[i, j]| minimum_image(positions[i as usize], positions[j as usize], side)).collect();
    Snapshot {
        step: t.step[p0],
        theta: rows.clone().map(|r| t.theta[r]).collect(),
        pair_force: Some((q0..pr.step.len()).map(|k| [pr.fx[k], pr.fy[k]]).collect()),
        force: Some(pick(&t.f_x, &t.f_y)),
        velocity: Some(pick(&t.vx, &t.vy)),
        drift: Some(pick(&t.drift_x, &t.drift_y)),
        fluid_velocity: Some(pick(&t.ux, &t.uy)),
        stress: Some(pick(&t.sxx, &t.sxy)),
        positions,
        pairs,
        r_ij,
    }
}

/// Runs the scene's simulation, sending each recorded snapshot; returns the tables.
fn simulate(scene: &shared::Scene, tx: mpsc::SyncSender<Snapshot>) -> particles::Result<Tables> {
    let mut sim = Simulation::new(scene)?;
    let mut recorder = Recorder::new(scene);
    let total = scene.time.steps;
    loop {
        let n = sim.state.step;
        let record = is_recorded(scene, n);
        if n < total || record {
            sim.evaluate()?;
        }
        if record {
            let (p0, q0) = (recorder.tables.particles.step.len(), recorder.tables.pairs.step.len());
            recorder.record(&sim);
            // A closed channel means the trainer failed; the simulation still finishes so
            // its tables can be written.
            let _ = tx.send(snapshot_of(&recorder.tables, p0, q0, scene.domain.side));
        }
        if n >= total {
            break;
        }
        sim.advance()?;
    }
    Ok(recorder.tables)
}

/// What an online run produced.
#[derive(Debug)]
pub struct OnlineRun {
    /// The trained model.
    pub trained: Trained,
    /// Every recorded snapshot, in step order.
    pub snapshots: Vec<Snapshot>,
    /// The simulated tables (`particles`, `pairs`, `fields`).
    pub tables: Tables,
    /// Epochs that ran while the simulation was still producing snapshots.
    pub online_epochs: usize,
}

/// Trains `config` while simulating `scene` (see the module docs).
pub fn train_online(
    scene: &shared::Scene,
    config: &PinnConfig,
    options: &TrainOptions,
    progress: &mut dyn FnMut(&EpochReport),
) -> Result<OnlineRun> {
    let count = recorded_steps(scene);
    if scene.learning.split_by == shared::scene::SplitBy::Seed {
        return Err(egnn::Error::Unsupported {
            split_by: "seed",
            message: "online training sees one simulation as it runs; split it by step, or train \
                      offline (`pinn train` without --online) on the held-out simulations"
                .into(),
        }
        .into());
    }
    let split = Split::from_scene(scene, count)?;
    let domain = Domain::of(scene);
    let (tx, rx) = mpsc::sync_channel::<Snapshot>(4);
    std::thread::scope(|scope| {
        let sim = scope.spawn(move || simulate(scene, tx));
        let outcome = (|| -> Result<(Trained, Vec<Snapshot>, usize)> {
            let mut snapshots: Vec<Snapshot> = Vec::with_capacity(count);
            let mut done = false;
            let first = config.batch_size.min(split.train.len()).max(1);
            while snapshots.len() < first {
                match rx.recv() {
                    Ok(s) => snapshots.push(s),
                    Err(_) => {
                        return Err(Error::MissingInput("the simulation ended before any training snapshot".into()));
                    }
                }
            }
            let steps_per_epoch = split.train.len().div_ceil(config.batch_size.max(1));
            let refs: Vec<&Snapshot> = snapshots.iter().collect();
            let mut trainer = Trainer::start(&refs, &split, domain, config, options, steps_per_epoch)?;
            let (mut validation_key, mut validation) = (usize::MAX, Vec::new());
            let mut online_epochs = 0;
            while trainer.running() {
                // One new snapshot per online epoch (blocking), so the run does not depend
                // on how fast the simulation is relative to training: same seed, same model.
                if !done && trainer.state.epochs_done > 0 {
                    match rx.recv() {
                        Ok(s) => snapshots.push(s),
                        Err(_) => done = true,
                    }
                }
                let have = snapshots.len();
                let train: Vec<usize> = split.train.iter().copied().filter(|&i| i < have).collect();
                let val: Vec<usize> = split.validation.iter().copied().filter(|&i| i < have).collect();
                let val = if val.is_empty() { train.clone() } else { val };
                let key = val.len() + if split.validation.iter().any(|&i| i < have) { 0 } else { 1 << 32 };
                if key != validation_key {
                    validation = trainer.batches(&snapshots, &val);
                    trainer.reset_selection();
                    validation_key = key;
                }
                if !done {
                    online_epochs += 1;
                }
                let report = trainer.epoch(&snapshots, &train, &validation)?;
                progress(&report);
            }
            // The epoch budget may end before the simulation: collect the rest.
            while !done {
                match rx.recv() {
                    Ok(s) => snapshots.push(s),
                    Err(_) => done = true,
                }
            }
            Ok((trainer.finish(&split), snapshots, online_epochs))
        })();
        drop(rx);
        let tables = sim.join().map_err(|_| Error::MissingInput("the simulation thread panicked".into()))?;
        let tables = tables.map_err(|e| Error::MissingInput(format!("simulate: {e}")))?;
        let (trained, snapshots, online_epochs) = outcome?;
        if snapshots.len() != count {
            return Err(Error::MissingInput(format!("expected {count} recorded snapshots, got {}", snapshots.len())));
        }
        Ok(OnlineRun { trained, snapshots, tables, online_epochs })
    })
}
