//! Per-step interaction graphs: from the `particles` table to the `edges` table, and
//! from the `edges` table to a petgraph graph.
//!
//! Each step's particles are ordered by id, searched with a [`NeighbourSearch`] (reused
//! across steps), and every pair i < j (particle ids) within the cutoff becomes a row
//! with the minimum-image r_i − r_j, r² and the relative angle θ_i − θ_j wrapped to
//! (−π, π]. Rows are sorted by (step, i, j).

use std::f64::consts::PI;
use std::path::Path;

use petgraph::graph::{NodeIndex, UnGraph};
use shared::tables::{EdgesTable, ParticlesTable};

use crate::error::{Error, Result};
use crate::search::{Method, NeighbourSearch};
use crate::{Pair, Periodic};

/// What [`build_edges`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildReport {
    /// Steps processed.
    pub steps: usize,
    /// Particle rows read.
    pub particles: usize,
    /// Edges written.
    pub edges: usize,
    /// Coordinates that lay outside [0, L) and were wrapped into the box.
    pub wrapped: usize,
    /// The neighbour search used (auto resolved, for the largest step).
    pub method: Method,
}

impl BuildReport {
    /// Mean degree 2E/N over all steps.
    pub fn mean_degree(&self) -> f64 {
        if self.particles == 0 { 0.0 } else { 2.0 * self.edges as f64 / self.particles as f64 }
    }
}

/// θ wrapped to (−π, π].
#[inline]
pub fn wrap_angle(theta: f64) -> f64 {
    let two_pi = 2.0 * PI;
    let mut w = theta - two_pi * ((theta - PI) / two_pi).ceil();
    // Guard the ends against rounding in the line above.
    if w <= -PI {
        w += two_pi;
    } else if w > PI {
        w -= two_pi;
    }
    w
}

/// Builds the `edges` table of every step of `particles` (in ascending step order).
///
/// `path` names the input in errors. `on_step(done, total)` is called after each step
/// (for a progress bar). Errors: an empty table, a particle id repeated within a step,
/// NaN or infinite positions; positions outside the box are wrapped and counted.
pub fn build_edges(
    particles: &ParticlesTable,
    periodic: Periodic,
    cutoff: f64,
    method: Method,
    path: &Path,
    mut on_step: impl FnMut(usize, usize),
) -> Result<(EdgesTable, BuildReport)> {
    let rows = particles.step.len();
    if rows == 0 {
        return Err(Error::EmptyTable { path: path.into(), table: "particles" });
    }
    // Row order by (step, id); skip the sort when the table is already in that order,
    // as the simulator writes it.
    let key = |r: usize| (particles.step[r], particles.id[r]);
    let mut order: Vec<usize> = (0..rows).collect();
    if !order.windows(2).all(|w| key(w[0]) <= key(w[1])) {
        order.sort_by_key(|&r| key(r));
    }
    let mut starts = vec![0];
    for k in 1..rows {
        let (a, b) = (key(order[k - 1]), key(order[k]));
        if a == b {
            return Err(Error::DuplicateId { path: path.into(), step: b.0, id: b.1 });
        }
        if a.0 != b.0 {
            starts.push(k);
        }
    }
    starts.push(rows);
    let total = starts.len() - 1;
    let largest = starts.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);

    let mut search = NeighbourSearch::new(periodic, cutoff, largest, method)?;
    let mut out = EdgesTable::default();
    let mut report = BuildReport { steps: total, particles: rows, edges: 0, wrapped: 0, method };
    let (mut xs, mut ys) = (Vec::with_capacity(largest), Vec::with_capacity(largest));
    let mut sorted: Vec<Pair> = Vec::new();
    for s in 0..total {
        let step_rows = &order[starts[s]..starts[s + 1]];
        xs.clear();
        ys.clear();
        xs.extend(step_rows.iter().map(|&r| particles.x[r]));
        ys.extend(step_rows.iter().map(|&r| particles.y[r]));
        search.rebuild(&xs, &ys).map_err(|e| locate(e, path, particles, step_rows))?;
        report.wrapped += search.wrapped();
        if step_rows.len() == largest {
            report.method = search.method();
        }
        sorted.clear();
        for seg in search.pairs().segments() {
            sorted.extend_from_slice(seg);
        }
        sorted.sort_unstable_by_key(Pair::key);
        let step = particles.step[step_rows[0]];
        for p in &sorted {
            // Local indices follow ascending id, so i < j holds for the ids too.
            let (ri, rj) = (step_rows[p.i as usize], step_rows[p.j as usize]);
            out.step.push(step);
            out.i.push(particles.id[ri]);
            out.j.push(particles.id[rj]);
            out.dx.push(p.dx);
            out.dy.push(p.dy);
            out.r2.push(p.r2);
            out.rel_angle.push(wrap_angle(particles.theta[ri] - particles.theta[rj]));
        }
        report.edges += sorted.len();
        on_step(s + 1, total);
    }
    Ok((out, report))
}

