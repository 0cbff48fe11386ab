//! The coarsest lattice that meets an accuracy target (`[fluid] target_error`): model no
//! more than the scene needs.
//!
//! Candidates are `nodes`, `nodes`/2, `nodes`/4, … down to 8 nodes per side. Each is
//! scored by the relative L2 error of u of a Taylor–Green vortex with the scene's
//! `flow_velocity` U and `flow_modes` m, its viscosity, time step, substeps, collision
//! operator and Mach limit, run for one viscous decay time 1/(2νk²) (k = 2πm/L, at most
//! [`MAX_STEPS`] lattice steps), against the analytic decay exp(−2νk²t). A candidate
//! whose τ is ≤ ½ or whose run trips the stability guard does not qualify. The choice is
//! the coarsest candidate at or below the target; if none qualifies the scene is refused
//! with every candidate's error in the message.

use std::f64::consts::TAU;

use shared::scene::{Collision, FluidConfig};

use crate::collision::Operator;
use crate::error::Result;
use crate::flows::{taylor_green, taylor_green_decay, taylor_green_error as taylor_green_error_of};
use crate::lattice::{Lattice, LatticeConfig};

/// Longest Taylor–Green run per candidate (lattice steps).
pub const MAX_STEPS: u64 = 20_000;
/// Coarsest candidate (nodes per side).
pub const MIN_NODES: usize = 8;

/// One candidate lattice and its Taylor–Green error (`None`: τ ≤ ½ or unstable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Nodes per side.
    pub nodes: usize,
    /// Its relaxation time.
    pub tau: f64,
    /// Relative L2 error of u after one decay time.
    pub error: Option<f64>,
}

/// The Taylor–Green error of `cfg` (at its `nodes`) in a box of side `side` with particle
/// time step `dt` (module docs); `None` when τ ≤ ½ or the run is unstable.
pub fn taylor_green_error(cfg: &FluidConfig, side: f64, dt: f64) -> Option<f64> {
    let units = cfg.units(side, dt);
    if units.tau.is_nan() || units.tau <= 0.5 {
        return None;
    }
    let n = cfg.nodes;
    let m = cfg.flow_modes.max(1);
    let k = TAU * m as f64 / side;
    let decay_time = 1.0 / (2.0 * cfg.viscosity * k * k);
    let steps = ((decay_time / units.dt).ceil() as u64).clamp(1, MAX_STEPS);
    let operator = match cfg.collision {
        Collision::Bgk => Operator::Bgk,
        Collision::Trt => Operator::Trt { magic: cfg.magic },
        Collision::Mrt => Operator::Mrt,
    };
    let lc = LatticeConfig { operator, max_mach: cfg.max_mach, ..LatticeConfig::new(n, units.tau) };
    let mut lattice = Lattice::<f64>::new(lc).ok()?;
    let u0 = units.velocity_to_lattice(cfg.flow_velocity);
    lattice.set_equilibrium(|ix, iy| taylor_green(n, m, u0, ix, iy));
    lattice.run(steps).ok()?;
    let d = taylor_green_decay(n, m, units.nu_lb, steps as f64);
    let err = taylor_green_error_of(&lattice.fields(), n, m, u0 * d);
    err.is_finite().then_some(err)
}

/// Every candidate of `cfg` (finest first).
pub fn candidates(cfg: &FluidConfig, side: f64, dt: f64) -> Vec<Candidate> {
    let mut out = Vec::new();
    let mut nodes = cfg.nodes;
    loop {
        let c = FluidConfig { nodes, ..cfg.clone() };
        out.push(Candidate { nodes, tau: c.units(side, dt).tau, error: taylor_green_error(&c, side, dt) });
        if nodes / 2 < MIN_NODES {
            break;
        }
        nodes /= 2;
    }
    out
}

/// `cfg` with `nodes` replaced by the coarsest candidate that meets `target_error`, and
/// the candidates scored; `cfg` unchanged (and no candidates) without a target.
pub fn resolve(cfg: &FluidConfig, side: f64, dt: f64) -> Result<(FluidConfig, Vec<Candidate>)> {
    let Some(target) = cfg.target_error else {
        return Ok((cfg.clone(), Vec::new()));
    };
    let all = candidates(cfg, side, dt);
    match all.iter().rev().find(|c| c.error.is_some_and(|e| e <= target)) {
        Some(c) => Ok((FluidConfig { nodes: c.nodes, ..cfg.clone() }, all)),
        None => {
            let tried: Vec<String> = all
                .iter()
                .map(|c| match c.error {
                    Some(e) => format!("{} nodes: {e:.3e}", c.nodes),
                    None => format!("{} nodes: unstable (tau {:.4})", c.nodes, c.tau),
                })
                .collect();
            Err(shared::Error::invalid(
                "fluid.target_error",
                target,
                format!("no lattice of at most {} nodes meets it ({})", cfg.nodes, tried.join(", ")),
            )
            .into())
        }
    }
}
