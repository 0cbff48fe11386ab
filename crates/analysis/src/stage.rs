//! The `analysis` pipeline stage: `particles`, `pairs`, `edges` → `descriptors`,
//! `node_metrics`, `edge_metrics`, labelled run `ground_truth`.
//!
//! Per recorded step the graph has one node per particle (ids exactly 0..N, so isolated
//! particles are nodes), the edges of the `edges` table, weights ‖f_ij‖ from the `pairs`
//! table (an edge without a pair row is an error), lengths √r2, and for the alignment
//! descriptor θ from `particles` and Σ_j f_ij from `pairs` (f on i, −f on j).
//!
//! The scene sets the seed (Louvain, and the shortest-path sources) and
//! `topology.path_sources`: a step with more particles than that has its mean shortest
//! path, closeness and betweenness estimated from that many sampled BFS sources
//! ([`crate::paths`]); the columns are the same either way.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use shared::io::{commit_all, read_table, stage_table};
use shared::stage::table_path;
use shared::tables::{DescriptorsTable, EdgeMetricsTable, EdgesTable, NodeMetricsTable, PairsTable, ParticlesTable};

use crate::descriptors::{Analysis, AnalysisConfig, NodeData, analyse};
use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::summary::{Summary, summarize};

/// Stage name (binary and xtask subcommand).
pub const NAME: &str = "analysis";
/// Tables read from the run directory.
pub const INPUTS: &[&str] = &["particles", "pairs", "edges"];
/// Tables written.
pub const OUTPUTS: &[&str] = &["descriptors", "node_metrics", "edge_metrics"];
/// Run label of the ground-truth force network.
pub const RUN_LABEL: &str = "ground_truth";

/// One step's graph and node data, assembled from the tables.
#[derive(Debug, Clone)]
pub struct StepGraph {
    /// Recorded step.
    pub step: u64,
    /// The graph, weights ‖f_ij‖.
    pub graph: Graph,
    /// Edge lengths √r2, aligned with the graph's edges.
    pub dist: Vec<f64>,
    /// θ per particle.
    pub theta: Vec<f64>,
    /// Σ_j f_ij per particle.
    pub force: Vec<[f64; 2]>,
}

fn rows_by_step(steps: &[u64]) -> BTreeMap<u64, Vec<usize>> {
    let mut map: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
    for (r, &s) in steps.iter().enumerate() {
        map.entry(s).or_default().push(r);
    }
    map
}

/// Builds every step's graph from the three tables (paths only name files in errors).
pub fn assemble(
    particles: &ParticlesTable,
    pairs: &PairsTable,
    edges: &EdgesTable,
    paths: [&Path; 3],
) -> Result<Vec<StepGraph>> {
    let [ppath, qpath, epath] = paths.map(Path::to_path_buf);
    let by_particles = rows_by_step(&particles.step);
    let mut by_pairs = rows_by_step(&pairs.step);
    let mut by_edges = rows_by_step(&edges.step);
    let mut out = Vec::with_capacity(by_particles.len());
    for (&step, rows) in &by_particles {
        let n = rows.len();
        let mut theta = vec![f64::NAN; n];
        for &r in rows {
            let id = particles.id[r];
            if id as usize >= n || !theta[id as usize].is_nan() {
                return Err(Error::ParticleIds { path: ppath.clone(), step, id, nodes: n });
            }
            theta[id as usize] = particles.theta[r];
        }
        let check = |path: &PathBuf, id: u32| {
            if id as usize >= n {
                Err(Error::UnknownParticle { path: path.clone(), step, id, nodes: n })
            } else {
                Ok(())
            }
        };
        let mut force = vec![[0.0f64; 2]; n];
        let mut magnitude: HashMap<(u32, u32), f64> = HashMap::new();
        for r in by_pairs.remove(&step).unwrap_or_default() {
            let (i, j, fx, fy) = (pairs.i[r], pairs.j[r], pairs.fx[r], pairs.fy[r]);
            check(&qpath, i)?;
            check(&qpath, j)?;
            force[i as usize][0] += fx;
            force[i as usize][1] += fy;
            force[j as usize][0] -= fx;
            force[j as usize][1] -= fy;
            magnitude.insert((i.min(j), i.max(j)), fx.hypot(fy));
        }
        let erows = by_edges.remove(&step).unwrap_or_default();
        let mut list = Vec::with_capacity(erows.len());
        let mut weights = Vec::with_capacity(erows.len());
        let mut dist = Vec::with_capacity(erows.len());
        for r in erows {
            let (i, j) = (edges.i[r], edges.j[r]);
            check(&epath, i)?;
            check(&epath, j)?;
            let w = *magnitude.get(&(i.min(j), i.max(j))).ok_or(Error::MissingPairForce {
                path: qpath.clone(),
                step,
                i,
                j,
            })?;
            list.push((i, j));
            weights.push(w);
            dist.push(edges.r2[r].sqrt());
        }
        let graph = Graph::new(n, &list, Some(&weights))?;
        out.push(StepGraph { step, graph, dist, theta, force });
    }
    // Edges at a step with no particles.
    if let Some((&step, rows)) = by_edges.iter().next() {
        return Err(Error::UnknownParticle { path: epath, step, id: edges.i[rows[0]], nodes: 0 });
    }
    Ok(out)
}

