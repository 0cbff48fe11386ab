//! The lattice in lattice units: storage, the fused collide-and-stream kernel, the
//! stability guard, and macroscopic fields.
//!
//! # Layout and kernel
//!
//! Populations are stored shifted (g_i = f_i − w_i, see [`crate::collision`]) as
//! struct-of-arrays *per row*: row y holds nine contiguous runs of N values, one per
//! direction, index `(y·9 + i)·N + x`. A step is one pass over memory (pull scheme): for
//! each destination node the nine populations are gathered from the upstream nodes
//! x − c_i of the source lattice (periodic by index wrapping), collided, and written to
//! the destination lattice. Rows are independent, so rayon splits the destination by rows
//! (`par_chunks_mut`), and the result is bit-identical for any thread count.
//!
//! What is stored after step n is the *post-collision* state f*(n) (the pull scheme
//! streams while reading). Collision conserves ρ and adds F to Σ f c, so the moments of
//! time n are read off the stored populations at each node: ρ = Σ f*, and
//! ρu = Σ f* c − F(n)/2 with F(n) the force applied in step n (Guo's half-force, the
//! other sign). Initial equilibria are fixed points of every operator, so
//! [`Lattice::set_equilibrium`] stores f*(0) = f^eq directly.
//!
//! # Stability guard
//!
//! While gathering f(n+1), the kernel checks every node: ρ > 0 and |u|² ≤ Ma_max²/3
//! (both false for NaN). If a node fails, the freshly written state is discarded and the
//! lattice keeps state n (whose moments passed the same check one step earlier), and
//! [`Error::Unstable`] names step n+1 and the first failing node in row-major order. The
//! first step after an initialisation or a restore also checks the initial state itself.
//! Three buffers rotate (state n − 1, state n, the one being written) so that the
//! pre-collision populations of time n stay available for [`Lattice::stress_neq`]; the
//! rotation costs no copying and no extra traffic per step.

use rayon::prelude::*;

use crate::collision::{Bgk, Collide, Mrt, Operator, Trt, macroscopic};
use crate::d2q9::{CX, CY, W, equilibrium};
use crate::error::{Error, Instability, Result};
use crate::real::Real;

/// Parameters of a lattice, in lattice units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeConfig {
    /// Nodes per side N (the box is N × N, periodic). At least 4.
    pub n: usize,
    /// Relaxation time τ > ½; ν = (τ − ½)/3.
    pub tau: f64,
    /// Collision operator.
    pub operator: Operator,
    /// Largest lattice Mach |u|·√3 the guard accepts, in (0, 1).
    pub max_mach: f64,
}

impl LatticeConfig {
    /// A BGK lattice of `n` nodes at relaxation time `tau`, Mach limit 0.3.
    pub fn new(n: usize, tau: f64) -> Self {
        Self { n, tau, operator: Operator::Bgk, max_mach: 0.3 }
    }

    /// The same lattice with another operator.
    pub fn with_operator(mut self, operator: Operator) -> Self {
        self.operator = operator;
        self
    }

    /// Kinematic viscosity ν = (τ − ½)/3.
    pub fn viscosity(&self) -> f64 {
        (self.tau - 0.5) / 3.0
    }

