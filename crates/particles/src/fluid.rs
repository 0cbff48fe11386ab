//! The swimmers' coupling to the lattice-Boltzmann fluid (lbm crate, [`lbm::Fluid`]).
//!
//! * Forcing: each swimmer is a force dipole of strength p along its orientation:
//!   +p e_i at the node nearest r_i + ℓ e_i and −p e_i at the node nearest r_i − ℓ e_i
//!   (pusher for p > 0). The net force is zero, so the total fluid momentum is conserved.
//! * Sub-stepping: the lattice advances once every `fluid.substeps` particle steps (its
//!   time step is `substeps · dt`, which keeps τ = 3ν dt_lb/dx² + ½ away from ½ while the
//!   particle step stays small enough for the steric core). Each particle step adds its
//!   dipoles with weight 1/substeps, so the lattice feels the time-averaged forcing.
//! * Sampling: u, σ and ω at the node nearest r_i, from the fields computed once right
//!   after each lattice step (the velocity carries the Guo half-force of the force that
//!   step applied); between lattice steps the samples are constant.

use graph::Periodic;
use lbm::fluid::{FluidSnapshot, append_fields};
use lbm::lattice::Fields;
use rayon::prelude::*;
use shared::scene::{FluidConfig, Precision};
use shared::tables::FieldsTable;

use crate::checkpoint::{Reader, put_f64s, put_u64};
use crate::error::{Error, Result};

/// Lattice Mach number |u_lb|·√3 above which a run warns (model.md §3): the compressibility
/// error of the D2Q9 equilibrium grows as Ma², so results beyond it are less accurate, though
/// the run goes on (the stability guard stops it only at `fluid.max_mach`).
pub const MACH_WARNING: f64 = 0.1;

/// The first time the sampled flow exceeded [`MACH_WARNING`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MachWarning {
    /// Lattice steps completed when it was seen.
    pub lattice_step: u64,
    /// The lattice Mach number then.
    pub mach: f64,
}

impl std::fmt::Display for MachWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "lattice Mach {:.3} exceeds {MACH_WARNING} after {} lattice steps: compressibility errors grow as Ma^2 \
             (lower fluid.dipole_strength, or shorten the lattice step: fewer fluid.substeps or a smaller time.dt)",
            self.mach, self.lattice_step
        )
    }
}

/// The fluid, its coupling constants and the fields the particles sample.
#[derive(Debug, Clone)]
pub struct FluidCoupling {
    fluid: lbm::Fluid,
    fields: Fields,
    /// Traction coupling κ (length).
    pub traction: f64,
    /// Rotate particles by half the local vorticity.
    pub vorticity_rotation: bool,
    dipole_strength: f64,
    dipole_length: f64,
    substeps: u64,
    space: Periodic,
    mach_warning: Option<MachWarning>,
    max_mach: f64,
}

impl FluidCoupling {
    /// A fluid at rest for `[fluid]` `cfg` in a box of side `side` at particle step `dt`.
    pub fn new(cfg: &FluidConfig, side: f64, dt: f64) -> Result<Self> {
        // With `target_error`, the coarsest lattice that meets it (lbm::resolution).
        let (resolved, _) = lbm::resolution::resolve(cfg, side, dt)?;
        let cfg = &resolved;
        let fluid = lbm::Fluid::new(cfg, side, dt)?;
        let fields = fluid.fields();
        Ok(Self {
            fluid,
            fields,
            traction: cfg.traction,
            vorticity_rotation: cfg.vorticity_rotation,
            dipole_strength: cfg.dipole_strength,
            dipole_length: cfg.dipole_length,
            substeps: cfg.substeps as u64,
            space: Periodic::new(side)?,
            mach_warning: None,
            max_mach: 0.0,
        })
    }

    /// The lattice.
    pub fn fluid(&self) -> &lbm::Fluid {
        &self.fluid
    }

    /// The fields the particles currently sample (scene units).
    pub fn fields(&self) -> &Fields {
        &self.fields
    }

    /// The first lattice step whose flow exceeded [`MACH_WARNING`] (in this process: a
    /// resumed run starts without it).
    pub fn mach_warning(&self) -> Option<MachWarning> {
        self.mach_warning
    }

    /// The largest lattice Mach number of the sampled flow so far (this process).
    pub fn max_mach(&self) -> f64 {
        self.max_mach
    }

    /// Nodes per side.
    pub fn nodes(&self) -> usize {
        self.fluid.nodes()
    }

    /// Completed lattice steps.
    pub fn lattice_steps(&self) -> u64 {
        self.fluid.step_count()
    }

    /// Total fluid momentum (mass · length / time).
    pub fn momentum(&self) -> [f64; 2] {
        self.fluid.momentum()
    }