/// The three output tables.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outputs {
    /// `descriptors`.
    pub descriptors: DescriptorsTable,
    /// `node_metrics`.
    pub node_metrics: NodeMetricsTable,
    /// `edge_metrics`.
    pub edge_metrics: EdgeMetricsTable,
}

/// Appends one step's analysis to the output tables.
pub fn push_step(out: &mut Outputs, run: &str, step: u64, g: &Graph, a: &Analysis) {
    let d = &a.descriptors;
    let t = &mut out.descriptors;
    t.run.push(run.to_string());
    t.step.push(step);
    t.nodes.push(d.nodes as u64);
    t.edges.push(d.edges as u64);
    t.mean_degree.push(d.mean_degree);
    t.median_degree.push(d.median_degree);
    t.avg_clustering.push(d.avg_clustering);
    t.avg_clustering_weighted.push(d.avg_clustering_weighted);
    t.assortativity.push(d.assortativity);
    t.spectral_gap.push(d.spectral_gap);
    t.spectral_gap_weighted.push(d.spectral_gap_weighted);
    t.algebraic_connectivity.push(d.algebraic_connectivity);
    t.modularity.push(d.modularity);
    t.modularity_std.push(d.modularity_std);
    t.modularity_unweighted.push(d.modularity_unweighted);
    t.modularity_unweighted_std.push(d.modularity_unweighted_std);
    t.force_alignment_variance.push(d.force_alignment_variance);
    t.interaction_strength.push(d.interaction_strength);
    t.avg_edge_distance.push(d.avg_edge_distance);
    t.distance_variance.push(d.distance_variance);
    t.triangles.push(d.triangles as f64);
    t.avg_shortest_path.push(d.avg_shortest_path);
    t.connected.push(d.connected);
    t.components.push(d.components as u64);
    t.largest_component.push(d.largest_component as u64);
    t.rich_club.push(d.rich_club);
    let nm = &a.nodes;
    let t = &mut out.node_metrics;
    for v in 0..nm.degree.len() {
        t.run.push(run.to_string());
        t.step.push(step);
        t.id.push(v as u32);
        t.degree.push(nm.degree[v] as u64);
        t.clustering.push(nm.clustering[v]);
        t.closeness.push(nm.closeness[v]);
        t.betweenness.push(nm.betweenness[v]);
        t.eigenvector.push(nm.eigenvector[v]);
        t.katz.push(nm.katz[v]);
    }
    let t = &mut out.edge_metrics;
    for (&(i, j), &k) in g.edges().iter().zip(&a.ricci) {
        t.run.push(run.to_string());
        t.step.push(step);
        t.i.push(i);
        t.j.push(j);
        t.ricci.push(k);
    }
}