    /// Checks ranges: N in 4..=65536, τ > ½ finite, Mach limit in (0, 1), Λ > 0.
    pub fn validate(&self) -> Result<()> {
        if !(4..=1 << 16).contains(&self.n) {
            return Err(Error::invalid("fluid.nodes", self.n, "must be in 4..=65536"));
        }
        if !(self.tau.is_finite() && self.tau > 0.5) {
            return Err(Error::invalid("tau", self.tau, "must be finite and > 1/2 (zero or negative viscosity)"));
        }
        if !(self.max_mach.is_finite() && self.max_mach > 0.0 && self.max_mach < 1.0) {
            return Err(Error::invalid("fluid.max_mach", self.max_mach, "must be in (0, 1)"));
        }
        if let Operator::Trt { magic } = self.operator
            && !(magic.is_finite() && magic > 0.0)
        {
            return Err(Error::invalid("fluid.magic", magic, "must be finite and > 0"));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy)]
enum Kernel<T> {
    Bgk(Bgk<T>),
    Trt(Trt<T>),
    Mrt(Mrt<T>),
}

/// Macroscopic fields on every node, index `iy·N + ix`, in the units of whoever made
/// them (lattice units from [`Lattice::fields`], scene units from
/// [`crate::Fluid::fields`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Fields {
    /// Nodes per side.
    pub n: usize,
    /// Density ρ.
    pub rho: Vec<f64>,
    /// Velocity x (including the Guo half-force).
    pub ux: Vec<f64>,
    /// Velocity y.
    pub uy: Vec<f64>,
    /// Viscous stress σ_xx = 2ρν ∂_x u_x (centred differences).
    pub sxx: Vec<f64>,
    /// Viscous stress σ_xy = ρν (∂_x u_y + ∂_y u_x).
    pub sxy: Vec<f64>,
    /// Viscous stress σ_yy = 2ρν ∂_y u_y.
    pub syy: Vec<f64>,
    /// Vorticity ω = ∂_x u_y − ∂_y u_x.
    pub vorticity: Vec<f64>,
}

/// The fields at one point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Density.
    pub rho: f64,
    /// Velocity x.
    pub ux: f64,
    /// Velocity y.
    pub uy: f64,
    /// Stress σ_xx.
    pub sxx: f64,
    /// Stress σ_xy.
    pub sxy: f64,
    /// Stress σ_yy.
    pub syy: f64,
    /// Vorticity.
    pub vorticity: f64,
}

impl Sample {
    fn scaled_sum(samples: &[(f64, Sample)]) -> Sample {
        let mut s = Sample::default();
        for (w, p) in samples {
            s.rho += w * p.rho;
            s.ux += w * p.ux;
            s.uy += w * p.uy;
            s.sxx += w * p.sxx;
            s.sxy += w * p.sxy;
            s.syy += w * p.syy;
            s.vorticity += w * p.vorticity;
        }
        s
    }
}

impl Fields {
    /// The fields at node (ix, iy).
    pub fn at(&self, ix: usize, iy: usize) -> Sample {
        let k = iy * self.n + ix;
        Sample {
            rho: self.rho[k],
            ux: self.ux[k],
            uy: self.uy[k],
            sxx: self.sxx[k],
            sxy: self.sxy[k],
            syy: self.syy[k],
            vorticity: self.vorticity[k],
        }
    }

    /// Bilinear interpolation at lattice coordinates (node ix sits at x = ix), periodic.
    pub fn bilinear(&self, x: f64, y: f64) -> Sample {
        bilinear(self.n, x, y, |ix, iy| self.at(ix, iy))
    }
}

/// Bilinear interpolation of `at` at lattice coordinates (x, y), periodic in N.
pub(crate) fn bilinear(n: usize, x: f64, y: f64, at: impl Fn(usize, usize) -> Sample) -> Sample {
    let nf = n as f64;
    let (x, y) = (x.rem_euclid(nf), y.rem_euclid(nf));
    let (x0, y0) = (x.floor(), y.floor());
    let (tx, ty) = (x - x0, y - y0);
    let (ix, iy) = ((x0 as usize) % n, (y0 as usize) % n);
    let (jx, jy) = ((ix + 1) % n, (iy + 1) % n);
    Sample::scaled_sum(&[
        ((1.0 - tx) * (1.0 - ty), at(ix, iy)),
        (tx * (1.0 - ty), at(jx, iy)),
        ((1.0 - tx) * ty, at(ix, jy)),
        (tx * ty, at(jx, jy)),
    ])
}

/// A copy of the current state of a lattice, for checkpoints: restoring it and stepping
/// reproduces the original run bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot<T> {
    /// Nodes per side.
    pub n: usize,
    /// Completed steps.
    pub step: u64,
    /// Shifted populations g = f − w in the lattice layout.
    pub populations: Vec<T>,
    /// Pending point forces x (lattice units), index iy·N + ix.
    pub force_x: Vec<T>,
    /// Pending point forces y.
    pub force_y: Vec<T>,
    /// Point forces applied in the last step x (they enter the velocity of this state).
    pub applied_x: Vec<T>,
    /// Point forces applied in the last step y.
    pub applied_y: Vec<T>,
    /// Uniform body force (lattice units).
    pub body_force: [f64; 2],
}

