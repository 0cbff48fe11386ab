//! The sweep plan: how many of each knob ([`Settings`]) and the order the families run
//! in ([`sweep`]).

use anyhow::Result;
use shared::Scene;

use super::{
    ParetoPoint, StericRow, mark_fronts, steric_map, sweep_learning, sweep_scene_lattice, sweep_taylor_green,
    sweep_time_step,
};

/// Sweep sizes.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Taylor–Green resolutions.
    pub taylor_green: Vec<usize>,
    /// Multiples of the scene's nodes per side.
    pub lattice_factors: Vec<f64>,
    /// Particle steps of each scene-lattice run.
    pub lattice_steps: u64,
    /// Multiples of the scene's dt.
    pub dt_factors: Vec<f64>,
    /// The reference multiple.
    pub dt_reference: f64,
    /// Time-step horizon (time units).
    pub horizon: f64,
    /// Steric map: multiples of the scene's diameter.
    pub diameter_factors: Vec<f64>,
    /// Steric map: time steps.
    pub map_dts: Vec<f64>,
    /// Steric map: time units per run.
    pub map_horizon: f64,
    /// Epochs of each learned-model run (0 leaves the learning families out).
    pub learning_epochs: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            taylor_green: vec![16, 32, 64, 128, 256],
            lattice_factors: vec![0.5, 1.0, 2.0, 4.0],
            lattice_steps: 2000,
            dt_factors: vec![4.0, 2.0, 1.0, 0.5, 0.25, 0.125],
            dt_reference: 1.0 / 16.0,
            horizon: 1.0,
            diameter_factors: vec![0.6, 0.8, 1.0, 1.2, 1.4],
            map_dts: vec![1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2],
            map_horizon: 1.0,
            learning_epochs: 20,
        }
    }
}

/// Every sweep of `scene` (points with fronts marked) and the steric map.
pub fn sweep(scene: &Scene, settings: &Settings) -> Result<(Vec<ParetoPoint>, Vec<StericRow>)> {
    let mut points = Vec::new();
    eprintln!("pareto: lattice resolution x precision (Taylor-Green)");
    points.extend(sweep_taylor_green(&settings.taylor_green)?);
    eprintln!("pareto: scene lattice ({} particle steps per run)", settings.lattice_steps);
    points.extend(sweep_scene_lattice(scene, &settings.lattice_factors, settings.lattice_steps)?);
    eprintln!("pareto: particle time step (horizon {} time units, no fluid, no noise)", settings.horizon);
    points.extend(sweep_time_step(scene, &settings.dt_factors, settings.dt_reference, settings.horizon)?);
    if settings.learning_epochs > 0 {
        eprintln!("pareto: learned models ({} epochs per run)", settings.learning_epochs);
        points.extend(sweep_learning(scene, settings.learning_epochs)?);
    }
    mark_fronts(&mut points);
    eprintln!("pareto: steric map ({} time units per run)", settings.map_horizon);
    let diameters: Vec<f64> = settings.diameter_factors.iter().map(|f| f * scene.force.diameter).collect();
    let steric = steric_map(scene, &diameters, &settings.map_dts, settings.map_horizon)?;
    Ok((points, steric))
}
