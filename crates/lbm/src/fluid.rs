//! [`Fluid`]: the lattice seen from the particle stage, in scene units.
//!
//! All unit conversion goes through [`shared::scene::LatticeUnits`] (one place for the
//! whole workspace): positions x/dx, point forces F·dt²/(ρ0 dx³), velocities u_lb·dx/dt,
//! stress σ_lb·ρ0 dx²/dt², vorticity ω_lb/dt, momentum Σρu·ρ0 dx³/dt.

use serde::{Deserialize, Serialize};
use shared::scene::{Collision, Flow, FluidConfig, LatticeUnits, Precision};
use shared::tables::FieldsTable;

use crate::collision::Operator;
use crate::error::{Error, Result};
use crate::flows;
use crate::lattice::{Fields, Lattice, LatticeConfig, Sample, Snapshot};
use crate::real::Real;

#[derive(Debug, Clone)]
enum Inner {
    F32(Lattice<f32>),
    F64(Lattice<f64>),
}

/// Dispatches a method call to the lattice of either precision.
macro_rules! both {
    ($inner:expr, $lat:ident => $body:expr) => {
        match $inner {
            Inner::F32($lat) => $body,
            Inner::F64($lat) => $body,
        }
    };
}

/// A serialisable checkpoint of a [`Fluid`]: restoring it and stepping reproduces the
/// original run bit for bit (f32 populations round-trip exactly through f64). For files,
/// [`FluidSnapshot::to_bytes`] is lossless; through serde, use a lossless format
/// (serde_json parses f64 exactly only with its `float_roundtrip` feature).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FluidSnapshot {
    /// Precision of the populations.
    pub precision: Precision,
    /// Nodes per side.
    pub nodes: usize,
    /// Completed lattice steps.
    pub step: u64,
    /// Shifted populations f − w in the lattice layout (index (iy·9 + i)·N + ix).
    pub populations: Vec<f64>,
    /// Pending point-force density x (lattice units), index iy·N + ix.
    pub force_x: Vec<f64>,
    /// Pending point-force density y.
    pub force_y: Vec<f64>,
    /// Point-force density x applied in the last step (part of the current velocity).
    pub applied_x: Vec<f64>,
    /// Point-force density y applied in the last step.
    pub applied_y: Vec<f64>,
    /// Uniform body force (lattice units).
    pub body_force: [f64; 2],
}

const MAGIC: &[u8; 8] = b"LBMSNAP1";