/// Analyses every step (in parallel across steps, collected in step order) and calls
/// `tick` once per finished step.
pub fn analyse_steps(
    steps: &[StepGraph],
    run: &str,
    cfg: &AnalysisConfig,
    tick: &(dyn Fn() + Sync),
) -> Result<Outputs> {
    let results: Vec<Result<Analysis>> = steps
        .par_iter()
        .with_max_len(1)
        .map(|s| {
            let nodes = NodeData { theta: &s.theta, force: &s.force };
            let r = analyse(&s.graph, Some(&s.dist), Some(nodes), cfg);
            tick();
            r
        })
        .collect();
    let mut out = Outputs::default();
    for (s, r) in steps.iter().zip(results) {
        push_step(&mut out, run, s.step, &s.graph, &r?);
    }
    Ok(out)
}

/// Reads the inputs from `dir`, analyses every step, writes the outputs atomically
/// (all three staged before any is renamed), and returns the summary over steps.
pub fn run_with(
    scene: &shared::Scene,
    dir: &Path,
    cfg: &AnalysisConfig,
    on_steps: &dyn Fn(usize),
    tick: &(dyn Fn() + Sync),
) -> Result<Summary> {
    let inputs: Vec<PathBuf> = INPUTS.iter().map(|t| table_path(dir, t)).collect();
    let particles: ParticlesTable = read_table(&inputs[0])?;
    let pairs: PairsTable = read_table(&inputs[1])?;
    let edges: EdgesTable = read_table(&inputs[2])?;
    let steps = assemble(&particles, &pairs, &edges, [&inputs[0], &inputs[1], &inputs[2]])?;
    on_steps(steps.len());
    let out = analyse_steps(&steps, RUN_LABEL, cfg, tick)?;
    let refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let prov = shared::stage::provenance(NAME, env!("CARGO_PKG_VERSION"), scene, &refs)?;
    let staged = vec![
        stage_table(&table_path(dir, OUTPUTS[0]), &out.descriptors, &prov)?,
        stage_table(&table_path(dir, OUTPUTS[1]), &out.node_metrics, &prov)?,
        stage_table(&table_path(dir, OUTPUTS[2]), &out.edge_metrics, &prov)?,
    ];
    commit_all(staged)?;
    Ok(summarize(&out.descriptors))
}

/// The stage's settings for `scene`: the defaults with the scene's seed and its
/// `topology.path_sources` source limit.
pub fn config(scene: &shared::Scene) -> AnalysisConfig {
    AnalysisConfig { seed: scene.seed, path_sources: scene.topology.path_sources, ..AnalysisConfig::default() }
}

/// The stage contract: [`config`] of the scene; returns a one-line summary. When the
/// first step finishes, the stage's time is estimated from it (steps run in parallel, one
/// per thread) and printed on stderr if it exceeds a minute.
pub fn run(scene: &shared::Scene, dir: &Path) -> Result<String> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let cfg = config(scene);
    let started = std::time::Instant::now();
    let steps = AtomicUsize::new(0);
    let first = AtomicBool::new(true);
    let tick = || {
        if first.swap(false, Ordering::Relaxed) {
            let n = steps.load(Ordering::Relaxed).max(1);
            let rounds = n.div_ceil(rayon::current_num_threads().clamp(1, n));
            let step = started.elapsed().as_secs_f64();
            if step * rounds as f64 > 60.0 {
                eprintln!(
                    "analysis: about {} ({:.1} s until the first of {n} steps, {rounds} round(s) of parallel steps)",
                    shared::cli::duration(step * rounds as f64),
                    step
                );
            }
        }
    };
    let s = run_with(scene, dir, &cfg, &|n| steps.store(n, Ordering::Relaxed), &tick)?;
    Ok(s.one_line())
}
