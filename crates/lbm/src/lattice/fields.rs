//! Macroscopic fields of the current state: ρ, u, the viscous stress and the vorticity,
//! per node ([`Lattice::fields`], [`Lattice::sample_node`]), interpolated
//! ([`Lattice::sample_bilinear`]), as totals, and the stress from the non-equilibrium
//! moments ([`Lattice::stress_neq`]).
//!
//! u = (Σ f* c − F(n)/2)/ρ from the stored post-collision populations (the Guo
//! half-force); σ = ρν(∇u + ∇uᵀ) and ω = ∂x u_y − ∂y u_x by centred differences over the
//! four axis neighbours. All values are computed in f64, node by node, so they do not
//! depend on the thread count.

use rayon::prelude::*;

use super::Lattice;
use crate::collision::macroscopic;
use crate::d2q9::{CX, CY, OPP, W, equilibrium};
use crate::real::Real;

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
fn bilinear(n: usize, x: f64, y: f64, at: impl Fn(usize, usize) -> Sample) -> Sample {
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

/// σ = ρν(∇u + ∇uᵀ) and ω = ∂x uy − ∂y ux from the gradient [∂x ux, ∂x uy, ∂y ux, ∂y uy].
fn stress_sample(rho: f64, ux: f64, uy: f64, grad: [f64; 4], nu: f64) -> Sample {
    let [dxux, dxuy, dyux, dyuy] = grad;
    let k = rho * nu;
    Sample { rho, ux, uy, sxx: 2.0 * k * dxux, sxy: k * (dxuy + dyux), syy: 2.0 * k * dyuy, vorticity: dxuy - dyux }
}

impl<T: Real> Lattice<T> {
    /// [`Lattice::node_velocity`] of every node of row iy, the same values, with the nine
    /// populations read from nine row slices instead of through [`Self::slot`] per value:
    /// slot direction i of the node at x sits at `x + shift[i]` (periodic) of slice i.
    fn row_velocity(&self, iy: usize, rho: &mut [f64], ux: &mut [f64], uy: &mut [f64]) {
        let (n, s) = (self.cfg.n, self.stride);
        let buf = &self.bufs[self.cur];
        let (rows, shift): ([usize; 9], [i32; 9]) = if self.swapped {
            // f*_q(x) has streamed to x + c_q, into slot direction q̄ of row y + c_qy.
            let ahead = |c: i32| (iy + n).wrapping_add(c as isize as usize) % n;
            (std::array::from_fn(|q| ahead(CY[q]) * 9 + OPP[q]), CX)
        } else {
            (std::array::from_fn(|q| iy * 9 + q), [0; 9])
        };
        let sl: [&[T]; 9] = std::array::from_fn(|q| &buf[rows[q] * s..][..n]);
        let at = |q: usize, ix: usize| sl[q][(ix + n).wrapping_add(shift[q] as isize as usize) % n];
        let node = |ix: usize, g: [T; 9]| self.velocity_of(g, iy * n + ix);
        for ix in [0, n - 1] {
            (rho[ix], ux[ix], uy[ix]) = node(ix, std::array::from_fn(|q| at(q, ix)));
        }
        // Interior nodes: no wrapping, x + shift stays in 0..n.
        let inner: [&[T]; 9] = std::array::from_fn(|q| &sl[q][(1 + shift[q]) as usize..][..n - 2]);
        for i in 0..n - 2 {
            (rho[i + 1], ux[i + 1], uy[i + 1]) = node(i + 1, std::array::from_fn(|q| inner[q][i]));
        }
    }

    /// (ρ, u_x, u_y) of the current state at node (ix, iy) in f64:
    /// u = (Σ f* c − F(n)/2)/ρ = (Σ f c + F(n)/2)/ρ.
    pub fn node_velocity(&self, ix: usize, iy: usize) -> (f64, f64, f64) {
        self.velocity_of(self.node_populations(ix, iy), iy * self.cfg.n + ix)
    }

    /// (ρ, u_x, u_y) in f64 from the stored populations `g` of node k = iy·N + ix and its
    /// applied force.
    #[inline(always)]
    fn velocity_of(&self, g: [T; 9], k: usize) -> (f64, f64, f64) {
        let g: [f64; 9] = std::array::from_fn(|q| g[q].to_f64());
        let (fx, fy) = self.node_force(k);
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
        // Rows in parallel; every node's values are computed alone, so the result does not
        // depend on the thread count.
        let min_rows = (16_384 / n).max(1);
        rho.par_chunks_mut(n)
            .zip(ux.par_chunks_mut(n))
            .zip(uy.par_chunks_mut(n))
            .enumerate()
            .with_min_len(min_rows)
            .for_each(|(iy, ((r, x), y))| self.row_velocity(iy, r, x, y));
        let nu = self.cfg.viscosity();
        let mut f = Fields {
            n,
            sxx: vec![0.0; nodes],
            sxy: vec![0.0; nodes],
            syy: vec![0.0; nodes],
            vorticity: vec![0.0; nodes],
            ..Fields::default()
        };
        f.sxx
            .par_chunks_mut(n)
            .zip(f.sxy.par_chunks_mut(n))
            .zip(f.syy.par_chunks_mut(n))
            .zip(f.vorticity.par_chunks_mut(n))
            .enumerate()
            .with_min_len(min_rows)
            .for_each(|(iy, (((sxx, sxy), syy), vort))| {
                // Row offsets and the periodic neighbours without a division per node.
                let (row, north, south) = (iy * n, (iy + 1) % n * n, (iy + n - 1) % n * n);
                for ix in 0..n {
                    let k = row + ix;
                    let e = row + if ix + 1 == n { 0 } else { ix + 1 };
                    let w = row + if ix == 0 { n - 1 } else { ix - 1 };
                    let (no, so) = (north + ix, south + ix);
                    let grad = [
                        0.5 * (ux[e] - ux[w]),
                        0.5 * (uy[e] - uy[w]),
                        0.5 * (ux[no] - ux[so]),
                        0.5 * (uy[no] - uy[so]),
                    ];
                    let s = stress_sample(rho[k], ux[k], uy[k], grad, nu);
                    (sxx[ix], sxy[ix], syy[ix], vort[ix]) = (s.sxx, s.sxy, s.syy, s.vorticity);
                }
            });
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
    /// `None` before the first step after an initialisation or restore, and always with
    /// [`Streaming::InPlace`](super::Streaming::InPlace), which overwrites those
    /// populations (use [`Streaming::TwoLattice`](super::Streaming::TwoLattice) for this
    /// cross-check).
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
    /// runs near τ = ½ can carry some; only the guard's conditions end a run).
    pub fn negative_populations(&self) -> usize {
        let n = self.cfg.n;
        let buf = &self.bufs[self.cur];
        buf.chunks_exact(self.stride)
            .enumerate()
            .map(|(r, row)| row[..n].iter().filter(|g| g.to_f64() + W[r % 9] < 0.0).count())
            .sum()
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
}

#[cfg(test)]
mod tests {
    use super::super::LatticeConfig;
    use super::*;
    use crate::flows;

    /// The row-wise gather of [`Lattice::fields`] gives the values of the per-node
    /// accessor, in both layouts (even and odd step counts), with forces.
    #[test]
    fn fields_match_node_velocity() {
        let n = 11;
        for steps in [2, 3] {
            let mut lat = Lattice::<f32>::new(LatticeConfig::new(n, 0.7)).unwrap();
            lat.set_equilibrium(|ix, iy| flows::grid_noise(n, 0.05, 3, ix, iy));
            lat.set_body_force(1e-4, -2e-4);
            for _ in 0..steps {
                lat.add_node_force(3, 7, 1e-3, 2e-3);
                lat.step_once().unwrap();
            }
            let f = lat.fields();
            for iy in 0..n {
                for ix in 0..n {
                    let k = iy * n + ix;
                    assert_eq!((f.rho[k], f.ux[k], f.uy[k]), lat.node_velocity(ix, iy), "node ({ix}, {iy})");
                }
            }
        }
    }
}
