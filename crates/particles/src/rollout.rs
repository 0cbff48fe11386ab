//! Rollouts: run the dynamics with a pair-force model (or the ground truth) from a given
//! start and keep a trajectory with **unwrapped** positions, stopping cleanly when the
//! dynamics become unstable.
//!
//! The simulator wraps positions into [0, L) after every step ([`crate::state`]); the
//! `particles` table records the wrapped x, y and the unwrapped step velocity v = Δr/dt.
//! A rollout instead accumulates the unwrapped position r̃_i(n+1) = r̃_i(n) + Δr_i(n)
//! itself, so MSD is exact however far particles travel. [`Trajectory::from_particles`]
//! rebuilds unwrapped positions from a recorded table by the minimum image between
//! consecutive recorded steps (valid while no particle moves L/2 between two records; it
//! errors otherwise).
//!
//! A rollout stops at the first unstable step and says why ([`InstabilityKind`]): a
//! non-finite force, the steric guard ([`crate::Error::TimeStepTooLarge`]: a force that
//! would move a particle farther than `time.max_displacement` diameters in one step), a
//! user threshold on |F_i| ([`RolloutOptions::max_force`]), or a fluid blow-up. The
//! trajectory up to that step is kept; nothing non-finite is ever stored.

use std::time::Instant;

use graph::Periodic;
use shared::Scene;
use shared::tables::ParticlesTable;

use crate::dynamics::{Simulation, Timings};
use crate::error::{Error, Result};
use crate::model::PairForceModel;
use crate::state::ParticleState;

/// Options of a rollout.
#[derive(Debug, Clone, PartialEq)]
pub struct RolloutOptions {
    /// Steps to run (default: the scene's `time.steps`).
    pub steps: Option<u64>,
    /// Keep a frame every this many steps (≥ 1; step 0 is always kept).
    pub every: u64,
    /// Stop when some |F_i| exceeds this (force units); `None`: no threshold.
    pub max_force: Option<f64>,
    /// Start from this state instead of the scene's random initial state.
    pub start: Option<ParticleState>,
}

impl Default for RolloutOptions {
    fn default() -> Self {
        Self { steps: None, every: 10, max_force: None, start: None }
    }
}

/// One kept state.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Completed steps.
    pub step: u64,
    /// Wrapped x_i ∈ [0, L).
    pub x: Vec<f64>,
    /// Wrapped y_i ∈ [0, L).
    pub y: Vec<f64>,
    /// Unwrapped x̃_i (x̃_i(0) = x_i(0)).
    pub xu: Vec<f64>,
    /// Unwrapped ỹ_i.
    pub yu: Vec<f64>,
    /// θ_i ∈ [−π, π).
    pub theta: Vec<f64>,
}

/// Frames of one run in a periodic box.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Box side L.
    pub side: f64,
    /// Time per step (`time.dt`).
    pub dt: f64,
    /// The frames, by increasing step.
    pub frames: Vec<Frame>,
}

impl Trajectory {
    /// Time of frame `k` relative to the first frame.
    pub fn time(&self, k: usize) -> f64 {
        (self.frames[k].step - self.frames[0].step) as f64 * self.dt
    }

