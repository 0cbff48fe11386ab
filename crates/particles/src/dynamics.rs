//! Overdamped active Brownian dynamics, Euler–Maruyama (Itô), in a periodic box:
//!
//! ```text
//! F_i = Σ_j f_ij + γ_t v0 e_i + κ σ(r_i)·e_i
//! r_i ← wrap(r_i + dt (F_i/γ_t + u(r_i)) + √(2 D_t dt) ξ_i)
//! θ_i ← θ_i + dt ω(r_i)/2 + √(2 D_r dt) η_i          (vorticity term optional)
//! ```
//!
//! A step is split in two so that the labels recorded at step n are exactly the forces
//! that move the state from n to n + 1: [`Simulation::evaluate`] computes every force
//! term, the fluid samples and the proposed displacement at the current state (and
//! rejects a time step too large for the steric core *before* anything moves), then
//! [`Simulation::advance`] applies the displacement, forces the fluid with the swimmers'
//! dipoles and steps the lattice every `fluid.substeps` particle steps.
//!
//! Determinism: the pair list comes in a thread-independent order (graph crate), each
//! pair force is computed independently and scattered onto the particles sequentially in
//! that order, per-particle work is element-wise, and the noise is counter-based
//! ([`crate::noise`]); so the trajectory does not depend on the thread count, and a run
//! resumed from a checkpoint continues bit for bit.

use std::time::{Duration, Instant};

use graph::{NeighbourSearch, Pair, PairList, Periodic};
use rayon::prelude::*;
use shared::Scene;

use crate::error::{Error, Result};
use crate::fluid::FluidCoupling;
use crate::kernel::{PairParams, StericBound, pair_force, steric_time_step, traction};
use crate::model::{ModelOutput, PairForceModel, ParticleForce, StepInput};
use crate::noise::NoiseSource;
use crate::state::{ParticleState, wrap_angle};

/// Particles per parallel work item; below two chunks everything runs on one thread.
const CHUNK: usize = 2048;

/// The dynamics parameters of a scene, in particle units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsParams {
    /// Time step dt.
    pub dt: f64,
    /// Translational friction γ_t.
    pub friction: f64,
    /// Self-propulsion speed v0.
    pub v0: f64,
    /// Translational diffusion D_t.
    pub d_t: f64,
    /// Rotational diffusion D_r.
    pub d_r: f64,
    /// The pair law.
    pub pair: PairParams,
    /// Largest displacement by forces in one step before the step counts as too large
    /// (length): `time.max_displacement · force.diameter`.
    pub max_displacement: f64,
}

impl DynamicsParams {
    /// The parameters of `scene`.
    pub fn new(scene: &Scene) -> Self {
        Self {
            dt: scene.time.dt,
            friction: scene.particles.friction,
            v0: scene.particles.v0,
            d_t: scene.noise.translational,
            d_r: scene.noise.rotational,
            pair: PairParams::new(&scene.force),
            max_displacement: scene.time.max_displacement * scene.force.diameter,
        }
    }

    /// The steric core's time-step bound for these parameters (None without a core).
    pub fn steric_bound(&self) -> Option<StericBound> {
        steric_time_step(&self.pair, self.friction, self.v0)
    }
}

/// Everything evaluated at the current state: per-particle force terms, fluid samples,
/// the proposed displacement, and the pair list with each pair's force. Struct of
/// arrays, reused across steps.
#[derive(Debug, Clone, Default)]
pub struct Evaluation {
    /// Step of the state these values belong to.
    pub step: u64,
    /// Σ_j f_ij, x and y.
    pub f_int: [Vec<f64>; 2],
    /// γ_t v0 e_i.
    pub f_prop: [Vec<f64>; 2],
    /// κ σ(r_i)·e_i.
    pub f_hyd: [Vec<f64>; 2],
    /// F_i, the sum of the three.
    pub f: [Vec<f64>; 2],
    /// Fluid velocity u(r_i) at the nearest node.
    pub u: [Vec<f64>; 2],
    /// Stress σxx, σxy at the nearest node.
    pub sigma: [Vec<f64>; 2],
    /// Vorticity ω = ∂x u_y − ∂y u_x at the nearest node.
    pub omega: Vec<f64>,
    /// Proposed displacement of the step n → n + 1 (noise included, not wrapped).
    pub dr: [Vec<f64>; 2],
    /// Proposed angle increment.
    pub dtheta: Vec<f64>,
    /// Orientation e_i = (cos θ_i, sin θ_i), computed once per step.
    pub e: [Vec<f64>; 2],
    /// f_ij of each pair of [`Simulation::pairs`], in the pair list's order.
    pub pair_f: Vec<[f64; 2]>,
    normals: Vec<[f64; 4]>,
}

