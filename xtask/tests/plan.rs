//! The component plan says what a scene runs and why, and the skipped components are
//! really not constructed: no lattice without `[fluid]` (and zero stress samples), no
//! neighbour search for a zero pair law.

use particles::Simulation;
use shared::Scene;
use xtask::plan::{component_plan, names};

fn paper() -> Scene {
    Scene::embedded_default()
}

#[test]
fn the_paper_scene_runs_everything() {
    let plan = component_plan(&paper()).unwrap();
    assert!(plan.components.iter().all(|c| c.runs), "{:#?}", plan.lines());
    let lattice = plan.get(names::LATTICE).unwrap();
    assert!(lattice.why.contains("nodes = 40 (1600 nodes"), "{}", lattice.why);
    let search = plan.get(names::NEIGHBOURS).unwrap();
    assert!(search.why.starts_with("graph.method = auto -> cell list"), "{}", search.why);
    assert!(search.why.contains("mean degree 28.3"), "{}", search.why);
    assert_eq!(plan.lines().len(), plan.components.len());
}

#[test]
fn without_fluid_no_lattice_is_built_and_the_stress_inputs_are_zero() {
    let mut scene = paper();
    scene.fluid = None;
    scene.time.steps = 20;
    scene.record.start = 0;
    let plan = component_plan(&scene).unwrap();
    for name in [names::LATTICE, names::TRACTION, names::VORTICITY, names::STRESS_INPUTS] {
        let c = plan.get(name).unwrap();
        assert!(!c.runs, "{name}: {}", c.why);
    }
    assert!(plan.get(names::LATTICE).unwrap().why.starts_with("no [fluid] table"));
    let mut sim = Simulation::new(&scene).unwrap();
    assert!(sim.fluid.is_none(), "a lattice was constructed");
    for _ in 0..20 {
        sim.step().unwrap();
        let e = &sim.eval;
        assert!(e.sigma.iter().chain(&e.u).flatten().chain(&e.omega).all(|v| *v == 0.0));
        assert!(e.f_hyd.iter().flatten().all(|v| *v == 0.0));
    }
}

#[test]
fn learning_and_topology_switches_and_a_zero_pair_law() {
    let mut scene = paper();
    scene.learning.lambda_topo = shared::scene::LambdaTopo::Fixed(0.0);
    scene.topology.analyse = false;
    scene.force.epsilon = 0.0;
    scene.force.amplitude = 0.0;
    scene.fluid = None;
    let plan = component_plan(&scene).unwrap();
    let c = plan.get(names::PERSISTENCE_TRAINING).unwrap();
    assert!(!c.runs && c.why == "learning.lambda_topo = 0", "{}", c.why);
    let c = plan.get(names::TOPOLOGY_ANALYSIS).unwrap();
    assert!(!c.runs && c.why == "topology.analyse = false", "{}", c.why);
    let c = plan.get(names::NEIGHBOURS).unwrap();
    assert!(!c.runs && c.why.contains("no search"), "{}", c.why);
    let mut sim = Simulation::new(&scene).unwrap();
    sim.step().unwrap();
    assert!(sim.pairs().is_empty(), "a zero pair law ran a neighbour search");
    // An explicit method is reported as set by the scene.
    let mut scene = paper();
    scene.graph.method = shared::scene::NeighbourMethod::Kdtree;
    let c = component_plan(&scene).unwrap().get(names::NEIGHBOURS).unwrap().clone();
    assert!(c.why.starts_with("graph.method = k-d tree -> k-d tree (set by graph.method)"), "{}", c.why);
}

#[test]
fn shortest_paths_are_exact_up_to_path_sources_and_sampled_above() {
    let plan = component_plan(&paper()).unwrap();
    let c = plan.get(names::SHORTEST_PATHS).unwrap();
    assert!(c.runs);
    assert_eq!(c.why, "exact (every node a source; N = 100 <= topology.path_sources = 2000)");
    let mut scene = paper();
    scene.particles.count = 100_000;
    let c = component_plan(&scene).unwrap().get(names::SHORTEST_PATHS).unwrap().clone();
    assert!(c.runs && c.why.starts_with("sampled: 2000 of 100000 sources"), "{}", c.why);
    assert!(c.why.ends_with("topology.path_sources = 2000"), "{}", c.why);
    // The boundary is inclusive, as in the analysis stage.
    scene.topology.path_sources = 100_000;
    let c = component_plan(&scene).unwrap().get(names::SHORTEST_PATHS).unwrap().clone();
    assert!(c.why.starts_with("exact"), "{}", c.why);
}

#[test]
fn the_large_scene_transfers_the_paper_model_and_says_so() {
    let large = Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../data/scenes/large.toml")).unwrap();
    assert_eq!(large.learning.transfer_from.as_deref(), Some("paper"));
    let plan = component_plan(&large).unwrap();
    let training = plan.get(names::TRAINING).unwrap();
    assert!(!training.runs && training.why.starts_with("learning.transfer_from = \"paper\""), "{}", training.why);
    for name in [names::STRESS_INPUTS, names::PERSISTENCE_TRAINING] {
        let c = plan.get(name).unwrap();
        assert!(!c.runs && c.why.contains("learning.transfer_from"), "{name}: {}", c.why);
    }
    // Trained on instead, its snapshots (about 2.8 million directed edges) go in tiles.
    let mut own = large.clone();
    own.learning.transfer_from = None;
    let training = component_plan(&own).unwrap().get(names::TRAINING).unwrap().clone();
    assert!(training.runs && training.why.contains("spatial tiles"), "{}", training.why);
    let paper = component_plan(&paper()).unwrap().get(names::TRAINING).unwrap().clone();
    assert!(paper.runs && paper.why.contains("whole snapshots"), "{}", paper.why);
}
