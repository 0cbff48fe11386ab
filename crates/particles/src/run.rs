//! The run loop: step the simulation over the scene's `time.steps`, record at the
//! `[record]` schedule, checkpoint, resume.
//!
//! Step numbers count completed steps (0 is the initial state) and the recorded steps
//! are `record.start, record.start + every, … ≤ time.steps`. At a recorded step n the
//! state is evaluated (every force term at state n and the displacement n → n + 1) and
//! recorded before it advances; at n = `time.steps` the run evaluates, records if n is
//! scheduled, and stops without advancing.

use std::path::PathBuf;
use std::time::Instant;

use shared::Scene;

use crate::checkpoint::Checkpoint;
use crate::dynamics::{Simulation, Timings};
use crate::error::{Error, Result};
use crate::model::PairForceModel;
use crate::record::{Recorder, Tables};

/// Options of a run beyond the scene.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOptions {
    /// Checkpoint file. Written every `checkpoint_every` steps, when the run stops at
    /// `stop_after`, and (holding the last good state) when the time step turns out too
    /// large for the steric core.
    pub checkpoint: Option<PathBuf>,
    /// Steps between checkpoints (0: only at `stop_after` and on a too-large step).
    pub checkpoint_every: u64,
    /// Continue from `checkpoint` if the file exists (it must come from the same scene).
    pub resume: bool,
    /// Stop (with a checkpoint) once this many steps are complete, as if interrupted.
    pub stop_after: Option<u64>,
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The recorded tables (complete unless `stopped_at` is set).
    pub tables: Tables,
    /// Time per component.
    pub timings: Timings,
    /// Particle steps taken in this invocation.
    pub steps_run: u64,
    /// The step the run resumed from (0 for a fresh run).
    pub resumed_from: u64,
    /// `Some(step)` when the run stopped early at `stop_after`.
    pub stopped_at: Option<u64>,
    /// Lattice nodes (0 without a fluid).
    pub lattice_nodes: usize,
    /// Lattice steps at the end.
    pub lattice_steps: u64,
    /// Peak number of neighbour pairs in one step.
    pub max_pairs: usize,
    /// Warnings of the run, one line each (e.g. the lattice Mach number above 0.1).
    pub warnings: Vec<String>,
}

/// True when step `n` is recorded.
pub fn is_recorded(scene: &Scene, n: u64) -> bool {
    let r = &scene.record;
    n >= r.start && n <= scene.time.steps && (n - r.start).is_multiple_of(r.every.max(1))
}

/// Runs `scene`; `progress(done, total)` is called after every step.
///
/// ```
/// let mut scene = shared::Scene::from_toml_str(include_str!("../../../data/scenes/tiny.toml"), "tiny").unwrap();
/// scene.time.steps = 30;
/// scene.record.start = 10;
/// scene.record.every = 10;
/// let out = particles::run::simulate(&scene, &Default::default(), &mut |_, _| {}).unwrap();
/// assert_eq!(out.tables.particles.step.len(), 3 * scene.particles.count); // steps 10, 20, 30
/// // Newton's third law holds per recorded step because every pair is written once.
/// assert!(!out.tables.pairs.fx.is_empty());
/// ```
pub fn simulate(scene: &Scene, options: &RunOptions, progress: &mut dyn FnMut(u64, u64)) -> Result<RunOutput> {
    run_loop(scene, options, None, progress)
}

/// Runs `scene` with `model` in place of the ground-truth pair law (see [`crate::model`]):
/// the same schedule, recording, checkpoints and guard as [`simulate`]; the tables record
/// the model's forces. With [`crate::model::GroundTruth`] the tables equal [`simulate`]'s
/// bit for bit. A model error stops the run with [`Error::Model`].
pub fn simulate_with_model(
    scene: &Scene,
    options: &RunOptions,
    model: &mut dyn PairForceModel,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RunOutput> {
    run_loop(scene, options, Some(model), progress)
}

fn run_loop(
    scene: &Scene,
    options: &RunOptions,
    mut model: Option<&mut dyn PairForceModel>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RunOutput> {
    let hash = scene.hash();
    let (mut sim, mut recorder) = match (&options.checkpoint, options.resume) {
        (Some(path), true) if path.exists() => {
            let ckpt = Checkpoint::read(path)?;
            if ckpt.scene_hash != hash {
                return Err(Error::checkpoint(path, "was written for a different scene (scene hash differs)"));
            }
            if ckpt.state.len() != scene.particles.count {
                return Err(Error::checkpoint(path, "particle count differs from the scene"));
            }
            let mut sim = Simulation::with_state(scene, ckpt.state)?;
            match (&mut sim.fluid, &ckpt.fluid) {
                (Some(f), Some(s)) => f.restore(s)?,
                (None, None) => {}
                _ => return Err(Error::checkpoint(path, "fluid presence differs from the scene")),
            }
            (sim, Recorder::with_tables(scene, ckpt.tables))
        }
        _ => (Simulation::new(scene)?, Recorder::new(scene)),
    };
    let resumed_from = sim.state.step;
    let total = scene.time.steps;
    let mut max_pairs = 0;
    let save = |sim: &mut Simulation, recorder: &Recorder| -> Result<()> {
        if let Some(path) = &options.checkpoint {
            let t = Instant::now();
            Checkpoint {
                scene_hash: hash.clone(),
                state: sim.state.clone(),
                fluid: sim.fluid.as_ref().map(|f| f.snapshot()),
                tables: recorder.tables.clone(),
            }
            .write(path)?;
            sim.timings.io += t.elapsed();
        }
        Ok(())
    };
    let mut stopped_at = None;
    loop {
        let n = sim.state.step;
        let record = is_recorded(scene, n);
        if n < total || record {
            if let Err(e) = sim.evaluate_with(model.as_deref_mut()) {
                if matches!(e, Error::TimeStepTooLarge { .. }) {
                    save(&mut sim, &recorder)?;
                }
                return Err(e);
            }
            max_pairs = max_pairs.max(sim.pairs().len());
        }
        if record {
            let t = Instant::now();
            recorder.record(&sim);
            sim.timings.record += t.elapsed();
        }
        if n >= total {
            break;
        }
        sim.advance_with(model.as_deref_mut())?;
        let done = sim.state.step;
        progress(done, total);
        if options.stop_after == Some(done) && done < total {
            save(&mut sim, &recorder)?;
            stopped_at = Some(done);
            break;
        }
        if options.checkpoint_every > 0 && done.is_multiple_of(options.checkpoint_every) && done < total {
            save(&mut sim, &recorder)?;
        }
    }
    Ok(RunOutput {
        steps_run: sim.state.step - resumed_from,
        resumed_from,
        stopped_at,
        lattice_nodes: sim.fluid.as_ref().map_or(0, |f| f.nodes() * f.nodes()),
        lattice_steps: sim.fluid.as_ref().map_or(0, |f| f.lattice_steps()),
        max_pairs,
        warnings: sim.fluid.as_ref().and_then(|f| f.mach_warning()).map(|w| w.to_string()).into_iter().collect(),
        timings: sim.timings,
        tables: recorder.tables,
    })
}
