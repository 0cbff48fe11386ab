//! The lattice in lattice units: storage, the fused collide-and-stream kernels, the
//! stability guard, and macroscopic fields.
//!
//! Every step computes, for every node x, f*(n+1)(x) = collide(f*_i(n)(x − c_i)): the nine
//! post-collision populations of the upstream nodes (periodic by index wrapping) are
//! gathered, collided and stored. What a lattice holds after step n is the
//! *post-collision* state f*(n). Collision conserves ρ and adds F to Σ f c, so the moments
//! of time n are read off the stored populations at each node: ρ = Σ f*, and
//! ρu = Σ f* c − F(n)/2 with F(n) the force applied in step n (Guo's half-force, the other
//! sign). Initial equilibria are fixed points of every operator, so
//! [`Lattice::set_equilibrium`] stores f*(0) = f^eq directly.
//!
//! | module | step |
//! |---|---|
//! | `config` | [`LatticeConfig`], [`Streaming`]: parameters and their ranges |
//! | `layout` | struct-of-arrays rows, padded row stride, canonical and swapped slots |
//! | `kernel` | the row kernels (pull, AA push, AA local), force fields, AVX2 + FMA copies |
//! | `stream` | one step of either streaming scheme over all rows, in parallel |
//! | `guard` | the stability guard: exact check, look-ahead bound, failure report |
//! | `fields` | ρ, u, σ, ω per node or sampled; totals; stress from Π^neq |
//! | `snapshot` | bit-exact checkpoints |
//!
//! Both streaming schemes gather the same values in the same order and run the same
//! collision, so populations, fields and guard verdicts are bit-identical
//! (tests/streaming.rs), for any thread count. Every accessor (node populations, fields,
//! sampling, totals, snapshots, [`Lattice::poke`]) reads through the layout, so a state
//! after an odd number of in-place steps is the same physical state as after an even
//! number.

mod config;
mod fields;
mod guard;
mod kernel;
mod layout;
mod snapshot;
mod stream;

pub use config::{LatticeConfig, Streaming};
pub use fields::{Fields, Sample};
pub use snapshot::Snapshot;

use rayon::prelude::*;

use crate::collision::{Bgk, Mrt, Operator, Trt};
use crate::d2q9::{W, equilibrium};
use crate::error::Result;
use crate::real::Real;
use kernel::Kernel;
use layout::row_stride;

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
    /// Values from one slot row to the next in the buffers ([`row_stride`]): slot row
    /// (y, i) is `buf[(y·9 + i)·stride..][..n]`, and the padding is never read.
    stride: usize,
    kernel: Kernel<T>,
    /// The population buffers: `bufs[cur]` holds the state; the two-lattice scheme
    /// rotates all three (state n − 1, state n, the one being written), the in-place
    /// scheme allocates only the first.
    bufs: [Vec<T>; 3],
    /// Index of the current state in `bufs`.
    cur: usize,
    /// Two lattices: index of the previous state, whose streamed populations are the
    /// pre-collision populations of the current time ([`Lattice::stress_neq`]).
    prev: Option<usize>,
    step: u64,
    /// Uniform body force (lattice units).
    body: [f64; 2],
    /// Pending point forces for the next step, index iy·N + ix.
    force_x: Vec<T>,
    force_y: Vec<T>,
    /// Some pending point force may be non-zero.
    forced: bool,
    /// Point forces applied in the last step (they enter the velocity of the state).
    applied_x: Vec<T>,
    applied_y: Vec<T>,
    /// Some applied point force may be non-zero.
    applied: bool,
    /// The state has not been checked yet (after construction, an initialisation or a restore).
    fresh: bool,
    /// In-place scheme: the state is stored swapped (see `layout`), not canonical.
    swapped: bool,
    /// In-place scheme: max_i,x |g*_i(x)|/w_i of the current state, if known and finite.
    bound: Option<f64>,
    /// Upper bounds of |F_x|, |F_y| over the pending point forces.
    force_max: [f64; 2],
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
        let stride = row_stride(cfg.n, T::BYTES);
        let len = 9 * stride * cfg.n;
        let spare = || if cfg.streaming == Streaming::TwoLattice { vec![T::ZERO; len] } else { Vec::new() };
        Ok(Self {
            cfg,
            stride,
            kernel,
            bufs: [vec![T::ZERO; len], spare(), spare()],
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
            fresh: true,
            swapped: false,
            bound: None,
            force_max: [0.0; 2],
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
        let (n, stride) = (self.cfg.n, self.stride);
        let buf = &mut self.bufs[self.cur];
        buf.par_chunks_mut(9 * stride).enumerate().for_each(|(iy, row)| {
            for ix in 0..n {
                let (rho, ux, uy) = init(ix, iy);
                let f = equilibrium(rho, ux, uy);
                for q in 0..9 {
                    row[q * stride + ix] = T::from_f64(f[q] - W[q]);
                }
            }
        });
        self.prev = None;
        self.fresh = true;
        self.swapped = false;
        self.bound = None;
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
        // The largest value a node ever held bounds the final ones.
        self.force_max[0] = self.force_max[0].max(self.force_x[k].to_f64().abs());
        self.force_max[1] = self.force_max[1].max(self.force_y[k].to_f64().abs());
    }

    /// Discards the pending point forces.
    pub fn clear_forces(&mut self) {
        if self.forced {
            self.force_x.fill(T::ZERO);
            self.force_y.fill(T::ZERO);
            self.forced = false;
        }
        self.force_max = [0.0; 2];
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

    /// Bytes moved per node update by the in-place kernel's model: 9 loads and 9 stores
    /// to the same lines, so no write-allocate traffic (18 values).
    pub const BYTES_PER_NODE: usize = 18 * T::BYTES;

    /// Bytes per node update of the two-lattice kernel: 9 loads + 9 stores, plus the
    /// write-allocate read of the destination line with ordinary stores (27 values).
    pub const BYTES_PER_NODE_TWO_LATTICE: usize = 27 * T::BYTES;

    /// Bytes per node update of this lattice's streaming scheme.
    pub fn bytes_per_node(&self) -> usize {
        match self.cfg.streaming {
            Streaming::InPlace => Self::BYTES_PER_NODE,
            Streaming::TwoLattice => Self::BYTES_PER_NODE_TWO_LATTICE,
        }
    }
}