    /// u, (σxx, σxy) and ω at the node nearest each particle.
    pub fn sample(&self, x: &[f64], y: &[f64], u: &mut [Vec<f64>; 2], sigma: &mut [Vec<f64>; 2], omega: &mut [f64]) {
        let n = self.fields.n;
        let f = &self.fields;
        let fluid = &self.fluid;
        let [ux, uy] = u;
        let [sxx, sxy] = sigma;
        let one = |i: usize, out: (&mut f64, &mut f64, &mut f64, &mut f64, &mut f64)| {
            // Positions are finite and in the box (the integrator wraps them).
            let (ix, iy) = fluid.nearest_node(x[i], y[i]).unwrap_or((0, 0));
            let k = iy * n + ix;
            *out.0 = f.ux[k];
            *out.1 = f.uy[k];
            *out.2 = f.sxx[k];
            *out.3 = f.sxy[k];
            *out.4 = f.vorticity[k];
        };
        let iter = ux.iter_mut().zip(uy.iter_mut()).zip(sxx.iter_mut()).zip(sxy.iter_mut()).zip(omega.iter_mut());
        if x.len() >= 8192 {
            ux.par_iter_mut()
                .zip(uy.par_iter_mut())
                .zip(sxx.par_iter_mut())
                .zip(sxy.par_iter_mut())
                .zip(omega.par_iter_mut())
                .enumerate()
                .for_each(|(i, ((((a, b), c), d), e))| one(i, (a, b, c, d, e)));
        } else {
            iter.enumerate().for_each(|(i, ((((a, b), c), d), e))| one(i, (a, b, c, d, e)));
        }
    }

    /// Adds every swimmer's dipole, weighted by 1/substeps, to the pending lattice force.
    pub fn add_dipoles(&mut self, x: &[f64], y: &[f64], theta: &[f64]) -> Result<()> {
        if self.dipole_strength == 0.0 {
            return Ok(());
        }
        let w = self.dipole_strength / self.substeps as f64;
        let l = self.dipole_length;
        for i in 0..x.len() {
            let (s, c) = theta[i].sin_cos();
            let front = self.space.wrap([x[i] + l * c, y[i] + l * s]);
            let back = self.space.wrap([x[i] - l * c, y[i] - l * s]);
            self.fluid.add_force(front[0], front[1], w * c, w * s)?;
            self.fluid.add_force(back[0], back[1], -w * c, -w * s)?;
        }
        Ok(())
    }

    /// Called after particle step `done` completes: steps the lattice when `done` is a
    /// multiple of `substeps`, then refreshes the sampled fields.
    pub fn end_particle_step(&mut self, done: u64) -> Result<()> {
        if done.is_multiple_of(self.substeps) {
            self.fluid.step()?;
            self.fields = self.fluid.fields();
            let f = &self.fields;
            let u2 = f.ux.iter().zip(&f.uy).map(|(a, b)| a * a + b * b).fold(0.0, f64::max);
            let mach = self.fluid.units().velocity_to_lattice(u2.sqrt()) * 3f64.sqrt();
            self.max_mach = self.max_mach.max(mach);
            if mach > MACH_WARNING && self.mach_warning.is_none() {
                let w = MachWarning { lattice_step: self.fluid.step_count(), mach };
                tracing::warn!("{w}");
                self.mach_warning = Some(w);
            }
        }
        Ok(())
    }

    /// Appends the sampled fields as `fields` rows for `step`.
    pub fn append_fields(&self, step: u64, table: &mut FieldsTable) {
        append_fields(table, &self.fields, step);
    }

    /// A bit-exact copy of the lattice (pending forces included).
    pub fn snapshot(&self) -> FluidSnapshot {
        self.fluid.snapshot()
    }

    /// Restores a snapshot and recomputes the sampled fields from it. The fields depend on
    /// the populations and the force applied in the last lattice step (Guo half-force),
    /// not on the forces pending since, so they equal the ones sampled before the
    /// checkpoint.
    pub fn restore(&mut self, snap: &FluidSnapshot) -> Result<()> {
        self.fluid.restore(snap)?;
        self.fields = self.fluid.fields();
        Ok(())
    }

    /// Bytes per lattice node: one population buffer of nine values (the fluid runs the
    /// lattice's default in-place kernel, `lbm::Streaming::InPlace`), four force planes
    /// (pending and last applied), and the seven sampled fields (f64).
    pub fn bytes_per_node(&self) -> usize {
        let p = match self.fluid.config().precision {
            Precision::F32 => 4,
            Precision::F64 => 8,
        };
        9 * p + 4 * p + 7 * 8
    }
}

/// Writes a fluid snapshot into a checkpoint (tag 1 = f32, 2 = f64 populations).
pub(crate) fn encode_snapshot(w: &mut Vec<u8>, snap: &FluidSnapshot) {
    put_u64(w, if snap.precision == Precision::F32 { 1 } else { 2 });
    put_u64(w, snap.nodes as u64);
    put_u64(w, snap.step);
    put_f64s(w, &snap.populations);
    put_f64s(w, &snap.force_x);
    put_f64s(w, &snap.force_y);
    put_f64s(w, &snap.applied_x);
    put_f64s(w, &snap.applied_y);
    put_f64s(w, &snap.body_force);
}

/// Reads what [`encode_snapshot`] wrote (or the tag 0: no fluid).
pub(crate) fn decode_snapshot(r: &mut Reader<'_>) -> Result<Option<FluidSnapshot>> {
    let precision = match r.u64()? {
        0 => return Ok(None),
        1 => Precision::F32,
        2 => Precision::F64,
        t => return Err(Error::checkpoint(r.path, format!("bad fluid tag {t}"))),
    };
    let nodes = r.u64()? as usize;
    let step = r.u64()?;
    let populations = r.f64s()?;
    let force_x = r.f64s()?;
    let force_y = r.f64s()?;
    let applied_x = r.f64s()?;
    let applied_y = r.f64s()?;
    let body = r.f64s()?;
    let body_force: [f64; 2] = body.try_into().map_err(|_| Error::checkpoint(r.path, "bad body force"))?;
    Ok(Some(FluidSnapshot { precision, nodes, step, populations, force_x, force_y, applied_x, applied_y, body_force }))
}