impl FluidSnapshot {
    /// Lossless little-endian encoding: magic `LBMSNAP1`, precision (u8: 0 = f32,
    /// 1 = f64), nodes, step (u64), body force (2 f64), then the five arrays, each as a
    /// u64 length and its f64 values.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(64 + 8 * (self.populations.len() + 4 * self.force_x.len()));
        out.extend_from_slice(MAGIC);
        out.push(matches!(self.precision, Precision::F64) as u8);
        out.extend_from_slice(&(self.nodes as u64).to_le_bytes());
        out.extend_from_slice(&self.step.to_le_bytes());
        for v in self.body_force {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for a in [&self.populations, &self.force_x, &self.force_y, &self.applied_x, &self.applied_y] {
            out.extend_from_slice(&(a.len() as u64).to_le_bytes());
            for v in a.iter() {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        out
    }

    /// Decodes [`FluidSnapshot::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let bad = |what: &str| Error::invalid("snapshot", format!("{} bytes", bytes.len()), what.to_string());
        let mut pos = 0usize;
        let mut take = |k: usize| -> Result<&[u8]> {
            let s = bytes.get(pos..pos + k).ok_or_else(|| bad("truncated"))?;
            pos += k;
            Ok(s)
        };
        if take(8)? != MAGIC {
            return Err(bad("not an lbm snapshot (magic LBMSNAP1)"));
        }
        let precision = match take(1)?[0] {
            0 => Precision::F32,
            1 => Precision::F64,
            _ => return Err(bad("unknown precision byte")),
        };
        let word = |s: &[u8]| u64::from_le_bytes(s.try_into().unwrap_or([0; 8]));
        let nodes = word(take(8)?) as usize;
        let step = word(take(8)?);
        let body_force = [f64::from_bits(word(take(8)?)), f64::from_bits(word(take(8)?))];
        let mut arrays: Vec<Vec<f64>> = Vec::with_capacity(5);
        for _ in 0..5 {
            let len = word(take(8)?) as usize;
            if len > bytes.len() / 8 {
                return Err(bad("array length beyond the data"));
            }
            let raw = take(8 * len)?;
            arrays.push(raw.chunks_exact(8).map(|c| f64::from_bits(word(c))).collect());
        }
        if pos != bytes.len() {
            return Err(bad("trailing bytes"));
        }
        let mut it = arrays.into_iter();
        let mut next = || it.next().unwrap_or_default();
        Ok(Self {
            precision,
            nodes,
            step,
            body_force,
            populations: next(),
            force_x: next(),
            force_y: next(),
            applied_x: next(),
            applied_y: next(),
        })
    }
}

fn widen<T: Real>(s: Snapshot<T>, precision: Precision) -> FluidSnapshot {
    FluidSnapshot {
        precision,
        nodes: s.n,
        step: s.step,
        populations: s.populations.iter().map(|v| v.to_f64()).collect(),
        force_x: s.force_x.iter().map(|v| v.to_f64()).collect(),
        force_y: s.force_y.iter().map(|v| v.to_f64()).collect(),
        applied_x: s.applied_x.iter().map(|v| v.to_f64()).collect(),
        applied_y: s.applied_y.iter().map(|v| v.to_f64()).collect(),
        body_force: s.body_force,
    }
}

fn narrow<T: Real>(s: &FluidSnapshot) -> Snapshot<T> {
    Snapshot {
        n: s.nodes,
        step: s.step,
        populations: s.populations.iter().map(|v| T::from_f64(*v)).collect(),
        force_x: s.force_x.iter().map(|v| T::from_f64(*v)).collect(),
        force_y: s.force_y.iter().map(|v| T::from_f64(*v)).collect(),
        applied_x: s.applied_x.iter().map(|v| T::from_f64(*v)).collect(),
        applied_y: s.applied_y.iter().map(|v| T::from_f64(*v)).collect(),
        body_force: s.body_force,
    }
}

/// The `[fluid]` of a scene as a running lattice, in scene units. `Clone` is a bit-exact
/// checkpoint of everything (see also [`Fluid::snapshot`]).
///
/// ```
/// use shared::scene::FluidConfig;
/// let cfg = FluidConfig { nodes: 16, ..FluidConfig::default() };
/// let mut fluid = lbm::Fluid::new(&cfg, 4.0, 1e-3).unwrap();
/// // A force dipole: zero net force, so the total momentum stays zero.
/// fluid.add_force(2.0, 2.25, 0.5, 0.0).unwrap();
/// fluid.add_force(2.0, 1.75, -0.5, 0.0).unwrap();
/// let checkpoint = fluid.clone();
/// fluid.step().unwrap();
/// let s = fluid.sample(2.0, 2.0).unwrap();
/// assert!(s.sxy.is_finite() && s.ux.is_finite());
/// assert!(fluid.momentum()[0].abs() < 1e-12);
/// let mut resumed = checkpoint;
/// resumed.step().unwrap();
/// assert_eq!(resumed.sample(2.0, 2.0).unwrap(), s);
/// let table = fluid.fields_table(1);
/// assert_eq!(table.rho.len(), 16 * 16);
/// ```
#[derive(Debug, Clone)]
pub struct Fluid {
    config: FluidConfig,
    units: LatticeUnits,
    side: f64,
    inner: Inner,
    /// A persistent force density per row (x component, lattice units), re-applied
    /// before every step (Kolmogorov flow).
    row_forces: Option<Vec<f64>>,
}

impl Fluid {
    /// A fluid at rest (ρ = ρ0, u = 0) for a periodic box of side `side` and particle time
    /// step `dt` (the lattice step is `config.substeps · dt`). Errors if τ ≤ ½ or a key is
    /// out of range.
    pub fn new(config: &FluidConfig, side: f64, dt: f64) -> Result<Self> {
        config.validate()?;
        if !(side.is_finite() && side > 0.0) {
            return Err(Error::invalid("box.side", side, "must be finite and > 0"));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid("time.dt", dt, "must be finite and > 0"));
        }
        let units = config.units(side, dt);
        if units.tau.is_nan() || units.tau <= 0.5 {
            return Err(Error::invalid(
                "fluid.viscosity",
                config.viscosity,
                format!("gives lattice relaxation time tau = {:.6}, which must be > 1/2", units.tau),
            ));
        }
        let operator = match config.collision {
            Collision::Bgk => Operator::Bgk,
            Collision::Trt => Operator::Trt { magic: config.magic },
            Collision::Mrt => Operator::Mrt,
        };
        let lc = LatticeConfig { operator, max_mach: config.max_mach, ..LatticeConfig::new(config.nodes, units.tau) };
        let inner = match config.precision {
            Precision::F32 => Inner::F32(Lattice::new(lc)?),
            Precision::F64 => Inner::F64(Lattice::new(lc)?),
        };
        Ok(Self { config: config.clone(), units, side, inner, row_forces: None })
    }

