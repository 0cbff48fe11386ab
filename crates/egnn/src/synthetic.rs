//! Synthetic labelled snapshots for tests and benchmarks: uniform random positions with a
//! minimum separation, random orientations, and the pair law of model.md §3 evaluated
//! exactly, so a model can be checked without running the simulator.
//!
//! ```text
//! f_ij = [f_wca(r) + A (a/r) s(r) (1 + β (c_i² + c_j² − 1) + χ e_i·e_j)] n
//! f_wca(r) = 24ε/r [2(a/r)^12 − (a/r)^6] for r < 2^(1/6) a, else 0,   s(r) = (1 − (r/r_c)²)²
//! F_i = Σ_j f_ij + γ_t v0 e_i
//! ```
//!
//! This is a second, independent implementation of the law (the simulator owns the real
//! one); it carries no fluid, so F_i has no hydrodynamic term.

use shared::Scene;
use shared::rng::SplitMix64;

use crate::data::Snapshot;

/// The SplitMix64 stream of this module: [`shared::rng::SplitMix64`] seeded with
/// `seed ^ 0x6A09_E667_F3BC_C909`.
#[derive(Debug, Clone)]
pub struct SplitMix(SplitMix64);

impl SplitMix {
    /// Seeds the generator.
    pub fn new(seed: u64) -> Self {
        Self(SplitMix64::new(seed ^ 0x6A09_E667_F3BC_C909))
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        self.0.uniform()
    }
}

/// The pair force on i from j for separation `d` = r_i − r_j and angles θ_i, θ_j, with the
/// scene's `[force]` parameters; zero at and beyond the cutoff.
pub fn pair_force(scene: &Scene, d: [f64; 2], theta_i: f64, theta_j: f64) -> [f64; 2] {
    let f = &scene.force;
    let r2 = d[0] * d[0] + d[1] * d[1];
    let r = r2.sqrt();
    if r >= f.cutoff {
        return [0.0, 0.0];
    }
    let n = [d[0] / r, d[1] / r];
    let ei = [theta_i.cos(), theta_i.sin()];
    let ej = [theta_j.cos(), theta_j.sin()];
    let ci = ei[0] * n[0] + ei[1] * n[1];
    let cj = ej[0] * n[0] + ej[1] * n[1];
    let eij = ei[0] * ej[0] + ei[1] * ej[1];
    let a = f.diameter;
    let ar = a / r;
    let wca = if r < 2f64.powf(1.0 / 6.0) * a { 24.0 * f.epsilon / r * (2.0 * ar.powi(12) - ar.powi(6)) } else { 0.0 };
    let s = (1.0 - r2 / (f.cutoff * f.cutoff)).powi(2);
    let mag = wca + f.amplitude * ar * s * (1.0 + f.beta * (ci * ci + cj * cj - 1.0) + f.chi * eij);
    [mag * n[0], mag * n[1]]
}

/// Fills the pair and per-particle labels of `snapshot` with the law of the module docs.
pub fn label(scene: &Scene, snapshot: &mut Snapshot) {
    let n = snapshot.num_particles();
    let prop = scene.particles.friction * scene.particles.v0;
    let mut force: Vec<[f64; 2]> = snapshot.theta.iter().map(|t| [prop * t.cos(), prop * t.sin()]).collect();
    let mut pairs = Vec::with_capacity(snapshot.pairs.len());
    for (&[i, j], &d) in snapshot.pairs.iter().zip(&snapshot.r_ij) {
        let f = pair_force(scene, d, snapshot.theta[i as usize], snapshot.theta[j as usize]);
        force[i as usize][0] += f[0];
        force[i as usize][1] += f[1];
        force[j as usize][0] -= f[0];
        force[j as usize][1] -= f[1];
        pairs.push(f);
    }
    debug_assert_eq!(force.len(), n);
    snapshot.pair_force = Some(pairs);
    snapshot.force = Some(force);
}

/// A random labelled snapshot of `count` particles in a box of side `side`: positions
/// uniform with every pair at least `min_distance` apart (rejection sampling, giving up
/// on a particle after 10 000 tries and keeping the last candidate), angles uniform,
/// edges within the scene's cutoff.
pub fn snapshot(scene: &Scene, step: u64, count: usize, side: f64, min_distance: f64, seed: u64) -> Snapshot {
    let mut rng = SplitMix::new(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ step);
    let mut pos: Vec<[f64; 2]> = Vec::with_capacity(count);
    let md2 = min_distance * min_distance;
    // A coarse cell grid keeps the overlap check O(1) per candidate.
    let cell = min_distance.max(side / 256.0).max(1e-9);
    let cells = ((side / cell).floor() as usize).max(1);
    let cell = side / cells as f64;
    let mut grid: Vec<Vec<usize>> = vec![Vec::new(); cells * cells];
    let reach = (min_distance / cell).ceil() as isize;
    for _ in 0..count {
        let mut cand = [0.0, 0.0];
        for _ in 0..10_000 {
            cand = [rng.uniform() * side, rng.uniform() * side];
            let (cx, cy) = ((cand[0] / cell) as isize, (cand[1] / cell) as isize);
            let mut ok = true;
            'search: for dx in -reach..=reach {
                for dy in -reach..=reach {
                    let gx = (cx + dx).rem_euclid(cells as isize) as usize;
                    let gy = (cy + dy).rem_euclid(cells as isize) as usize;
                    for &k in &grid[gx * cells + gy] {
                        let d = crate::data::minimum_image(cand, pos[k], side);
                        if d[0] * d[0] + d[1] * d[1] < md2 {
                            ok = false;
                            break 'search;
                        }
                    }
                }
            }
            if ok {
                break;
            }
        }
        let (cx, cy) = (((cand[0] / cell) as usize).min(cells - 1), ((cand[1] / cell) as usize).min(cells - 1));
        grid[cx * cells + cy].push(pos.len());
        pos.push(cand);
    }
    let theta: Vec<f64> = (0..count).map(|_| (rng.uniform() * 2.0 - 1.0) * std::f64::consts::PI).collect();
    let mut s = Snapshot::from_positions(step, &pos, &theta, side, scene.force.cutoff);
    label(scene, &mut s);
    s
}