impl Evaluation {
    fn resize(&mut self, n: usize) {
        for v in [
            &mut self.e,
            &mut self.f_int,
            &mut self.f_prop,
            &mut self.f_hyd,
            &mut self.f,
            &mut self.u,
            &mut self.sigma,
            &mut self.dr,
        ] {
            v[0].resize(n, 0.0);
            v[1].resize(n, 0.0);
        }
        self.omega.resize(n, 0.0);
        self.dtheta.resize(n, 0.0);
        self.normals.resize(n, [0.0; 4]);
    }

    /// Bytes held per particle by the evaluation buffers (pairs excluded).
    pub const BYTES_PER_PARTICLE: usize = (8 * 2 + 2) * 8 + 32;
}

/// Wall-clock time spent per component.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// Neighbour search.
    pub neighbours: Duration,
    /// Pair forces and their accumulation.
    pub forces: Duration,
    /// Fluid: sampling, dipole forcing and lattice steps.
    pub fluid: Duration,
    /// Noise, totals, the steric check and the position update.
    pub integrate: Duration,
    /// Recording rows into tables.
    pub record: Duration,
    /// Writing tables and checkpoints.
    pub io: Duration,
}

impl Timings {
    /// Sum of all components.
    pub fn total(&self) -> Duration {
        self.neighbours + self.forces + self.fluid + self.integrate + self.record + self.io
    }