    /// A fluid started from `config.flow` (for fluid-only runs): Taylor–Green and the
    /// shear wave set the initial velocity, Kolmogorov sets the body force.
    pub fn with_flow(config: &FluidConfig, side: f64, dt: f64) -> Result<Self> {
        let mut fluid = Self::new(config, side, dt)?;
        let n = config.nodes;
        let m = config.flow_modes;
        let u0 = fluid.units.velocity_to_lattice(config.flow_velocity);
        let nu = fluid.units.nu_lb;
        match config.flow {
            Flow::Rest => {}
            Flow::TaylorGreen => fluid.set_equilibrium(|ix, iy| flows::taylor_green(n, m, u0, ix, iy)),
            Flow::ShearWave => fluid.set_equilibrium(|ix, iy| flows::shear_wave(n, m, u0, ix, iy)),
            Flow::Kolmogorov => {
                // The body force varies along y: apply it as a persistent per-row field.
                let fx: Vec<f64> = (0..n).map(|iy| flows::kolmogorov_force(n, m, u0, nu, iy)).collect();
                fluid.row_forces = Some(fx);
                fluid.apply_row_forces();
            }
        }
        Ok(fluid)
    }

    fn apply_row_forces(&mut self) {
        if let Some(fx) = &self.row_forces {
            let n = self.config.nodes;
            both!(&mut self.inner, lat => {
                for (iy, f) in fx.iter().enumerate() {
                    for ix in 0..n {
                        lat.add_node_force(ix, iy, *f, 0.0);
                    }
                }
            })
        }
    }

    /// Sets every node to the equilibrium at `init(ix, iy) = (ρ, u_x, u_y)` in *lattice*
    /// units (ρ0 = 1) and the lattice step to 0.
    pub fn set_equilibrium(&mut self, init: impl Fn(usize, usize) -> (f64, f64, f64) + Sync) {
        both!(&mut self.inner, lat => lat.set_equilibrium(init))
    }

    /// The scene's fluid config.
    pub fn config(&self) -> &FluidConfig {
        &self.config
    }

    /// The unit conversion in use.
    pub fn units(&self) -> &LatticeUnits {
        &self.units
    }

    /// Box side (length).
    pub fn side(&self) -> f64 {
        self.side
    }

    /// Nodes per side.
    pub fn nodes(&self) -> usize {
        self.config.nodes
    }

