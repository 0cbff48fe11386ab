//! Recording: the `particles`, `pairs` and `fields` tables at the scene's recorded steps.
//!
//! Row at step n = the state after n steps, the force terms evaluated there (exactly the
//! forces that move it to step n + 1), the velocity of that step, v = Δr/dt (noise
//! included, unwrapped), and its noise-free part, the drift v_drift = F/γ_t + u (the
//! exact F of the step, before any observation noise on the f_x/f_y labels), so that
//! v = v_drift + √(2 D_t/dt) ξ holds row by row. Pairs are all
//! neighbour pairs i < j within the cutoff (the graph's edges), sorted by (i, j), with
//! f_ij = the force on i (on j it is −f_ij); a pair outside the WCA core has f_ij = 0
//! only when A = 0. `fields` is the whole lattice in scene units, rows in (iy, ix) order.
//!
//! Observation noise (`noise.observation_noise` = s > 0) models measured labels: an
//! independent N(0, s²) is added to each component of the total force (f_x, f_y) and of
//! each recorded pair force (fx, fy). The separate terms f_int, f_prop, f_hyd stay exact,
//! so `f − (f_int + f_prop + f_hyd)` is the noise that was added. The noise is
//! counter-based (seed, step, row), like the dynamics noise.

use shared::Scene;
use shared::tables::{FieldsTable, PairsTable, ParticlesTable};

use crate::dynamics::Simulation;
use crate::noise::NoiseSource;

/// The three output tables of `simulate`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tables {
    /// One row per particle per recorded step.
    pub particles: ParticlesTable,
    /// One row per neighbour pair per recorded step.
    pub pairs: PairsTable,
    /// One row per lattice node per recorded step (empty without a fluid or with
    /// `record.fields = false`).
    pub fields: FieldsTable,
}

/// Appends rows at recorded steps.
#[derive(Debug, Clone)]
pub struct Recorder {
    /// The tables so far.
    pub tables: Tables,
    observation: f64,
    particle_noise: NoiseSource,
    pair_noise: NoiseSource,
    fields: bool,
    scratch: Vec<(u32, u32, [f64; 2])>,
    normals: Vec<[f64; 4]>,
}

impl Recorder {
    /// An empty recorder for `scene`.
    pub fn new(scene: &Scene) -> Self {
        Self {
            tables: Tables::default(),
            observation: scene.noise.observation_noise,
            particle_noise: NoiseSource::new(scene.seed, "observation particles"),
            pair_noise: NoiseSource::new(scene.seed, "observation pairs"),
            fields: scene.record.fields && scene.fluid.is_some(),
            scratch: Vec::new(),
            normals: Vec::new(),
        }
    }

    /// A recorder that continues from `tables` (a checkpoint's).
    pub fn with_tables(scene: &Scene, tables: Tables) -> Self {
        Self { tables, ..Self::new(scene) }
    }

    /// Appends the rows of the simulation's current, evaluated state.
    pub fn record(&mut self, sim: &Simulation) {
        let e = &sim.eval;
        let s = &sim.state;
        let step = e.step;
        let n = s.len();
        let inv_dt = 1.0 / sim.params.dt;
        let friction = sim.params.friction;
        let obs = self.observation;
        if obs > 0.0 {
            self.normals.resize(n, [0.0; 4]);
            self.particle_noise.normals(step, 0, &mut self.normals);
        }
        let t = &mut self.tables.particles;
        for i in 0..n {
            t.step.push(step);
            t.id.push(i as u32);
            t.x.push(s.x[i]);
            t.y.push(s.y[i]);
            t.theta.push(s.theta[i]);
            t.vx.push(e.dr[0][i] * inv_dt);
            t.vy.push(e.dr[1][i] * inv_dt);
            // The same expression as the drift term of the step (dynamics.rs), bit for bit.
            t.drift_x.push(e.f[0][i] / friction + e.u[0][i]);
            t.drift_y.push(e.f[1][i] / friction + e.u[1][i]);
            t.ux.push(e.u[0][i]);
            t.uy.push(e.u[1][i]);
            t.sxx.push(e.sigma[0][i]);
            t.sxy.push(e.sigma[1][i]);
            t.f_int_x.push(e.f_int[0][i]);
            t.f_int_y.push(e.f_int[1][i]);
            t.f_prop_x.push(e.f_prop[0][i]);
            t.f_prop_y.push(e.f_prop[1][i]);
            t.f_hyd_x.push(e.f_hyd[0][i]);
            t.f_hyd_y.push(e.f_hyd[1][i]);
            let (nx, ny) = if obs > 0.0 { (obs * self.normals[i][0], obs * self.normals[i][1]) } else { (0.0, 0.0) };
            t.f_x.push(e.f[0][i] + nx);
            t.f_y.push(e.f[1][i] + ny);
        }

        self.scratch.clear();
        self.scratch.extend(sim.pairs().iter().zip(&e.pair_f).map(|(p, f)| (p.i, p.j, *f)));
        self.scratch.sort_unstable_by_key(|&(i, j, _)| (i, j));
        if obs > 0.0 {
            self.normals.resize(self.scratch.len(), [0.0; 4]);
            self.pair_noise.normals(step, 0, &mut self.normals[..self.scratch.len()]);
        }
        let t = &mut self.tables.pairs;
        for (k, &(i, j, f)) in self.scratch.iter().enumerate() {
            let (nx, ny) = if obs > 0.0 { (obs * self.normals[k][0], obs * self.normals[k][1]) } else { (0.0, 0.0) };
            t.step.push(step);
            t.i.push(i);
            t.j.push(j);
            t.fx.push(f[0] + nx);
            t.fy.push(f[1] + ny);
        }

        if self.fields
            && let Some(fluid) = &sim.fluid
        {
            fluid.append_fields(step, &mut self.tables.fields);
        }
    }
}