    /// A trajectory from a `particles` table (rows grouped by step, ids 0..N per step),
    /// unwrapped by the minimum image between consecutive recorded steps. Errors name the
    /// step when a step has a different particle set, or when some particle's recorded
    /// velocity says it moved more than L/2 between two records (so the unwrapping would
    /// be ambiguous).
    pub fn from_particles(table: &ParticlesTable, side: f64, dt: f64) -> Result<Self> {
        let space = Periodic::new(side)?;
        let mut frames: Vec<Frame> = Vec::new();
        let mut k = 0;
        let rows = table.step.len();
        while k < rows {
            let step = table.step[k];
            let end = k + table.step[k..].iter().take_while(|&&s| s == step).count();
            let n = end - k;
            let bad = |message: String| Error::Shared(shared::Error::invalid("particles", step, &message));
            if (k..end).any(|r| table.id[r] as usize != r - k) {
                return Err(bad("ids of a step must be 0..N in order".into()));
            }
            let (x, y, theta) = (table.x[k..end].to_vec(), table.y[k..end].to_vec(), table.theta[k..end].to_vec());
            let (xu, yu) = match frames.last() {
                None => (x.clone(), y.clone()),
                Some(prev) => {
                    if prev.x.len() != n {
                        return Err(bad(format!("has {n} particles, the previous step {}", prev.x.len())));
                    }
                    let span = (step - prev.step) as f64 * dt;
                    let (mut xu, mut yu) = (prev.xu.clone(), prev.yu.clone());
                    for i in 0..n {
                        // The recorded step velocity bounds how far the particle went.
                        let v = (table.vx[k + i].powi(2) + table.vy[k + i].powi(2)).sqrt();
                        if v * span >= 0.5 * side {
                            return Err(bad(format!(
                                "particle {i} may have moved {:.3} > L/2 since step {}: record more often",
                                v * span,
                                prev.step
                            )));
                        }
                        let d = space.displacement([x[i], y[i]], [prev.x[i], prev.y[i]]);
                        xu[i] += d[0];
                        yu[i] += d[1];
                    }
                    (xu, yu)
                }
            };
            frames.push(Frame { step, x, y, xu, yu, theta });
            k = end;
        }
        Ok(Self { side, dt, frames })
    }
}

/// Why a rollout stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InstabilityKind {
    /// A force was NaN or infinite.
    NonFinite,
    /// The steric guard fired: a force would move a particle too far in one step.
    StericGuard,
    /// Some |F_i| exceeded [`RolloutOptions::max_force`].
    Threshold,
    /// The lattice-Boltzmann fluid diverged.
    Fluid,
}

impl InstabilityKind {
    /// Lower-case name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::NonFinite => "non-finite force",
            Self::StericGuard => "steric guard",
            Self::Threshold => "force threshold",
            Self::Fluid => "fluid",
        }
    }
}

/// The first unstable step of a rollout.
#[derive(Debug, Clone, PartialEq)]
pub struct Instability {
    /// The step whose forces (or fluid update) failed; the state at this step is the
    /// last frame-worthy good state.
    pub step: u64,
    /// Its time, step · dt.
    pub time: f64,
    /// What happened.
    pub kind: InstabilityKind,
    /// The one-line message.
    pub message: String,
}

/// The result of a rollout.
#[derive(Debug, Clone)]
pub struct Rollout {
    /// The model's name ("ground truth" without a model).
    pub model: String,
    /// The kept frames (up to the last good state).
    pub trajectory: Trajectory,
    /// `Some` when the run stopped early.
    pub instability: Option<Instability>,
    /// Steps completed.
    pub steps_run: u64,
    /// Pair-force evaluations (sum over steps of the neighbour pairs): the machine-
    /// independent cost of the forces.
    pub pair_evaluations: u64,
    /// Wall time of the whole rollout (seconds).
    pub wall_seconds: f64,
    /// Time per component.
    pub timings: Timings,
}