    /// Completed lattice steps.
    pub fn step_count(&self) -> u64 {
        both!(&self.inner, lat => lat.step())
    }

    /// The node nearest to (x, y) (scene units, any finite value; periodic): node ix sits
    /// at x = ix·dx.
    pub fn nearest_node(&self, x: f64, y: f64) -> Result<(usize, usize)> {
        if !(x.is_finite() && y.is_finite()) {
            return Err(Error::NonFinitePoint { x, y });
        }
        let n = self.config.nodes;
        // rem_euclid of a tiny negative value can round up to n itself: wrap again.
        let ix = (self.units.position_to_lattice(x).round().rem_euclid(n as f64) as usize) % n;
        let iy = (self.units.position_to_lattice(y).round().rem_euclid(n as f64) as usize) % n;
        Ok((ix, iy))
    }

    /// Adds the point force (fx, fy) (force units) at the node nearest (x, y). Forces
    /// accumulate until the next [`Fluid::step`], which applies them once (as a force
    /// acting for one lattice step) and clears them.
    pub fn add_force(&mut self, x: f64, y: f64, fx: f64, fy: f64) -> Result<()> {
        if !(fx.is_finite() && fy.is_finite()) {
            return Err(Error::invalid("force", format!("({fx}, {fy})"), "must be finite"));
        }
        let (ix, iy) = self.nearest_node(x, y)?;
        let (lx, ly) = (self.units.point_force_to_lattice(fx), self.units.point_force_to_lattice(fy));
        both!(&mut self.inner, lat => lat.add_node_force(ix, iy, lx, ly));
        Ok(())
    }

    /// Discards the pending point forces.
    pub fn clear_forces(&mut self) {
        both!(&mut self.inner, lat => lat.clear_forces());
        self.apply_row_forces();
    }

    /// Sets a uniform body force density (force / length²) acting every step.
    pub fn set_body_force(&mut self, fx: f64, fy: f64) {
        let (lx, ly) = (self.units.force_density_to_lattice(fx), self.units.force_density_to_lattice(fy));
        both!(&mut self.inner, lat => lat.set_body_force(lx, ly));
    }

    /// One lattice step (collide and stream) with the pending forces, then clears them.
    /// On [`Error::Unstable`] the fluid keeps its last good state (one step back).
    pub fn step(&mut self) -> Result<()> {
        let r = both!(&mut self.inner, lat => lat.step_once());
        self.apply_row_forces();
        r
    }

    fn sample_to_scene(&self, s: Sample) -> Sample {
        let u = &self.units;
        Sample {
            rho: u.density_from_lattice(s.rho),
            ux: u.velocity_from_lattice(s.ux),
            uy: u.velocity_from_lattice(s.uy),
            sxx: u.stress_from_lattice(s.sxx),
            sxy: u.stress_from_lattice(s.sxy),
            syy: u.stress_from_lattice(s.syy),
            vorticity: u.rate_from_lattice(s.vorticity),
        }
    }

    /// ρ, u, σ = ρν(∇u + ∇uᵀ) (centred differences) and ω at the node nearest (x, y),
    /// scene units, of the current state. The velocity includes half the force applied in
    /// the last step (Guo); forces added since then act from the next step on.
    pub fn sample(&self, x: f64, y: f64) -> Result<Sample> {
        let (ix, iy) = self.nearest_node(x, y)?;
        let s = both!(&self.inner, lat => lat.sample_node(ix, iy));
        Ok(self.sample_to_scene(s))
    }

    /// As [`Fluid::sample`], bilinearly interpolated between the four surrounding nodes.
    pub fn sample_bilinear(&self, x: f64, y: f64) -> Result<Sample> {
        if !(x.is_finite() && y.is_finite()) {
            return Err(Error::NonFinitePoint { x, y });
        }
        let (lx, ly) = (self.units.position_to_lattice(x), self.units.position_to_lattice(y));
        let s = both!(&self.inner, lat => lat.sample_bilinear(lx, ly));
        Ok(self.sample_to_scene(s))
    }