/// Rewrites a position error from the search (local index) into one naming the step
/// and particle id.
fn locate(e: Error, path: &Path, particles: &ParticlesTable, rows: &[usize]) -> Error {
    match e {
        Error::NonFinitePosition { index, axis, value } => {
            let r = rows[index];
            Error::Shared(shared::Error::BadColumn {
                path: path.into(),
                table: "particles",
                column: axis.to_string(),
                problem: format!("value {value} at step {}, id {} is not finite", particles.step[r], particles.id[r]),
            })
        }
        other => other,
    }
}

/// Weight of an edge in the petgraph graph: the `edges` row without its keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeWeight {
    /// Minimum-image (r_i − r_j)·x̂.
    pub dx: f64,
    /// Minimum-image (r_i − r_j)·ŷ.
    pub dy: f64,
    /// |r_i − r_j|².
    pub r2: f64,
    /// θ_i − θ_j in (−π, π] (NaN when unknown).
    pub rel_angle: f64,
}

/// The undirected graph of one step of an `edges` table: node k is particle id k, for
/// k < `nodes` (particles without edges stay as isolated nodes); edge weights are the
/// rows. Edges are added in table order. Errors when an id is not below `nodes`.
pub fn to_petgraph(edges: &EdgesTable, step: u64, nodes: usize) -> Result<UnGraph<u32, EdgeWeight>> {
    let mut g = UnGraph::with_capacity(nodes, 0);
    for k in 0..nodes {
        g.add_node(k as u32);
    }
    for r in (0..edges.step.len()).filter(|&r| edges.step[r] == step) {
        let (i, j) = (edges.i[r] as usize, edges.j[r] as usize);
        if i >= nodes || j >= nodes {
            return Err(Error::Shared(shared::Error::BadTable {
                path: "<edges>".into(),
                table: "edges",
                message: format!("edge ({i}, {j}) at step {step} names a node >= {nodes}"),
            }));
        }
        let w = EdgeWeight { dx: edges.dx[r], dy: edges.dy[r], r2: edges.r2[r], rel_angle: edges.rel_angle[r] };
        g.add_edge(NodeIndex::new(i), NodeIndex::new(j), w);
    }
    Ok(g)
}

/// The undirected graph of a list of pairs (e.g. [`crate::PairList::iter`]): node k is
/// particle k, for k below `nodes` or below the largest index in the pairs plus one,
/// whichever is more; the pairs are the edge weights, added in order.
pub fn pairs_to_petgraph<'a>(nodes: usize, pairs: impl IntoIterator<Item = &'a Pair>) -> UnGraph<(), Pair> {
    let mut g = UnGraph::with_capacity(nodes, 0);
    for _ in 0..nodes {
        g.add_node(());
    }
    for p in pairs {
        while g.node_count() <= p.j.max(p.i) as usize {
            g.add_node(());
        }
        g.add_edge(NodeIndex::new(p.i as usize), NodeIndex::new(p.j as usize), *p);
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_wraps_into_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-15);
        assert!((wrap_angle(2.0 * PI + 0.25) - 0.25).abs() < 1e-12);
        for k in -200..200 {
            let w = wrap_angle(k as f64 * 0.173);
            assert!(w > -PI && w <= PI, "{w}");
        }
    }
}
