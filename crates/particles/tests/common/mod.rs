//! Scenes shared by the integration tests.
#![allow(dead_code)]

use shared::Scene;

/// The shipped tiny scene (24 particles, 14 × 14 lattice).
pub fn tiny() -> Scene {
    Scene::from_toml_str(include_str!("../../../../data/scenes/tiny.toml"), "tiny.toml").unwrap()
}

/// `count` particles at density 1 with the default force law, `steps` steps, optional
/// fluid at dx = 0.5 with 10 particle steps per lattice step.
pub fn dense(count: usize, steps: u64, fluid: bool) -> Scene {
    let mut s = Scene { seed: 11, ..Default::default() };
    s.domain.side = (count as f64).sqrt();
    s.particles.count = count;
    s.time.steps = steps;
    s.record.start = 0;
    s.record.every = 10;
    if fluid {
        let nodes = (2.0 * s.domain.side).round() as usize;
        s.fluid = Some(shared::scene::FluidConfig { nodes, substeps: 10, ..Default::default() });
    }
    s.validate().unwrap();
    s
}