/// A D2Q9 lattice of populations in precision `T`, periodic, in lattice units.
///
/// ```
/// use lbm::{Lattice, LatticeConfig};
/// let mut lat = Lattice::<f64>::new(LatticeConfig::new(16, 0.8)).unwrap();
/// lat.set_equilibrium(|ix, _| (1.0, 0.01 * (ix as f64 * std::f64::consts::TAU / 16.0).sin(), 0.0));
/// lat.run(10).unwrap();
/// assert_eq!(lat.step(), 10);
/// ```
#[derive(Debug, Clone)]
pub struct Lattice<T: Real> {
    cfg: LatticeConfig,
    kernel: Kernel<T>,
    bufs: [Vec<T>; 3],
    cur: usize,
    prev: Option<usize>,
    step: u64,
    body: [f64; 2],
    force_x: Vec<T>,
    force_y: Vec<T>,
    forced: bool,
    applied_x: Vec<T>,
    applied_y: Vec<T>,
    applied: bool,
}

/// A force per node for the kernel.
trait ForceField<T>: Sync {
    fn at(&self, y: usize, x: usize) -> (T, T);
}

/// No force at all: the force terms fold away at compile time.
struct NoForce;

impl<T: Real> ForceField<T> for NoForce {
    #[inline(always)]
    fn at(&self, _: usize, _: usize) -> (T, T) {
        (T::ZERO, T::ZERO)
    }
}

struct Uniform<T>(T, T);

impl<T: Real> ForceField<T> for Uniform<T> {
    #[inline(always)]
    fn at(&self, _: usize, _: usize) -> (T, T) {
        (self.0, self.1)
    }
}

struct Planes<'a, T> {
    fx: &'a [T],
    fy: &'a [T],
    n: usize,
    bx: T,
    by: T,
}

impl<T: Real> ForceField<T> for Planes<'_, T> {
    #[inline(always)]
    fn at(&self, y: usize, x: usize) -> (T, T) {
        let k = y * self.n + x;
        (self.fx[k] + self.bx, self.fy[k] + self.by)
    }
}

#[inline(always)]
fn wrap(i: usize, c: i32, n: usize) -> usize {
    // Upstream index i − c, periodic; c ∈ {−1, 0, 1}.
    (i + n).wrapping_sub(c as isize as usize) % n
}

/// One destination row: gather, collide, write. Returns false if any source node fails the guard.
#[inline(always)]
fn row_kernel<T: Real, C: Collide<T>, F: ForceField<T>>(
    src: &[T],
    dst: &mut [T],
    n: usize,
    y: usize,
    op: &C,
    force: &F,
    lim: T,
) -> bool {
    let srows: [&[T]; 9] = std::array::from_fn(|q| {
        let ys = wrap(y, CY[q], n);
        &src[(ys * 9 + q) * n..(ys * 9 + q + 1) * n]
    });
    let mut rows = dst.chunks_exact_mut(n);
    let mut drows: [&mut [T]; 9] = std::array::from_fn(|_| rows.next().unwrap_or_default());
    let mut ok = true;
    for x in [0, n - 1] {
        let mut g: [T; 9] = std::array::from_fn(|q| srows[q][wrap(x, CX[q], n)]);
        let (fx, fy) = force.at(y, x);
        let (rho, u2) = op.collide(&mut g, fx, fy);
        ok &= (rho > T::ZERO) & (u2 <= lim);
        for q in 0..9 {
            drows[q][x] = g[q];
        }
    }
    let m = n - 2;
    let s: [&[T]; 9] = std::array::from_fn(|q| {
        let start = (1 - CX[q]) as usize;
        &srows[q][start..start + m]
    });
    let d: [&mut [T]; 9] = drows.each_mut().map(|r| &mut r[1..n - 1]);
    let [d0, d1, d2, d3, d4, d5, d6, d7, d8] = d;
    for i in 0..m {
        let mut g: [T; 9] = [s[0][i], s[1][i], s[2][i], s[3][i], s[4][i], s[5][i], s[6][i], s[7][i], s[8][i]];
        let (fx, fy) = force.at(y, i + 1);
        let (rho, u2) = op.collide(&mut g, fx, fy);
        ok &= (rho > T::ZERO) & (u2 <= lim);
        d0[i] = g[0];
        d1[i] = g[1];
        d2[i] = g[2];
        d3[i] = g[3];
        d4[i] = g[4];
        d5[i] = g[5];
        d6[i] = g[6];
        d7[i] = g[7];
        d8[i] = g[8];
    }
    ok
}