    /// One line: each component's seconds and share of the total.
    pub fn summary(&self) -> String {
        let total = self.total().as_secs_f64().max(1e-12);
        let parts = [
            ("forces", self.forces),
            ("neighbours", self.neighbours),
            ("fluid", self.fluid),
            ("integrate", self.integrate),
            ("record", self.record),
            ("io", self.io),
        ];
        parts
            .iter()
            .map(|(name, d)| format!("{name} {:.3}s ({:.0}%)", d.as_secs_f64(), 100.0 * d.as_secs_f64() / total))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A running simulation: the state, the fluid (if the scene has one), the neighbour
/// search and the reused evaluation buffers.
#[derive(Debug)]
pub struct Simulation {
    /// The dynamics parameters.
    pub params: DynamicsParams,
    /// The particles.
    pub state: ParticleState,
    /// The fluid coupling; `None` when the scene has no `[fluid]` (no lattice is built).
    pub fluid: Option<FluidCoupling>,
    /// The values at the current state, valid after [`Simulation::evaluate`].
    pub eval: Evaluation,
    /// Time per component so far.
    pub timings: Timings,
    space: Periodic,
    search: NeighbourSearch,
    no_pairs: PairList,
    dynamics_noise: NoiseSource,
    evaluated: bool,
    searched: bool,
    flat_pairs: Vec<Pair>,
    model_out: ModelOutput,
}

impl Simulation {
    /// A simulation of `scene` from its random initial state at step 0.
    pub fn new(scene: &Scene) -> Result<Self> {
        scene.validate()?;
        let space = Periodic::new(scene.domain.side)?;
        let min_distance = scene.particles.init_min_distance * scene.force.diameter;
        let state = ParticleState::random(scene.particles.count, &space, min_distance, scene.seed)?;
        Self::with_state(scene, state)
    }

    /// A simulation of `scene` from a given state (e.g. a checkpoint's); the fluid starts
    /// at rest at density `fluid.density`.
    pub fn with_state(scene: &Scene, state: ParticleState) -> Result<Self> {
        let params = DynamicsParams::new(scene);
        if let Some(b) = params.steric_bound()
            && params.dt > b.stable_dt
        {
            return Err(Error::StericBound {
                dt: params.dt,
                stable_dt: b.stable_dt,
                stiffness: b.stiffness,
                r_star: b.r_star,
                suggested_dt: b.suggested_dt,
            });
        }
        let space = Periodic::new(scene.domain.side)?;
        space.check_cutoff(scene.force.cutoff)?;
        let search = NeighbourSearch::new(space, scene.force.cutoff, state.len(), scene.graph.method)?;
        let fluid = match &scene.fluid {
            Some(cfg) => Some(FluidCoupling::new(cfg, scene.domain.side, scene.time.dt)?),
            None => None,
        };
        let mut eval = Evaluation::default();
        eval.resize(state.len());
        Ok(Self {
            params,
            state,
            fluid,
            eval,
            timings: Timings::default(),
            space,
            search,
            no_pairs: PairList::new(),
            dynamics_noise: NoiseSource::new(scene.seed, "dynamics"),
            evaluated: false,
            searched: false,
            flat_pairs: Vec::new(),
            model_out: ModelOutput::default(),
        })
    }

    /// The neighbour pairs of the last evaluation (i < j, r_ij = r_i − r_j), in the
    /// search's order; [`Evaluation::pair_f`] holds their forces. Empty when the pair law
    /// is identically zero and no model is in use (no search runs).
    pub fn pairs(&self) -> &PairList {
        if self.searched { self.search.pairs() } else { &self.no_pairs }
    }

    /// The periodic box.
    pub fn space(&self) -> &Periodic {
        &self.space
    }

    /// One whole step: [`Simulation::evaluate`] then [`Simulation::advance`].
    pub fn step(&mut self) -> Result<()> {
        self.evaluate()?;
        self.advance()
    }

    /// One whole step with a pair-force model in place of the ground-truth law.
    pub fn step_with(&mut self, model: &mut (dyn PairForceModel + '_)) -> Result<()> {
        self.evaluate_with(Some(&mut *model))?;
        self.advance_with(Some(model))
    }

    /// Computes every force term, the fluid samples and the proposed displacement at the
    /// current state. Errors with [`Error::TimeStepTooLarge`] (and leaves the state
    /// untouched) when a force would move a particle farther than the limit in one step.
    pub fn evaluate(&mut self) -> Result<()> {
        self.evaluate_with(None)
    }

    /// [`Simulation::evaluate`] with the pair forces (and, per
    /// [`PairForceModel::particle_force`], the per-particle force) from `model`; `None` is
    /// the ground-truth kernel, exactly as [`Simulation::evaluate`]. With a model the
    /// neighbour search always runs (even when the scene's own law is zero), the model sees
    /// the fluid samples of this step, and the steric guard checks the model's forces.
    pub fn evaluate_with<'m>(&mut self, model: Option<&mut (dyn PairForceModel + 'm)>) -> Result<()> {
        let n = self.state.len();
        let step = self.state.step;
        self.eval.resize(n);
        self.eval.step = step;
        let p = self.params;
        let parallel = n >= 2 * CHUNK;

        // Orientations, once per step (the pair kernel and the totals read them).
        let t0 = Instant::now();
        {
            let [ex, ey] = &mut self.eval.e;
            let theta = &self.state.theta;
            let one = |(i, (cx, sy)): (usize, (&mut f64, &mut f64))| (*sy, *cx) = theta[i].sin_cos();
            if parallel {
                ex.par_iter_mut().zip(ey.par_iter_mut()).enumerate().for_each(one);
            } else {
                ex.iter_mut().zip(ey.iter_mut()).enumerate().for_each(one);
            }
        }
        self.timings.integrate += t0.elapsed();

        // Pair forces.
        let t0 = Instant::now();
        self.searched = model.is_some() || !p.pair.is_zero();
        let pairs = if self.searched { self.search.rebuild(&self.state.x, &self.state.y)? } else { &self.no_pairs };
        let t1 = Instant::now();
        self.timings.neighbours += t1 - t0;
        if model.is_none() {
            compute_pair_forces(&self.eval.e, pairs, &p.pair, &mut self.eval.pair_f, parallel);
            scatter(pairs, &self.eval.pair_f, &mut self.eval.f_int);
        }
        let t2 = Instant::now();
        self.timings.forces += t2 - t1;

        // Fluid samples at the nearest node (zero without a fluid).
        match &self.fluid {
            Some(fluid) => {
                fluid.sample(&self.state.x, &self.state.y, &mut self.eval.u, &mut self.eval.sigma, &mut self.eval.omega)
            }
            None => {
                for v in [&mut self.eval.u, &mut self.eval.sigma] {
                    v[0].fill(0.0);
                    v[1].fill(0.0);
                }
                self.eval.omega.fill(0.0);
            }
        }
        let kappa = self.fluid.as_ref().map_or(0.0, |f| f.traction);
        let rotate = self.fluid.as_ref().is_some_and(|f| f.vorticity_rotation);
        let mut t3 = Instant::now();
        self.timings.fluid += t3 - t2;

        // A model's forces, evaluated once for all pairs, after the fluid samples it may read.
        let mut particle_force = ParticleForce::Analytic;
        if let Some(m) = model {
            self.flat_pairs.clear();
            self.flat_pairs.extend(pairs.iter().copied());
            self.model_out.reset(self.flat_pairs.len(), n);
            let e = &self.eval;
            let input = StepInput {
                step,
                side: self.space.side(),
                x: &self.state.x,
                y: &self.state.y,
                theta: &self.state.theta,
                ex: &e.e[0],
                ey: &e.e[1],
                pairs: &self.flat_pairs,
                sigma: [&e.sigma[0], &e.sigma[1]],
                u: [&e.u[0], &e.u[1]],
                omega: &e.omega,
            };
            particle_force = m.particle_force();
            if let Err(e) = m.evaluate(&input, &mut self.model_out) {
                return Err(Error::Model { model: m.name(), step, message: e.to_string() });
            }
            let out = &self.model_out;
            if out.pair_f.len() != self.flat_pairs.len() || out.particle_f.iter().any(|v| v.len() != n) {
                let fail = |message: String| Error::Model { model: m.name(), step, message };
                return Err(fail(format!(
                    "returned {} pair forces and {}/{} particle forces for {} pairs and {n} particles",
                    out.pair_f.len(),
                    out.particle_f[0].len(),
                    out.particle_f[1].len(),
                    self.flat_pairs.len()
                )));
            }
            self.eval.pair_f.clear();
            self.eval.pair_f.extend_from_slice(&out.pair_f);
            scatter(pairs, &self.eval.pair_f, &mut self.eval.f_int);
            let t = Instant::now();
            self.timings.forces += t - t3;
            t3 = t;
        }

        // Totals and the proposed displacement.
        let sqrt_t = (2.0 * p.d_t * p.dt).sqrt();
        let sqrt_r = (2.0 * p.d_r * p.dt).sqrt();
        let noise = &self.dynamics_noise;
        let e = &mut self.eval;
        let kernel = |start: usize, out: PerParticleMut<'_>| {
            noise.normals(step, start, out.normals);
            for k in 0..out.normals.len() {
                let (c, s) = (out.ex[k], out.ey[k]);
                let prop = [p.friction * p.v0 * c, p.friction * p.v0 * s];
                let hyd = traction(kappa, out.sxx[k], out.sxy[k], [c, s]);
                let f = [out.fix[k] + prop[0] + hyd[0], out.fiy[k] + prop[1] + hyd[1]];
                out.fpx[k] = prop[0];
                out.fpy[k] = prop[1];
                out.fhx[k] = hyd[0];
                out.fhy[k] = hyd[1];
                out.fx[k] = f[0];
                out.fy[k] = f[1];
                let z = out.normals[k];
                out.drx[k] = p.dt * (f[0] / p.friction + out.ux[k]) + sqrt_t * z[0];
                out.dry[k] = p.dt * (f[1] / p.friction + out.uy[k]) + sqrt_t * z[1];
                let spin = if rotate { 0.5 * p.dt * out.omega[k] } else { 0.0 };
                out.dth[k] = spin + sqrt_r * z[2];
            }
        };
        for_each_chunk(e, parallel, kernel);
        if particle_force != ParticleForce::Analytic {
            apply_particle_force(e, &self.model_out.particle_f, particle_force, &p, sqrt_t);
        }

        // The steric check: the largest displacement by forces alone, |F| dt / γ_t.
        let (worst, disp) = max_force_displacement(&e.f, p.dt / p.friction);
        let t4 = Instant::now();
        self.timings.integrate += t4 - t3;
        if disp.is_nan() || disp > p.max_displacement {
            let suggested = suggest_dt(&p, disp);
            return Err(Error::TimeStepTooLarge {
                step,
                particle: worst,
                displacement: disp,
                limit: p.max_displacement,
                dt: p.dt,
                suggested_dt: suggested,
            });
        }
        self.evaluated = true;
        Ok(())
    }

