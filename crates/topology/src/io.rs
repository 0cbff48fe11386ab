//! Edge lists in (CSV or Parquet) and the `persistence` table out.
//!
//! An edge list has columns `i, j, w` (integers, integers, numbers), optionally `step`
//! (integer; absent means one graph at step 0) and `nodes` (the node count, constant
//! within a step). Extra columns are ignored. Edge ids are rows within a step, in file
//! order. Without a `nodes` column or an explicit count, a step has max(i, j) + 1 nodes.

use std::collections::BTreeMap;
use std::path::Path;

use shared::columns::{f64_column, read_batches, u64_column};
use shared::tables::PersistenceTable;

use crate::error::{Error, Result};
use crate::persistence::{Diagram, GraphRef};

/// The edges of one step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepGraph {
    /// Step number.
    pub step: u64,
    /// Node count.
    pub nodes: usize,
    /// First ends.
    pub i: Vec<u32>,
    /// Second ends.
    pub j: Vec<u32>,
    /// Weights.
    pub w: Vec<f64>,
}

impl StepGraph {
    /// The step's graph as a [`GraphRef`].
    pub fn as_ref(&self) -> GraphRef<'_> {
        GraphRef::new(self.nodes, &self.i, &self.j, &self.w)
    }
}

/// Reads an edge list (`.parquet`/`.pq` as Parquet, anything else as CSV with a header)
/// into graphs by increasing step. `nodes` overrides the node count of every step.
pub fn read_edge_list(path: &Path, nodes: Option<usize>) -> Result<Vec<StepGraph>> {
    let batches = read_batches(path)?;
    let mut steps: BTreeMap<u64, (StepGraph, Option<u64>)> = BTreeMap::new();
    for batch in &batches {
        let i = checked(u64_column(batch, "i"), path, "i")?.ok_or_else(|| missing(path, "i"))?;
        let j = checked(u64_column(batch, "j"), path, "j")?.ok_or_else(|| missing(path, "j"))?;
        let w = checked(f64_column(batch, "w"), path, "w")?.ok_or_else(|| missing(path, "w"))?;
        let step = checked(u64_column(batch, "step"), path, "step")?;
        let count = checked(u64_column(batch, "nodes"), path, "nodes")?;
        for k in 0..batch.num_rows() {
            let s = step.as_ref().map_or(0, |c| c.value(k));
            let (g, n) = steps.entry(s).or_insert_with(|| (StepGraph { step: s, ..Default::default() }, None));
            for (col, v) in [("i", i.value(k)), ("j", j.value(k))] {
                if v >= u32::MAX as u64 {
                    return Err(bad(path, col, format!("node id {v} at step {s} exceeds {}", u32::MAX - 1)));
                }
            }
            if let Some(c) = &count {
                let c = c.value(k);
                match *n {
                    Some(prev) if prev != c => {
                        return Err(bad(path, "nodes", format!("step {s} has node counts {prev} and {c}")));
                    }
                    _ => *n = Some(c),
                }
            }
            g.i.push(i.value(k) as u32);
            g.j.push(j.value(k) as u32);
            g.w.push(w.value(k));
        }
    }
    if steps.is_empty() {
        return Err(Error::Input {
            path: path.into(),
            column: "i".into(),
            problem: "the edge list has no rows".into(),
        });
    }
    let several = steps.len() > 1;
    let mut graphs = Vec::with_capacity(steps.len());
    let mut largest: Option<(usize, String)> = None;
    for (mut g, n) in steps.into_values() {
        let max_id = g.i.iter().chain(&g.j).copied().max().map_or(0, |m| m as usize + 1);
        let at = if several { format!(" at step {}", g.step) } else { String::new() };
        let (count, cause) = match (nodes, n) {
            (Some(k), _) => (k, format!("--nodes {k}")),
            (None, Some(c)) => (usize::try_from(c).unwrap_or(usize::MAX), format!("column `nodes` = {c}{at}")),
            (None, None) => (max_id, format!("node id {}{at}", max_id.saturating_sub(1))),
        };
        g.nodes = count;
        if largest.as_ref().is_none_or(|(k, _)| count > *k) {
            largest = Some((count, cause));
        }
        graphs.push(g);
    }
    let bytes: f64 = graphs.iter().map(|g| memory_estimate(g.nodes, g.i.len())).sum();
    let edges: usize = graphs.iter().map(|g| g.i.len()).sum();
    let (count, cause) = largest.unwrap_or_default();
    let plural = if edges == 1 { "" } else { "s" };
    shared::budget::check(bytes, |size| {
        format!(
            "{}: {cause} implies {:.1e} nodes ({size}) for {edges} edge{plural}; pass --nodes or check the ids",
            path.display(),
            count as f64
        )
    })?;
    Ok(graphs)
}

/// Peak bytes of the edge-list mode per node and per edge: reading, the persistence
/// workspace, the bars and the table written. Measured as peak resident memory
/// (`/usr/bin/time -v`): 1.7 GB for one edge among 10⁷ nodes, 0.49 GB for 2·10⁶ edges
/// among 2·10⁵ nodes.
const NODE_BYTES: f64 = 176.0;
const EDGE_BYTES: f64 = 240.0;

/// Estimated peak bytes of computing and writing the persistence of a graph.
pub fn memory_estimate(nodes: usize, edges: usize) -> f64 {
    nodes as f64 * NODE_BYTES + edges as f64 * EDGE_BYTES
}

/// Appends the bars of `diagram` at `step` to `table` under run label `run`.
pub fn push_bars(table: &mut PersistenceTable, run: &str, step: u64, diagram: &Diagram) {
    for bar in &diagram.bars {
        table.run.push(run.to_string());
        table.step.push(step);
        table.dim.push(bar.dim);
        table.birth.push(bar.birth);
        table.death.push(bar.death);
        table.essential.push(bar.essential);
        table.birth_edge.push(bar.birth_edge.map_or(-1, i64::from));
        table.death_edge.push(bar.death_edge.map_or(-1, i64::from));
    }
}

fn missing(path: &Path, column: &str) -> Error {
    Error::Input { path: path.into(), column: column.into(), problem: "is missing".into() }
}

fn bad(path: &Path, column: &str, problem: String) -> Error {
    Error::Input { path: path.into(), column: column.into(), problem }
}

fn checked<T>(column: std::result::Result<Option<T>, String>, path: &Path, name: &str) -> Result<Option<T>> {
    column.map_err(|problem| bad(path, name, problem))
}