fn run_rows<T: Real, C: Collide<T>, F: ForceField<T>>(
    src: &[T],
    dst: &mut [T],
    n: usize,
    op: &C,
    force: &F,
    lim: T,
) -> Vec<bool> {
    // About 16k nodes per rayon task: small lattices run on one thread without overhead.
    let min_rows = (16_384 / n).max(1);
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        return dst
            .par_chunks_mut(9 * n)
            .enumerate()
            .with_min_len(min_rows)
            // SAFETY: the CPU supports AVX2, checked just above.
            .map(|(y, row)| unsafe { row_kernel_avx2(src, row, n, y, op, force, lim) })
            .collect();
    }
    dst.par_chunks_mut(9 * n)
        .enumerate()
        .with_min_len(min_rows)
        .map(|(y, row)| row_kernel(src, row, n, y, op, force, lim))
        .collect()
}

/// [`row_kernel`] compiled for AVX2 (8 f32 / 4 f64 lanes instead of SSE2's 4 / 2). Only
/// the vector width changes: no FMA contraction is enabled, so results are bit-identical
/// to the baseline path.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn row_kernel_avx2<T: Real, C: Collide<T>, F: ForceField<T>>(
    src: &[T],
    dst: &mut [T],
    n: usize,
    y: usize,
    op: &C,
    force: &F,
    lim: T,
) -> bool {
    row_kernel(src, dst, n, y, op, force, lim)
}