    /// Applies the evaluated step: moves and wraps the particles, forces the fluid with
    /// the swimmers' dipoles at the pre-step positions and orientations, and steps the
    /// lattice every `fluid.substeps` particle steps. Evaluates first if needed.
    pub fn advance(&mut self) -> Result<()> {
        self.advance_with(None)
    }

    /// [`Simulation::advance`], evaluating with `model` first if the state is not yet
    /// evaluated.
    pub fn advance_with<'m>(&mut self, model: Option<&mut (dyn PairForceModel + 'm)>) -> Result<()> {
        if !self.evaluated || self.eval.step != self.state.step {
            self.evaluate_with(model)?;
        }
        let t0 = Instant::now();
        if let Some(fluid) = &mut self.fluid {
            fluid.add_dipoles(&self.state.x, &self.state.y, &self.state.theta)?;
            fluid.end_particle_step(self.state.step + 1)?;
        }
        let t1 = Instant::now();
        self.timings.fluid += t1 - t0;
        let space = self.space;
        let s = &mut self.state;
        let e = &self.eval;
        let update = |(((x, y), th), i): (((&mut f64, &mut f64), &mut f64), usize)| {
            let [nx, ny] = space.shift([*x, *y], [e.dr[0][i], e.dr[1][i]]);
            *x = nx;
            *y = ny;
            *th = wrap_angle(*th + e.dtheta[i]);
        };
        let n = s.len();
        if n >= 2 * CHUNK {
            s.x.par_iter_mut().zip(s.y.par_iter_mut()).zip(s.theta.par_iter_mut()).zip(0..n).for_each(update);
        } else {
            s.x.iter_mut().zip(s.y.iter_mut()).zip(s.theta.iter_mut()).zip(0..n).for_each(update);
        }
        s.step += 1;
        self.evaluated = false;
        self.timings.integrate += t1.elapsed();
        Ok(())
    }

    /// Bytes of memory per particle held by the state and the evaluation buffers
    /// (excluding the pair list, see [`Simulation::pair_bytes`]).
    pub fn bytes_per_particle() -> usize {
        3 * 8 + Evaluation::BYTES_PER_PARTICLE
    }

    /// Bytes allocated by the pair list and the pair forces.
    pub fn pair_bytes(&self) -> usize {
        self.eval.pair_f.capacity() * 16 + self.search.allocated_bytes()
    }
}