    /// Every node's fields in scene units (compute once per step when sampling many points,
    /// then use [`Fields::at`] with [`Fluid::nearest_node`]).
    pub fn fields(&self) -> Fields {
        let mut f = both!(&self.inner, lat => lat.fields());
        let u = &self.units;
        f.rho.iter_mut().for_each(|v| *v = u.density_from_lattice(*v));
        f.ux.iter_mut().chain(f.uy.iter_mut()).for_each(|v| *v = u.velocity_from_lattice(*v));
        f.sxx.iter_mut().chain(f.sxy.iter_mut()).chain(f.syy.iter_mut()).for_each(|v| *v = u.stress_from_lattice(*v));
        f.vorticity.iter_mut().for_each(|v| *v = u.rate_from_lattice(*v));
        f
    }

    /// Total fluid mass Σ ρ dx² (mass).
    pub fn mass(&self) -> f64 {
        let (m, _) = both!(&self.inner, lat => lat.totals());
        self.units.mass_from_lattice(m)
    }

    /// Total fluid momentum Σ ρu dx² (mass·length/time), velocity with the Guo
    /// half-force: a force F applied for one step adds F·dt/2 at that step and F·dt from
    /// the next step on (trapezoidal rule); a steady force adds F·dt per step.
    pub fn momentum(&self) -> [f64; 2] {
        let (_, p) = both!(&self.inner, lat => lat.totals());
        [self.units.momentum_from_lattice(p[0]), self.units.momentum_from_lattice(p[1])]
    }

    /// The whole lattice as `fields` rows for `step` (scene units), row-major in (iy, ix).
    pub fn fields_table(&self, step: u64) -> FieldsTable {
        let f = self.fields();
        let mut t = FieldsTable::default();
        append_fields(&mut t, &f, step);
        t
    }

    /// A serialisable copy of the current state.
    pub fn snapshot(&self) -> FluidSnapshot {
        match &self.inner {
            Inner::F32(lat) => widen(lat.snapshot(), Precision::F32),
            Inner::F64(lat) => widen(lat.snapshot(), Precision::F64),
        }
    }

    /// Restores a snapshot of a fluid with the same size and precision.
    pub fn restore(&mut self, snap: &FluidSnapshot) -> Result<()> {
        if snap.precision != self.config.precision {
            return Err(Error::SnapshotMismatch {
                expected: format!("{:?}", self.config.precision),
                found: format!("{:?}", snap.precision),
            });
        }
        match &mut self.inner {
            Inner::F32(lat) => lat.restore(&narrow(snap)),
            Inner::F64(lat) => lat.restore(&narrow(snap)),
        }
    }

    /// The f64 lattice, if this fluid runs in f64 (diagnostics and tests).
    pub fn lattice_f64(&self) -> Option<&Lattice<f64>> {
        match &self.inner {
            Inner::F64(l) => Some(l),
            Inner::F32(_) => None,
        }
    }

    /// The f32 lattice, if this fluid runs in f32.
    pub fn lattice_f32(&self) -> Option<&Lattice<f32>> {
        match &self.inner {
            Inner::F32(l) => Some(l),
            Inner::F64(_) => None,
        }
    }
}

/// Appends the rows of `fields` (row-major in (iy, ix)) for `step` to `table`.
pub fn append_fields(table: &mut FieldsTable, fields: &Fields, step: u64) {
    let n = fields.n;
    for iy in 0..n {
        for ix in 0..n {
            let k = iy * n + ix;
            table.step.push(step);
            table.ix.push(ix as u32);
            table.iy.push(iy as u32);
            table.rho.push(fields.rho[k]);
            table.ux.push(fields.ux[k]);
            table.uy.push(fields.uy[k]);
            table.sxx.push(fields.sxx[k]);
            table.sxy.push(fields.sxy[k]);
            table.syy.push(fields.syy[k]);
        }
    }
}
