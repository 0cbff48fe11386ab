//! "Model no more than a scene needs" (model.md §2): which components a scene runs, which it
//! skips, and why, as a list the run report can print.
//!
//! [`component_plan`] reads only the scene (nothing is built), so the report can list the
//! plan before anything runs. The rules are the ones the stages apply:
//!
//! * lattice-Boltzmann fluid: only with a `[fluid]` table (`particles::Simulation` builds
//!   no lattice otherwise and samples u = σ = ω = 0; tested in `tests/plan.rs`);
//! * stress inputs to the refinement, hydrodynamic traction, vorticity rotation: only with
//!   a fluid (and κ ≠ 0, `vorticity_rotation = true`);
//! * neighbour search in `simulate`: skipped when the pair law is identically zero
//!   (ε = 0 and A = 0); the method is `graph.method`, with `auto` resolved by the graph
//!   crate's measured rule ([`graph::NeighbourSearch::auto_method`]);
//! * training: not with `learning.transfer_from` (another run's model predicts); tiles when
//!   a snapshot's expected directed edges exceed `learning.max_edges_per_batch`;
//! * persistence in training: only when `learning.lambda_topo > 0` and training;
//! * topology analysis of the predicted networks: only when `topology.analyse = true`.

use graph::{Method, NeighbourSearch, Periodic};
use serde::Serialize;
use shared::Scene;

/// One component of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Component {
    /// What it is.
    pub name: &'static str,
    /// Whether the scene runs it.
    pub runs: bool,
    /// Why (the scene keys that decide it, with their values).
    pub why: String,
}

/// Every component of a scene, in pipeline order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComponentPlan {
    /// The scene's name.
    pub scene: String,
    /// The components.
    pub components: Vec<Component>,
}

impl ComponentPlan {
    /// The component called `name`, if any.
    pub fn get(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }

    /// One line per component: `ran|skipped  name: why`.
    pub fn lines(&self) -> Vec<String> {
        self.components
            .iter()
            .map(|c| format!("{:<7} {}: {}", if c.runs { "runs" } else { "skipped" }, c.name, c.why))
            .collect()
    }
}

/// Component names, for [`ComponentPlan::get`].
pub mod names {
    /// The D2Q9 lattice.
    pub const LATTICE: &str = "lattice-Boltzmann fluid";
    /// κ σ(r_i)·e_i.
    pub const TRACTION: &str = "hydrodynamic traction";
    /// Rotation by half the vorticity.
    pub const VORTICITY: &str = "vorticity rotation";
    /// The neighbour search of the simulator.
    pub const NEIGHBOURS: &str = "neighbour search";
    /// Training the learning stage's models on this scene (or transferring one).
    pub const TRAINING: &str = "training on this scene";
    /// σxx, σxy as inputs of the physics-informed refinement.
    pub const STRESS_INPUTS: &str = "stress inputs to the refinement";
    /// L_topo during training.
    pub const PERSISTENCE_TRAINING: &str = "persistence in training";
    /// Persistence diagrams of the predicted networks.
    pub const TOPOLOGY_ANALYSIS: &str = "topology analysis";
    /// Mean shortest path, closeness and betweenness of the analysis stage.
    pub const SHORTEST_PATHS: &str = "shortest-path descriptors";
}

fn method_name(m: Method) -> &'static str {
    match m {
        Method::Auto => "auto",
        Method::Cells => "cell list",
        Method::Kdtree => "k-d tree",
        Method::Brute => "all pairs",
    }
}