/// Mutable per-particle slices of one chunk.
struct PerParticleMut<'a> {
    normals: &'a mut [[f64; 4]],
    ex: &'a [f64],
    ey: &'a [f64],
    fix: &'a [f64],
    fiy: &'a [f64],
    sxx: &'a [f64],
    sxy: &'a [f64],
    ux: &'a [f64],
    uy: &'a [f64],
    omega: &'a [f64],
    fpx: &'a mut [f64],
    fpy: &'a mut [f64],
    fhx: &'a mut [f64],
    fhy: &'a mut [f64],
    fx: &'a mut [f64],
    fy: &'a mut [f64],
    drx: &'a mut [f64],
    dry: &'a mut [f64],
    dth: &'a mut [f64],
}

/// Runs `kernel(start, slices)` over chunks of CHUNK particles, in parallel or not; each
/// particle's values depend only on its own inputs, so the split does not matter.
fn for_each_chunk(e: &mut Evaluation, parallel: bool, kernel: impl Fn(usize, PerParticleMut<'_>) + Sync) {
    let Evaluation { e: orientation, f_int, f_prop, f_hyd, f, u, sigma, omega, dr, dtheta, normals, .. } = e;
    let [fpx, fpy] = f_prop;
    let [fhx, fhy] = f_hyd;
    let [fx, fy] = f;
    let [drx, dry] = dr;
    let chunks = normals
        .chunks_mut(CHUNK)
        .zip(fpx.chunks_mut(CHUNK))
        .zip(fpy.chunks_mut(CHUNK))
        .zip(fhx.chunks_mut(CHUNK))
        .zip(fhy.chunks_mut(CHUNK))
        .zip(fx.chunks_mut(CHUNK))
        .zip(fy.chunks_mut(CHUNK))
        .zip(drx.chunks_mut(CHUNK))
        .zip(dry.chunks_mut(CHUNK))
        .zip(dtheta.chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (((((((((normals, fpx), fpy), fhx), fhy), fx), fy), drx), dry), dth))| {
            let r = c * CHUNK..(c * CHUNK + normals.len());
            (
                r.start,
                PerParticleMut {
                    normals,
                    ex: &orientation[0][r.clone()],
                    ey: &orientation[1][r.clone()],
                    fix: &f_int[0][r.clone()],
                    fiy: &f_int[1][r.clone()],
                    sxx: &sigma[0][r.clone()],
                    sxy: &sigma[1][r.clone()],
                    ux: &u[0][r.clone()],
                    uy: &u[1][r.clone()],
                    omega: &omega[r],
                    fpx,
                    fpy,
                    fhx,
                    fhy,
                    fx,
                    fy,
                    drx,
                    dry,
                    dth,
                },
            )
        });
    if parallel {
        chunks.collect::<Vec<_>>().into_par_iter().for_each(|(start, out)| kernel(start, out));
    } else {
        chunks.for_each(|(start, out)| kernel(start, out));
    }
}