impl<T: Real> Lattice<T> {
    /// A lattice at rest (ρ = 1, u = 0 everywhere).
    pub fn new(cfg: LatticeConfig) -> Result<Self> {
        cfg.validate()?;
        let kernel = match cfg.operator {
            Operator::Bgk => Kernel::Bgk(Bgk::new(cfg.tau)),
            Operator::Trt { magic } => Kernel::Trt(Trt::new(cfg.tau, magic)),
            Operator::Mrt => Kernel::Mrt(Mrt::new(cfg.tau)),
        };
        let len = 9 * cfg.n * cfg.n;
        Ok(Self {
            cfg,
            kernel,
            bufs: [vec![T::ZERO; len], vec![T::ZERO; len], vec![T::ZERO; len]],
            cur: 0,
            prev: None,
            step: 0,
            body: [0.0; 2],
            force_x: vec![T::ZERO; cfg.n * cfg.n],
            force_y: vec![T::ZERO; cfg.n * cfg.n],
            forced: false,
            applied_x: vec![T::ZERO; cfg.n * cfg.n],
            applied_y: vec![T::ZERO; cfg.n * cfg.n],
            applied: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LatticeConfig {
        &self.cfg
    }

    /// Nodes per side.
    pub fn n(&self) -> usize {
        self.cfg.n
    }

    /// Completed steps since the last [`Lattice::set_equilibrium`] (or construction).
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Sets every node to the equilibrium at `init(ix, iy) = (ρ, u_x, u_y)` and the step to 0.
    pub fn set_equilibrium(&mut self, init: impl Fn(usize, usize) -> (f64, f64, f64) + Sync) {
        let n = self.cfg.n;
        let buf = &mut self.bufs[self.cur];
        buf.par_chunks_mut(9 * n).enumerate().for_each(|(iy, row)| {
            for ix in 0..n {
                let (rho, ux, uy) = init(ix, iy);
                let f = equilibrium(rho, ux, uy);
                for q in 0..9 {
                    row[q * n + ix] = T::from_f64(f[q] - W[q]);
                }
            }
        });
        self.prev = None;
        self.step = 0;
        if self.applied {
            self.applied_x.fill(T::ZERO);
            self.applied_y.fill(T::ZERO);
            self.applied = false;
        }
    }

    /// Sets a uniform body force density (lattice units, per node per step), applied every step.
    pub fn set_body_force(&mut self, fx: f64, fy: f64) {
        self.body = [fx, fy];
    }

    /// The uniform body force.
    pub fn body_force(&self) -> [f64; 2] {
        self.body
    }

    /// Adds a force (lattice units) at node (ix, iy) for the next step only (indices wrap).
    pub fn add_node_force(&mut self, ix: usize, iy: usize, fx: f64, fy: f64) {
        let n = self.cfg.n;
        let k = (iy % n) * n + ix % n;
        self.force_x[k] += T::from_f64(fx);
        self.force_y[k] += T::from_f64(fy);
        self.forced = true;
    }

    /// Discards the pending point forces.
    pub fn clear_forces(&mut self) {
        if self.forced {
            self.force_x.fill(T::ZERO);
            self.force_y.fill(T::ZERO);
            self.forced = false;
        }
    }

    /// Total force (lattice units) that the next step applies: pending point forces plus body force.
    pub fn pending_force(&self) -> [f64; 2] {
        let nodes = (self.cfg.n * self.cfg.n) as f64;
        let sx: f64 = self.force_x.iter().map(|v| v.to_f64()).sum();
        let sy: f64 = self.force_y.iter().map(|v| v.to_f64()).sum();
        [sx + nodes * self.body[0], sy + nodes * self.body[1]]
    }

    /// The force density F(n) of the current state at node index k: the point force
    /// applied in the last step plus the body force.
    fn node_force(&self, k: usize) -> (f64, f64) {
        (self.applied_x[k].to_f64() + self.body[0], self.applied_y[k].to_f64() + self.body[1])
    }

    /// Checks the moments of the current state (the guard's test, in f64): used before
    /// the first step after an initialisation or restore.
    pub fn check(&self) -> Result<()> {
        let n = self.cfg.n;
        for iy in 0..n {
            for ix in 0..n {
                let (rho, ux, uy) = self.node_velocity(ix, iy);
                if let Some(kind) = classify(rho, ux * ux + uy * uy, self.cfg.max_mach) {
                    return Err(Error::Unstable { step: self.step, ix, iy, kind });
                }
            }
        }
        Ok(())
    }

    /// One fused collide-and-stream step with the stability guard. Pending point forces
    /// are applied and cleared. On [`Error::Unstable`] the lattice keeps its current
    /// (checked) state and step count; the pending forces are dropped.
    pub fn step_once(&mut self) -> Result<()> {
        if self.prev.is_none() {
            self.check()?;
        }
        let n = self.cfg.n;
        let lim = T::from_f64(self.cfg.max_mach * self.cfg.max_mach / 3.0);
        let spare = (0..3).find(|&i| i != self.cur && Some(i) != self.prev).unwrap_or(0);
        let mut dst = std::mem::take(&mut self.bufs[spare]);
        let src = &self.bufs[self.cur];
        let (bx, by) = (T::from_f64(self.body[0]), T::from_f64(self.body[1]));
        macro_rules! go {
            ($op:expr) => {
                if self.forced {
                    let planes = Planes { fx: &self.force_x, fy: &self.force_y, n, bx, by };
                    run_rows(src, &mut dst, n, $op, &planes, lim)
                } else if self.body == [0.0; 2] {
                    run_rows(src, &mut dst, n, $op, &NoForce, lim)
                } else {
                    run_rows(src, &mut dst, n, $op, &Uniform(bx, by), lim)
                }
            };
        }
        let ok = match &self.kernel {
            Kernel::Bgk(op) => go!(op),
            Kernel::Trt(op) => go!(op),
            Kernel::Mrt(op) => go!(op),
        };
        self.bufs[spare] = dst;
        if let Some(iy) = ok.iter().position(|r| !r) {
            let (ix, kind) = self.locate_failure(iy);
            self.clear_forces();
            return Err(Error::Unstable { step: self.step + 1, ix, iy, kind });
        }
        self.prev = Some(self.cur);
        self.cur = spare;
        self.step += 1;
        // The pending forces become the applied ones of the new state.
        if self.forced || self.applied {
            std::mem::swap(&mut self.force_x, &mut self.applied_x);
            std::mem::swap(&mut self.force_y, &mut self.applied_y);
            self.applied = self.forced;
            self.forced = true;
            self.clear_forces();
        }
        Ok(())
    }

    /// The pre-collision populations f(n+1) − w that stream into node (ix, iy) from `buf`.
    fn gathered(&self, buf: &[T], ix: usize, iy: usize) -> [T; 9] {
        let n = self.cfg.n;
        std::array::from_fn(|q| buf[(wrap(iy, CY[q], n) * 9 + q) * n + wrap(ix, CX[q], n)])
    }

    /// Runs `steps` steps, stopping at the first failure.
    pub fn run(&mut self, steps: u64) -> Result<()> {
        for _ in 0..steps {
            self.step_once()?;
        }
        Ok(())
    }

    /// Repeats the guard's test in the kernel's precision on row `iy` to name the node.
    fn locate_failure(&self, iy: usize) -> (usize, Instability) {
        let n = self.cfg.n;
        let lim = T::from_f64(self.cfg.max_mach * self.cfg.max_mach / 3.0);
        for ix in 0..n {
            let g = self.gathered(&self.bufs[self.cur], ix, iy);
            let k = iy * n + ix;
            let fx = self.force_x[k] + T::from_f64(self.body[0]);
            let fy = self.force_y[k] + T::from_f64(self.body[1]);
            let (_, rho, ux, uy) = macroscopic(&g, fx, fy, T::from_f64(0.5));
            let u2 = ux * ux + uy * uy;
            if !((rho > T::ZERO) & (u2 <= lim)) {
                let (rho, u2) = (rho.to_f64(), u2.to_f64());
                let max = self.cfg.max_mach;
                // A node at the threshold in T may pass in f64: it is still a Mach failure.
                let kind = classify(rho, u2, max).unwrap_or(Instability::Mach { mach: (3.0 * u2).sqrt(), limit: max });
                return (ix, kind);
            }
        }
        (0, Instability::NotFinite)
    }

    /// The nine stored (post-collision) shifted populations g* = f* − w of node (ix, iy).
    pub fn node_populations(&self, ix: usize, iy: usize) -> [T; 9] {
        let n = self.cfg.n;
        let buf = &self.bufs[self.cur];
        std::array::from_fn(|q| buf[(iy * 9 + q) * n + ix])
    }

    /// (ρ, u_x, u_y) of the current state at node (ix, iy) in f64:
    /// u = (Σ f* c − F(n)/2)/ρ = (Σ f c + F(n)/2)/ρ.
    pub fn node_velocity(&self, ix: usize, iy: usize) -> (f64, f64, f64) {
        let g = self.node_populations(ix, iy);
        let g: [f64; 9] = std::array::from_fn(|q| g[q].to_f64());
        let (fx, fy) = self.node_force(iy * self.cfg.n + ix);
        let (_, rho, ux, uy) = macroscopic(&g, fx, fy, -0.5);
        (rho, ux, uy)
    }

    /// Density, velocity, stress (centred differences) and vorticity at one node,
    /// computed from that node and its four axis neighbours.
    pub fn sample_node(&self, ix: usize, iy: usize) -> Sample {
        let n = self.cfg.n;
        let (ix, iy) = (ix % n, iy % n);
        let (rho, ux, uy) = self.node_velocity(ix, iy);
        let (_, uxe, uye) = self.node_velocity((ix + 1) % n, iy);
        let (_, uxw, uyw) = self.node_velocity((ix + n - 1) % n, iy);
        let (_, uxn, uyn) = self.node_velocity(ix, (iy + 1) % n);
        let (_, uxs, uys) = self.node_velocity(ix, (iy + n - 1) % n);
        let grad = [0.5 * (uxe - uxw), 0.5 * (uye - uyw), 0.5 * (uxn - uxs), 0.5 * (uyn - uys)];
        stress_sample(rho, ux, uy, grad, self.cfg.viscosity())
    }

    /// Bilinear interpolation of [`Lattice::sample_node`] at lattice coordinates (x, y).
    pub fn sample_bilinear(&self, x: f64, y: f64) -> Sample {
        bilinear(self.cfg.n, x, y, |ix, iy| self.sample_node(ix, iy))
    }

    /// Every node's ρ, u, σ (centred differences) and ω, lattice units.
    pub fn fields(&self) -> Fields {
        let n = self.cfg.n;
        let nodes = n * n;
        let mut rho = vec![0.0; nodes];
        let mut ux = vec![0.0; nodes];
        let mut uy = vec![0.0; nodes];
        for iy in 0..n {
            for ix in 0..n {
                let k = iy * n + ix;
                (rho[k], ux[k], uy[k]) = self.node_velocity(ix, iy);
            }
        }
        let nu = self.cfg.viscosity();
        let mut f = Fields {
            n,
            sxx: vec![0.0; nodes],
            sxy: vec![0.0; nodes],
            syy: vec![0.0; nodes],
            vorticity: vec![0.0; nodes],
            ..Fields::default()
        };
        for iy in 0..n {
            for ix in 0..n {
                let k = iy * n + ix;
                let e = iy * n + (ix + 1) % n;
                let w = iy * n + (ix + n - 1) % n;
                let no = ((iy + 1) % n) * n + ix;
                let so = ((iy + n - 1) % n) * n + ix;
                let grad =
                    [0.5 * (ux[e] - ux[w]), 0.5 * (uy[e] - uy[w]), 0.5 * (ux[no] - ux[so]), 0.5 * (uy[no] - uy[so])];
                let s = stress_sample(rho[k], ux[k], uy[k], grad, nu);
                (f.sxx[k], f.sxy[k], f.syy[k], f.vorticity[k]) = (s.sxx, s.sxy, s.syy, s.vorticity);
            }
        }
        f.rho = rho;
        f.ux = ux;
        f.uy = uy;
        f
    }

    /// The viscous stress from the non-equilibrium second moment (cross-check of the
    /// finite-difference stress): σ = −(1 − ω_ν/2)[Π^neq + ½(Fu + uF)] for the deviatoric
    /// part, with the bulk relaxation rate for the trace (they coincide for BGK and TRT).
    /// Returns (σ_xx, σ_xy, σ_yy) per node, lattice units, computed from the
    /// pre-collision populations of the current time (streamed from the previous state);
    /// `None` before the first step after an initialisation or restore.
    pub fn stress_neq(&self) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        let prev = &self.bufs[self.prev?];
        let n = self.cfg.n;
        let tau = self.cfg.tau;
        let a = -(1.0 - 0.5 / tau);
        let b = -(tau - 0.5) * self.cfg.operator.bulk_rate(tau);
        let mut out = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
        for iy in 0..n {
            for ix in 0..n {
                let k = iy * n + ix;
                let g = self.gathered(prev, ix, iy);
                let (rho, ux, uy) = self.node_velocity(ix, iy);
                let (fx, fy) = self.node_force(k);
                let feq = equilibrium(rho, ux, uy);
                let (mut pxx, mut pxy, mut pyy) = (0.0, 0.0, 0.0);
                for q in 0..9 {
                    let neq = g[q].to_f64() + W[q] - feq[q];
                    let (cx, cy) = (CX[q] as f64, CY[q] as f64);
                    pxx += cx * cx * neq;
                    pxy += cx * cy * neq;
                    pyy += cy * cy * neq;
                }
                pxx += fx * ux;
                pyy += fy * uy;
                pxy += 0.5 * (fx * uy + ux * fy);
                let dev = 0.5 * (pxx - pyy);
                let tr = 0.5 * (pxx + pyy);
                out.0[k] = a * dev + b * tr;
                out.1[k] = a * pxy;
                out.2[k] = -a * dev + b * tr;
            }
        }
        Some(out)
    }

    /// Total mass Σρ and momentum Σρu (f64, fixed summation order), with the Guo half-force.
    pub fn totals(&self) -> (f64, [f64; 2]) {
        let n = self.cfg.n;
        let (mut m, mut px, mut py) = (0.0, 0.0, 0.0);
        for iy in 0..n {
            for ix in 0..n {
                let (rho, ux, uy) = self.node_velocity(ix, iy);
                m += rho;
                px += rho * ux;
                py += rho * uy;
            }
        }
        (m, [px, py])
    }

    /// Number of negative populations f_i < 0 in the current state (a diagnostic: stable
    /// runs near τ = ½ can carry some; only the guard's conditions stop a run).
    pub fn negative_populations(&self) -> usize {
        let n = self.cfg.n;
        let buf = &self.bufs[self.cur];
        buf.chunks_exact(n).enumerate().map(|(r, row)| row.iter().filter(|g| g.to_f64() + W[r % 9] < 0.0).count()).sum()
    }

    /// Largest |u| over the lattice (f64), with the half-force.
    pub fn max_speed(&self) -> f64 {
        let n = self.cfg.n;
        let mut m: f64 = 0.0;
        for iy in 0..n {
            for ix in 0..n {
                let (_, ux, uy) = self.node_velocity(ix, iy);
                m = m.max((ux * ux + uy * uy).sqrt());
            }
        }
        m
    }

    /// A copy of the current state.
    pub fn snapshot(&self) -> Snapshot<T> {
        Snapshot {
            n: self.cfg.n,
            step: self.step,
            populations: self.bufs[self.cur].clone(),
            force_x: self.force_x.clone(),
            force_y: self.force_y.clone(),
            applied_x: self.applied_x.clone(),
            applied_y: self.applied_y.clone(),
            body_force: self.body,
        }
    }

    /// Restores a snapshot taken from a lattice of the same size.
    pub fn restore(&mut self, snap: &Snapshot<T>) -> Result<()> {
        let n = self.cfg.n;
        let planes = [&snap.force_x, &snap.force_y, &snap.applied_x, &snap.applied_y];
        if snap.n != n || snap.populations.len() != 9 * n * n || planes.iter().any(|p| p.len() != n * n) {
            return Err(Error::SnapshotMismatch {
                expected: format!("{n}x{n} {}", T::NAME),
                found: format!("{}x{} ({} values)", snap.n, snap.n, snap.populations.len()),
            });
        }
        self.bufs[self.cur].copy_from_slice(&snap.populations);
        self.force_x.copy_from_slice(&snap.force_x);
        self.force_y.copy_from_slice(&snap.force_y);
        self.forced = snap.force_x.iter().chain(&snap.force_y).any(|v| *v != T::ZERO);
        self.applied_x.copy_from_slice(&snap.applied_x);
        self.applied_y.copy_from_slice(&snap.applied_y);
        self.applied = snap.applied_x.iter().chain(&snap.applied_y).any(|v| *v != T::ZERO);
        self.body = snap.body_force;
        self.step = snap.step;
        self.prev = None;
        Ok(())
    }

    /// Overwrites one shifted population of the current state (tests of the guard).
    #[doc(hidden)]
    pub fn poke(&mut self, ix: usize, iy: usize, q: usize, g: T) {
        let n = self.cfg.n;
        self.bufs[self.cur][(iy * 9 + q) * n + ix] = g;
    }

    /// Bytes moved per node update by the kernel's model: 9 loads + 9 stores, plus the
    /// write-allocate read of the destination line with ordinary stores (27 values).
    pub const BYTES_PER_NODE: usize = 27 * T::BYTES;
}

/// The guard's verdict on one node's density and u²; `None` when it passes.
fn classify(rho: f64, u2: f64, max_mach: f64) -> Option<Instability> {
    if !(rho.is_finite() && u2.is_finite()) {
        Some(Instability::NotFinite)
    } else if rho <= 0.0 {
        Some(Instability::NegativeDensity { rho })
    } else if u2 > max_mach * max_mach / 3.0 {
        Some(Instability::Mach { mach: (3.0 * u2).sqrt(), limit: max_mach })
    } else {
        None
    }
}

/// σ = ρν(∇u + ∇uᵀ) and ω = ∂x uy − ∂y ux from the gradient [∂x ux, ∂x uy, ∂y ux, ∂y uy].
fn stress_sample(rho: f64, ux: f64, uy: f64, grad: [f64; 4], nu: f64) -> Sample {
    let [dxux, dxuy, dyux, dyuy] = grad;
    let k = rho * nu;
    Sample { rho, ux, uy, sxx: 2.0 * k * dxux, sxy: k * (dxuy + dyux), syy: 2.0 * k * dyuy, vorticity: dxuy - dyux }
}
