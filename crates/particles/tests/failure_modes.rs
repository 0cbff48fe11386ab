//! Failure modes of the coupled simulation that the scene can trigger, each with the
//! message it must print (model.md §3, §10): τ ≤ ½ is refused, a lattice Mach number above
//! 0.1 warns (and the run goes on), the fluid guard stops a diverging lattice. (The
//! too-large particle time step is in `physics.rs`, the rollout instabilities in
//! `rollout.rs`.)

mod common;

use particles::run::{RunOptions, simulate};
use particles::{Error, Simulation};

#[test]
fn tau_at_one_half_is_refused_with_the_key_and_the_limit() {
    let mut scene = common::tiny();
    // ν so small that τ = 3ν dt/dx² + ½ rounds to exactly ½.
    scene.fluid.as_mut().unwrap().viscosity = 1e-30;
    let msg = match Simulation::new(&scene) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("tau = 1/2 was accepted"),
    };
    assert!(msg.contains("tau") && msg.contains("> 1/2"), "{msg}");
}

#[test]
fn a_lattice_mach_number_above_a_tenth_warns_once_and_the_run_goes_on() {
    let mut scene = common::tiny();
    scene.time.steps = 400;
    let fluid = scene.fluid.as_mut().unwrap();
    fluid.substeps = 50; // lattice step 0.05: u_lb = 0.1 u
    fluid.dipole_strength = 6.0;
    fluid.max_mach = 0.9;
    let out = simulate(&scene, &RunOptions::default(), &mut |_, _| {}).unwrap();
    assert_eq!(out.warnings.len(), 1, "{:?}", out.warnings);
    eprintln!("{}", out.warnings[0]);
    assert!(out.warnings[0].starts_with("lattice Mach 0."), "{}", out.warnings[0]);
    assert!(out.warnings[0].contains("exceeds 0.1 after") && out.warnings[0].contains("fluid.dipole_strength"));
    assert_eq!(out.steps_run, 400, "a warning does not stop the run");
    // The shipped scene stays below it.
    let out = simulate(&common::tiny(), &RunOptions::default(), &mut |_, _| {}).unwrap();
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
}

#[test]
fn a_diverging_lattice_stops_the_run_with_the_step_and_node() {
    let mut scene = common::tiny();
    scene.time.steps = 400;
    let fluid = scene.fluid.as_mut().unwrap();
    fluid.substeps = 50;
    fluid.dipole_strength = 40.0; // Mach above the default guard limit 0.3
    let e = simulate(&scene, &RunOptions::default(), &mut |_, _| {}).unwrap_err();
    assert!(matches!(e, Error::Lbm(_)), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("step") && msg.contains("node"), "{msg}");
}

#[test]
fn a_target_error_picks_the_coarsest_lattice_that_meets_it() {
    let mut scene = shared::Scene::from_toml_str(include_str!("../../../data/scenes/paper.toml"), "paper").unwrap();
    let base = scene.fluid.clone().unwrap();
    let all = lbm::resolution::candidates(&base, scene.domain.side, scene.time.dt);
    let nodes: Vec<usize> = all.iter().map(|c| c.nodes).collect();
    assert_eq!(nodes, [40, 20, 10]);
    let errors: Vec<f64> = all.iter().map(|c| c.error.unwrap()).collect();
    eprintln!("Taylor-Green error by nodes {nodes:?}: {errors:?}");
    // Finer is more accurate.
    assert!(errors[0] < errors[1] && errors[1] < errors[2], "{errors:?}");
    // A target between the 20- and 10-node errors picks 20 nodes, and the simulation uses it.
    let target = (errors[1] * errors[2]).sqrt();
    scene.fluid.as_mut().unwrap().target_error = Some(target);
    scene.time.steps = 2;
    scene.record.start = 0;
    scene.record.every = 1;
    let out = particles::run::simulate(&scene, &Default::default(), &mut |_, _| {}).unwrap();
    assert_eq!(out.lattice_nodes, 20 * 20);
    // A target no lattice meets is refused, naming the key and every candidate's error.
    scene.fluid.as_mut().unwrap().target_error = Some(errors[0] / 10.0);
    let e = particles::run::simulate(&scene, &Default::default(), &mut |_, _| {}).unwrap_err().to_string();
    assert!(e.contains("fluid.target_error") && e.contains("40 nodes"), "{e}");
}
