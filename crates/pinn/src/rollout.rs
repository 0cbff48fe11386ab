//! Learned-force rollouts: the trained model inside the dynamics (the study's set-up),
//! compared with a ground-truth rollout from the same start and the same noise.
//!
//! [`LearnedForces`] implements [`particles::model::PairForceModel`]: once per step it
//! builds one snapshot from the simulator's state (positions, angles, the neighbour pairs
//! with their minimum-image separations, the fluid stress at each particle), runs one
//! forward pass, and returns f̂_ij per pair and, per particle, g_i = F̃_i − Σ_j f̂_ij (the
//! learned propulsion plus the refinement's correction), which replaces the analytic
//! propulsion and traction ([`particles::model::ParticleForce::ReplaceAnalytic`]). The
//! integrator, noise stream and fluid coupling are the ground truth's, so the difference
//! between the two rollouts is the model's error alone. The EGNN alone runs through the
//! burn-free pass ([`egnn::infer`]: reused buffers, rayon over receiver blocks, no
//! allocation per step once the pair count has been reached); other models through
//! burn's forward pass.

use egnn::Snapshot;
use particles::model::{ModelError, ModelOutput, PairForceModel, ParticleForce, StepInput};
use particles::observables::{CompareOptions, Comparison, compare};
use particles::rollout::{RolloutOptions, rollout};

use crate::predict::predict;
use crate::train::Trained;
use crate::transfer::Predictor;

/// A trained joint model as the simulator's force law.
#[derive(Debug)]
pub struct LearnedForces {
    predictor: Predictor,
    label: String,
    evaluations: u64,
}

impl LearnedForces {
    /// Wraps `trained`; `label` names it in messages and reports.
    pub fn new(trained: Trained, label: impl Into<String>) -> Self {
        Self { predictor: Predictor::new(trained), label: label.into(), evaluations: 0 }
    }

    /// Forward passes so far (one per step).
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }
}

impl PairForceModel for LearnedForces {
    fn name(&self) -> String {
        self.label.clone()
    }

    fn particle_force(&self) -> ParticleForce {
        ParticleForce::ReplaceAnalytic
    }

    fn evaluate(&mut self, input: &StepInput<'_>, out: &mut ModelOutput) -> Result<(), ModelError> {
        let n = input.x.len();
        self.evaluations += 1;
        if let Some(inference) = self.predictor.native() {
            let pairs = input.pairs;
            inference.run_with(input.theta, pairs.len(), |k| ([pairs[k].i, pairs[k].j], [pairs[k].dx, pairs[k].dy]));
            out.pair_f.copy_from_slice(&inference.pair_force);
            for (i, f) in inference.propulsion_force.iter().enumerate() {
                out.particle_f[0][i] = f[0];
                out.particle_f[1][i] = f[1];
            }
            return Ok(());
        }
        let snapshot = Snapshot {
            step: input.step,
            positions: (0..n).map(|i| [input.x[i], input.y[i]]).collect(),
            theta: input.theta.to_vec(),
            pairs: input.pairs.iter().map(|p| [p.i, p.j]).collect(),
            r_ij: input.pairs.iter().map(|p| [p.dx, p.dy]).collect(),
            pair_force: None,
            force: None,
            velocity: None,
            drift: None,
            fluid_velocity: None,
            stress: Some((0..n).map(|i| [input.sigma[0][i], input.sigma[1][i]]).collect()),
        };
        let prediction =
            predict(self.predictor.trained(), &[&snapshot]).pop().ok_or("the model returned no prediction")?;
        out.pair_f.copy_from_slice(&prediction.pair_force);
        for i in 0..n {
            out.particle_f[0][i] = prediction.force[i][0] - prediction.interaction[i][0];
            out.particle_f[1][i] = prediction.force[i][1] - prediction.interaction[i][1];
        }
        Ok(())
    }
}

/// A learned-force rollout beside the ground truth's.
#[derive(Debug, Clone)]
pub struct RolloutComparison {
    /// MSD, orientation correlation and g(r) over time.
    pub comparison: Comparison,
    /// Steps per second of the ground-truth pair law (whole steps: forces, neighbours,
    /// integration, recording).
    pub reference_steps_per_second: f64,
    /// Steps per second with the learned forces.
    pub model_steps_per_second: f64,
}

/// Runs the scene with the ground truth and with `model` from the same start and compares
/// MSD, orientation correlation and g(r) over time.
pub fn compare_rollouts(
    scene: &shared::Scene,
    model: &mut LearnedForces,
    options: &RolloutOptions,
) -> particles::Result<RolloutComparison> {
    let reference = rollout(scene, None, options)?;
    let learned = rollout(scene, Some(model), options)?;
    let rate = |r: &particles::rollout::Rollout| r.steps_run as f64 / r.wall_seconds.max(f64::MIN_POSITIVE);
    Ok(RolloutComparison {
        comparison: compare(&reference, &learned, &CompareOptions::for_side(scene.domain.side))?,
        reference_steps_per_second: rate(&reference),
        model_steps_per_second: rate(&learned),
    })
}