/// The plan of `scene` (see the module docs). Errors only for a scene whose box and
/// cutoff the neighbour search refuses.
pub fn component_plan(scene: &Scene) -> anyhow::Result<ComponentPlan> {
    let mut c = Vec::new();
    let fluid = scene.fluid.as_ref();
    c.push(Component {
        name: names::LATTICE,
        runs: fluid.is_some(),
        why: match (fluid, scene.lattice_units()) {
            (Some(f), Some(_)) if f.target_error.is_some() => {
                let (r, tried) = lbm::resolution::resolve(f, scene.domain.side, scene.time.dt)?;
                let u = r.units(scene.domain.side, scene.time.dt);
                let scored: Vec<String> = tried
                    .iter()
                    .map(|c| format!("{}: {}", c.nodes, c.error.map_or("unstable".to_string(), |e| format!("{e:.2e}"))))
                    .collect();
                format!(
                    "{n} nodes per side, the coarsest meeting [fluid] target_error = {t} (Taylor-Green error by nodes: {s}); \
                     dx = {dx}, tau = {tau:.4}",
                    n = r.nodes,
                    t = f.target_error.unwrap_or(f64::NAN),
                    s = scored.join(", "),
                    dx = u.dx,
                    tau = u.tau
                )
            }
            (Some(f), Some(u)) => format!(
                "[fluid] nodes = {n} ({nodes} nodes, dx = {dx}, tau = {tau:.4}, {s} particle step(s) per lattice step)",
                n = f.nodes,
                nodes = f.nodes * f.nodes,
                dx = u.dx,
                tau = u.tau,
                s = f.substeps
            ),
            _ => "no [fluid] table: no lattice is built; u = sigma = omega = 0".to_string(),
        },
    });
    let kappa = fluid.map_or(0.0, |f| f.traction);
    c.push(Component {
        name: names::TRACTION,
        runs: fluid.is_some() && kappa != 0.0,
        why: match fluid {
            None => "no fluid".to_string(),
            Some(_) => format!("fluid.traction = {kappa}"),
        },
    });
    c.push(Component {
        name: names::VORTICITY,
        runs: fluid.is_some_and(|f| f.vorticity_rotation),
        why: match fluid {
            None => "no fluid".to_string(),
            Some(f) => format!("fluid.vorticity_rotation = {}", f.vorticity_rotation),
        },
    });
    let f = &scene.force;
    let zero_law = f.epsilon == 0.0 && f.amplitude == 0.0;
    let space = Periodic::new(scene.domain.side)?;
    let search = NeighbourSearch::new(space, f.cutoff, 0, scene.graph.method)?;
    let n = scene.particles.count;
    let resolved = match scene.graph.method {
        Method::Auto => search.auto_method(n),
        m => m,
    };
    let density = n as f64 / (scene.domain.side * scene.domain.side);
    let degree = density * std::f64::consts::PI * f.cutoff * f.cutoff;
    let cells = (scene.domain.side / f.cutoff).floor() as usize;
    c.push(Component {
        name: names::NEIGHBOURS,
        runs: !zero_law,
        why: if zero_law {
            "force.epsilon = 0 and force.amplitude = 0: the pair law is zero, no search".to_string()
        } else {
            let rule = if scene.graph.method == Method::Auto {
                " (auto: the graph crate measured the cell list fastest at every size and density)"
            } else {
                " (set by graph.method)"
            };
            format!(
                "graph.method = {} -> {}{rule}; density {density:.3}, expected mean degree {degree:.1}, {cells}x{cells} cells of width >= cutoff {}",
                method_name(scene.graph.method),
                method_name(resolved),
                f.cutoff
            )
        },
    });
    let l = &scene.learning;
    let transfer = l.transfer_from.as_deref();
    let edges = n as f64 * degree;
    c.push(Component {
        name: names::TRAINING,
        runs: transfer.is_none(),
        why: match transfer {
            Some(from) => format!(
                "learning.transfer_from = \"{from}\": that model (a scene's EGNN, <out>/../<scene>/pinn/egnn, trained \
                 there first when missing) predicts this scene's forces; nothing is trained here"
            ),
            None => format!(
                "the EGNN (learning.epochs = {}, patience {}), its continuation and the full model \
                 (learning.finetune_epochs = {} each); expected {edges:.0} directed edges per snapshot, {}",
                l.epochs,
                l.patience,
                l.finetune_epochs,
                if edges > l.max_edges_per_batch as f64 {
                    format!(
                        "so snapshots train in spatial tiles (learning.max_edges_per_batch = {})",
                        l.max_edges_per_batch
                    )
                } else {
                    format!("whole snapshots (learning.max_edges_per_batch = {})", l.max_edges_per_batch)
                }
            ),
        },
    });
    c.push(Component {
        name: names::STRESS_INPUTS,
        runs: fluid.is_some() && transfer.is_none(),
        why: if transfer.is_some() {
            "nothing is trained here (learning.transfer_from)".to_string()
        } else if fluid.is_some() {
            "sigma_xx, sigma_xy sampled at each particle from the fluid".to_string()
        } else {
            "no fluid: the stress inputs would be identically zero".to_string()
        },
    });
    let lambda = scene.learning.lambda_topo;
    let grid = &scene.learning.lambda_grid;
    c.push(Component {
        name: names::PERSISTENCE_TRAINING,
        runs: transfer.is_none() && lambda.fixed().map_or(grid.iter().any(|&l| l > 0.0), |l| l > 0.0),
        why: match (transfer, lambda.fixed()) {
            (Some(_), _) => "nothing is trained here (learning.transfer_from)".to_string(),
            (None, Some(l)) => format!("learning.lambda_topo = {l}"),
            (None, None) => format!("learning.lambda_topo = \"auto\" over {grid:?}"),
        },
    });
    c.push(Component {
        name: names::TOPOLOGY_ANALYSIS,
        runs: scene.topology.analyse,
        why: format!("topology.analyse = {}", scene.topology.analyse),
    });
    let sources = scene.topology.path_sources;
    c.push(Component {
        name: names::SHORTEST_PATHS,
        runs: true,
        why: if n <= sources {
            format!("exact (every node a source; N = {n} <= topology.path_sources = {sources})")
        } else {
            format!(
                "sampled: {sources} of {n} sources (Brandes-Pich betweenness, sampled closeness and mean path), \
                 topology.path_sources = {sources}"
            )
        },
    });
    Ok(ComponentPlan { scene: scene.name.clone(), components: c })
}