/// Runs `scene` with `model` (`None`: the ground-truth law) and keeps frames every
/// `options.every` steps. Errors only for a bad scene or start; instabilities end the
/// rollout with [`Rollout::instability`] set.
///
/// A model rollout against the ground truth, from the same start and noise:
///
/// ```
/// use particles::observables::{CompareOptions, compare};
/// use particles::rollout::{RolloutOptions, rollout};
/// let scene = shared::Scene::from_toml_str(include_str!("../../../data/scenes/tiny.toml"), "tiny").unwrap();
/// let options = RolloutOptions { steps: Some(100), every: 20, ..Default::default() };
/// let truth = rollout(&scene, None, &options).unwrap();
/// let mut model = particles::model::Scaled { inner: particles::GroundTruth::new(&scene), factor: 1.1 };
/// let learned = rollout(&scene, Some(&mut model), &options).unwrap();
/// let c = compare(&truth, &learned, &CompareOptions::for_side(scene.domain.side)).unwrap();
/// assert!(learned.instability.is_none() && c.rows.len() == 6 && c.last().unwrap().position_rms > 0.0);
/// ```
pub fn rollout(scene: &Scene, mut model: Option<&mut dyn PairForceModel>, options: &RolloutOptions) -> Result<Rollout> {
    let t0 = Instant::now();
    let mut sim = match &options.start {
        Some(s) => {
            if s.len() != scene.particles.count {
                return Err(Error::Shared(shared::Error::invalid(
                    "rollout start",
                    s.len(),
                    format!("must have particles.count = {} particles", scene.particles.count),
                )));
            }
            Simulation::with_state(scene, s.clone())?
        }
        None => Simulation::new(scene)?,
    };
    let name = model.as_ref().map_or_else(|| "ground truth".to_string(), |m| m.name());
    let total = options.steps.unwrap_or(scene.time.steps);
    let every = options.every.max(1);
    let start = sim.state.step;
    let (mut xu, mut yu) = (sim.state.x.clone(), sim.state.y.clone());
    let mut frames = Vec::new();
    let mut pair_evaluations = 0u64;
    let mut instability = None;
    let unstable =
        |step: u64, kind, message: String| Instability { step, time: step as f64 * scene.time.dt, kind, message };
    loop {
        let n = sim.state.step;
        if (n - start).is_multiple_of(every) {
            let s = &sim.state;
            frames.push(Frame {
                step: n,
                x: s.x.clone(),
                y: s.y.clone(),
                xu: xu.clone(),
                yu: yu.clone(),
                theta: s.theta.clone(),
            });
        }
        if n - start >= total {
            break;
        }
        match sim.evaluate_with(model.as_deref_mut()) {
            Ok(()) => {}
            Err(e @ Error::TimeStepTooLarge { displacement, .. }) => {
                let kind =
                    if displacement.is_finite() { InstabilityKind::StericGuard } else { InstabilityKind::NonFinite };
                instability = Some(unstable(n, kind, e.to_string()));
                break;
            }
            Err(e @ Error::Lbm(_)) => {
                instability = Some(unstable(n, InstabilityKind::Fluid, e.to_string()));
                break;
            }
            Err(e) => return Err(e),
        }
        pair_evaluations += sim.pairs().len() as u64;
        if let Some(limit) = options.max_force {
            let f = &sim.eval.f;
            let (worst, fmax) = (0..f[0].len())
                .map(|i| (i, f[0][i].hypot(f[1][i])))
                .fold((0, 0.0f64), |a, b| if b.1 > a.1 { b } else { a });
            if fmax > limit {
                let message = format!("at step {n} particle {worst} has |F| = {fmax:.3e} > max_force {limit:.3e}");
                instability = Some(unstable(n, InstabilityKind::Threshold, message));
                break;
            }
        }
        let dr = &sim.eval.dr;
        for i in 0..xu.len() {
            xu[i] += dr[0][i];
            yu[i] += dr[1][i];
        }
        match sim.advance_with(model.as_deref_mut()) {
            Ok(()) => {}
            Err(e @ Error::Lbm(_)) => {
                // The particles' state is not yet moved when the lattice step fails.
                let dr = &sim.eval.dr;
                for i in 0..xu.len() {
                    xu[i] -= dr[0][i];
                    yu[i] -= dr[1][i];
                }
                instability = Some(unstable(n, InstabilityKind::Fluid, e.to_string()));
                break;
            }
            Err(e) => return Err(e),
        }
    }
    Ok(Rollout {
        model: name,
        trajectory: Trajectory { side: scene.domain.side, dt: scene.time.dt, frames },
        instability,
        steps_run: sim.state.step - start,
        pair_evaluations,
        wall_seconds: t0.elapsed().as_secs_f64(),
        timings: sim.timings,
    })
}
