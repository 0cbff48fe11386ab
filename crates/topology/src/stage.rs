//! The pipeline stage: persistence of the ground-truth force networks.
//!
//! Reads `pairs` and `edges` from the run directory. Per step the graph has the scene's
//! `particles.count` nodes and the step's edges (edge id = row of the step within the
//! `edges` table, in file order); an edge's raw weight is ‖f_ij‖ from the `pairs` row with
//! the same (step, i, j), or 0 when the pair exerts no force (no such row); pairs rows
//! without an edge are not part of the graph and are counted in the summary. Weights are
//! min-max normalised per step (model.md §6) and the bars are written to `persistence` with
//! run label `ground_truth` (zero-length bars only if `topology.keep_zero_length`).

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use shared::Scene;
use shared::io::{commit_all, read_table, stage_table};
use shared::stage::{provenance, table_path};
use shared::tables::{EdgesTable, PairsTable, PersistenceTable};

use crate::error::{Error, Result};
use crate::io::push_bars;
use crate::loss::{LossConfig, loss_of_diagram, normalise};
use crate::persistence::{GraphRef, PersistenceOptions, persistence_batch};

/// Binary and xtask name.
pub const NAME: &str = "topology";
/// Tables read.
pub const INPUTS: &[&str] = &["pairs", "edges"];
/// Tables written.
pub const OUTPUTS: &[&str] = &["persistence"];
/// Run label of the bars written by this stage.
pub const RUN: &str = "ground_truth";

/// One step's edge columns: i, j and the raw weight ‖f_ij‖.
type StepColumns = (Vec<u32>, Vec<u32>, Vec<f64>);

/// Reads `pairs` and `edges` from `dir`, writes `persistence` atomically with provenance,
/// and returns a one-line summary.
pub fn run(scene: &Scene, dir: &Path) -> Result<String> {
    scene.validate()?;
    let inputs: Vec<_> = INPUTS.iter().map(|t| table_path(dir, t)).collect();
    let pairs: PairsTable = read_table(&inputs[0])?;
    let edges: EdgesTable = read_table(&inputs[1])?;

    let mut force = HashMap::with_capacity(pairs.step.len());
    for k in 0..pairs.step.len() {
        force.insert((pairs.step[k], pairs.i[k], pairs.j[k]), pairs.fx[k].hypot(pairs.fy[k]));
    }
    let mut steps: BTreeMap<u64, StepColumns> = BTreeMap::new();
    let mut matched = 0usize;
    for k in 0..edges.step.len() {
        let (s, i, j) = (edges.step[k], edges.i[k], edges.j[k]);
        let entry = steps.entry(s).or_default();
        let f = force.get(&(s, i, j)).copied();
        matched += f.is_some() as usize;
        entry.0.push(i);
        entry.1.push(j);
        entry.2.push(f.unwrap_or(0.0));
    }
    let nodes = scene.particles.count;
    let mut normalised = Vec::with_capacity(steps.len());
    for (&s, (_, _, raw)) in &steps {
        let mut w = Vec::new();
        normalise(raw, &mut w).map_err(|e| e.at_step(s))?;
        normalised.push(w);
    }
    let graphs: Vec<GraphRef<'_>> =
        steps.values().zip(&normalised).map(|((i, j, _), w)| GraphRef::new(nodes, i, j, w)).collect();
    let options = PersistenceOptions { keep_zero_length: scene.topology.keep_zero_length };
    let step_ids: Vec<u64> = steps.keys().copied().collect();
    let diagrams = persistence_batch(&graphs, &options).map_err(|e| match e {
        Error::InBatch { index, error } => error.at_step(step_ids[index]),
        e => e,
    })?;

    let config = LossConfig { epsilon: scene.topology.epsilon, ..LossConfig::default() };
    let mut table = PersistenceTable::default();
    let mut loss_sum = 0.0;
    let (mut h0, mut h1) = (0, 0);
    for (&s, d) in step_ids.iter().zip(&diagrams) {
        push_bars(&mut table, RUN, s, d);
        let (l0, l1, _) = loss_of_diagram(d, &config);
        loss_sum += l0 + l1;
        h0 += d.dim(0).count();
        h1 += d.dim(1).count();
    }
    let out = table_path(dir, OUTPUTS[0]);
    let input_refs: Vec<&Path> = inputs.iter().map(|p| p.as_path()).collect();
    let prov = provenance(NAME, env!("CARGO_PKG_VERSION"), scene, &input_refs)?;
    commit_all(vec![stage_table(&out, &table, &prov)?])?;
    let mean = if diagrams.is_empty() { 0.0 } else { loss_sum / diagrams.len() as f64 };
    Ok(format!(
        "{} steps, {h0} H0 and {h1} H1 bars, mean L_topo {mean:.6}; {} of {} pairs on edges",
        diagrams.len(),
        matched,
        pairs.step.len()
    ))
}