/// Σ_j f_ij per particle by a sequential scatter in pair order (a fixed-order reduction).
fn scatter(pairs: &PairList, pair_f: &[[f64; 2]], f_int: &mut [Vec<f64>; 2]) {
    let [fx, fy] = f_int;
    fx.fill(0.0);
    fy.fill(0.0);
    for (pair, f) in pairs.iter().zip(pair_f) {
        let (i, j) = (pair.i as usize, pair.j as usize);
        fx[i] += f[0];
        fy[i] += f[1];
        fx[j] -= f[0];
        fy[j] -= f[1];
    }
}

/// Folds a model's per-particle force g into the terms, the total and the displacement
/// (the table in [`crate::model`]); the step's normals are already in `e.normals`.
fn apply_particle_force(e: &mut Evaluation, g: &[Vec<f64>; 2], kind: ParticleForce, p: &DynamicsParams, sqrt_t: f64) {
    for i in 0..e.f[0].len() {
        let gi = [g[0][i], g[1][i]];
        for a in 0..2 {
            match kind {
                ParticleForce::Analytic => return,
                ParticleForce::AddToAnalytic => e.f_prop[a][i] += gi[a],
                ParticleForce::ReplaceAnalytic => {
                    e.f_prop[a][i] = gi[a];
                    e.f_hyd[a][i] = 0.0;
                }
            }
            e.f[a][i] = e.f_int[a][i] + e.f_prop[a][i] + e.f_hyd[a][i];
            e.dr[a][i] = p.dt * (e.f[a][i] / p.friction + e.u[a][i]) + sqrt_t * e.normals[i][a];
        }
    }
}

/// f_ij for every pair of `pairs`, in order, into `out`.
fn compute_pair_forces(e: &[Vec<f64>; 2], pairs: &PairList, p: &PairParams, out: &mut Vec<[f64; 2]>, parallel: bool) {
    out.clear();
    out.resize(pairs.len(), [0.0; 2]);
    let [ex, ey] = e;
    let one = |pair: &Pair| {
        let (i, j) = (pair.i as usize, pair.j as usize);
        pair_force([pair.dx, pair.dy], [ex[i], ey[i]], [ex[j], ey[j]], p)
    };
    let mut rest: &mut [[f64; 2]] = out;
    let mut work = Vec::new();
    for seg in pairs.segments() {
        let (head, tail) = rest.split_at_mut(seg.len());
        work.push((seg, head));
        rest = tail;
    }
    if parallel {
        work.into_par_iter().for_each(|(seg, dst)| {
            dst.par_chunks_mut(4096).zip(seg.par_chunks(4096)).for_each(|(d, s)| {
                for (d, s) in d.iter_mut().zip(s) {
                    *d = one(s);
                }
            })
        });
    } else {
        for (seg, dst) in work {
            for (d, s) in dst.iter_mut().zip(seg) {
                *d = one(s);
            }
        }
    }
}

/// The particle with the largest |F| · scale, and that value (NaN if any force is NaN).
fn max_force_displacement(f: &[Vec<f64>; 2], scale: f64) -> (usize, f64) {
    let mut worst = (0, 0.0f64);
    for i in 0..f[0].len() {
        let d = (f[0][i] * f[0][i] + f[1][i] * f[1][i]).sqrt() * scale;
        if !d.is_finite() {
            return (i, d);
        }
        if d > worst.1 {
            worst = (i, d);
        }
    }
    worst
}

/// A time step for a rerun: the scene's dt scaled by half the ratio of the limit to the
/// observed displacement, clamped to [dt/10, dt/2] (the core force grows steeply, so the
/// overshoot says little beyond "much too large"), and never above the core's static
/// suggestion. Rounded down to one significant digit so it reads as a choice.
fn suggest_dt(p: &DynamicsParams, disp: f64) -> f64 {
    let ratio = if disp.is_finite() && disp > 0.0 { 0.5 * p.max_displacement / disp } else { 0.1 };
    let mut dt = p.dt * ratio.clamp(0.1, 0.5);
    if let Some(b) = p.steric_bound() {
        dt = dt.min(b.suggested_dt);
    }
    let mag = 10f64.powf(dt.log10().floor());
    (dt / mag).floor() * mag
}
