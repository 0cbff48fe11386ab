//! Ollivier–Ricci curvature of every edge (Ollivier 2009; with idleness α as in Lin,
//! Lu & Yau 2011):
//!
//! ```text
//! κ(x, y) = 1 − W₁(μ_x, μ_y) / d(x, y),
//! μ_x = α δ_x + (1 − α) Σ_{z ~ x} (w_xz / Σ_{z' ~ x} w_xz') δ_z,
//! ```
//!
//! with α = 0.5, neighbour weights w = ‖f_ij‖ (any positive rescaling of the weights,
//! such as dividing by the snapshot's largest force, leaves μ unchanged), the hop
//! distance as ground metric (d(x, y) = 1 on an edge) and W₁ solved exactly by the
//! primal-dual transport solver of [`crate::transport`] (at most three phases, since
//! every ground distance is 1, 2 or 3).
//!
//! Mass common to μ_x and μ_y stays put (optimal for W₁ under any metric), so only the
//! net excess min-cost-flows to the net deficit. All supports lie within one hop of x
//! or y, hence every ground distance is 1, 2 or 3; the two-hop ball of every node is
//! precomputed once, and one stamp array per worker gives each distance in O(1).
//! Parallel over fixed blocks of edges; each edge is solved alone, so the result does
//! not depend on the thread count.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::transport::{self, TransportWorkspace};

/// Phase limit per edge: hop distances are 1, 2 or 3, so the primal-dual solver needs at
/// most three phases; more means a bug, reported as an error rather than a loop.
const MAX_PHASES: usize = 16;

/// Nodes at hop distance exactly 2 from each node, CSR.
struct TwoHop {
    offsets: Vec<usize>,
    nodes: Vec<u32>,
}

fn two_hop(g: &Graph) -> TwoHop {
    let n = g.node_count();
    let block = n.div_ceil(crate::paths::BLOCKS).max(1);
    let lists: Vec<(Vec<usize>, Vec<u32>)> = (0..n.div_ceil(block))
        .into_par_iter()
        .map(|b| {
            let mut stamp = vec![u32::MAX; n];
            let mut lens = Vec::new();
            let mut out = Vec::new();
            let lo = b * block;
            for z in lo..(lo + block).min(n) {
                let tag = z as u32;
                stamp[z] = tag;
                for &u in g.neighbours(z) {
                    stamp[u as usize] = tag;
                }
                let start = out.len();
                for &u in g.neighbours(z) {
                    for &w in g.neighbours(u as usize) {
                        if stamp[w as usize] != tag {
                            stamp[w as usize] = tag;
                            out.push(w);
                        }
                    }
                }
                lens.push(out.len() - start);
            }
            (lens, out)
        })
        .collect();
    let mut offsets = vec![0];
    let mut nodes = Vec::new();
    for (lens, list) in lists {
        for l in lens {
            offsets.push(offsets[offsets.len() - 1] + l);
        }
        nodes.extend(list);
    }
    TwoHop { offsets, nodes }
}

/// Per-worker buffers.
struct Scratch {
    stamp: Vec<u32>,
    dist: Vec<u8>,
    tag: u32,
    supply: Vec<f64>,
    demand: Vec<f64>,
    src: Vec<u32>,
    dst: Vec<u32>,
    cost: Vec<u8>,
    ws: TransportWorkspace,
}

/// Curvature of every edge of `g` (aligned with [`Graph::edges`]) with idleness `alpha`.
/// NaN for an edge at a node whose incident weights are all 0 (μ undefined).
pub fn ollivier_ricci(g: &Graph, alpha: f64) -> Result<Vec<f64>> {
    let n = g.node_count();
    let m = g.edge_count();
    if m == 0 {
        return Ok(vec![]);
    }
    let hop2 = two_hop(g);
    let strength: Vec<f64> = (0..n).map(|v| g.neighbour_weights(v).sum()).collect();
    let block = m.div_ceil(4 * crate::paths::BLOCKS).max(1);
    let parts: Vec<Result<Vec<f64>>> = (0..m.div_ceil(block))
        .into_par_iter()
        .map(|b| {
            let mut sc = Scratch {
                stamp: vec![u32::MAX; n],
                dist: vec![0; n],
                tag: 0,
                supply: vec![],
                demand: vec![],
                src: vec![],
                dst: vec![],
                cost: vec![],
                ws: TransportWorkspace::default(),
            };
            let lo = b * block;
            (lo..(lo + block).min(m)).map(|e| edge_curvature(g, &hop2, &strength, alpha, e, &mut sc)).collect()
        })
        .collect();
    let mut out = Vec::with_capacity(m);
    for p in parts {
        out.extend(p?);
    }
    Ok(out)
}

fn edge_curvature(g: &Graph, hop2: &TwoHop, strength: &[f64], alpha: f64, e: usize, sc: &mut Scratch) -> Result<f64> {
    let (x, y) = g.edges()[e];
    let (x, y) = (x as usize, y as usize);
    if strength[x] <= 0.0 || strength[y] <= 0.0 {
        return Ok(f64::NAN);
    }
    let w = g.weights();
    // Net mass μ_x − μ_y over the merged, sorted neighbourhoods (plus x and y).
    sc.supply.clear();
    sc.demand.clear();
    sc.src.clear();
    sc.dst.clear();
    let push = |node: usize, net: f64, sc: &mut Scratch| {
        if net > 0.0 {
            sc.src.push(node as u32);
            sc.supply.push(net);
        } else if net < 0.0 {
            sc.dst.push(node as u32);
            sc.demand.push(-net);
        }
    };
    let (nx, ex) = (g.neighbours(x), g.neighbour_edges(x));
    let (ny, ey) = (g.neighbours(y), g.neighbour_edges(y));
    let mx = |k: usize| (1.0 - alpha) * w[ex[k] as usize] / strength[x];
    let my = |k: usize| (1.0 - alpha) * w[ey[k] as usize] / strength[y];
    let (mut p, mut q) = (0, 0);
    while p < nx.len() || q < ny.len() {
        let a = nx.get(p).map_or(usize::MAX, |&v| v as usize);
        let b = ny.get(q).map_or(usize::MAX, |&v| v as usize);
        let node = a.min(b);
        let mut net = 0.0;
        if a == node {
            net += mx(p);
            p += 1;
        }
        if b == node {
            net -= my(q);
            q += 1;
        }
        // x appears in y's list and y in x's: add the idle mass there.
        if node == x {
            net += alpha;
        }
        if node == y {
            net -= alpha;
        }
        push(node, net, sc);
    }
    // Distances from each sink: stamp its closed 2-ball, then read each source.
    let (ms, nd) = (sc.src.len(), sc.dst.len());
    sc.cost.clear();
    sc.cost.resize(ms * nd, 3);
    for (jd, &t) in sc.dst.iter().enumerate() {
        sc.tag = sc.tag.wrapping_add(1);
        if sc.tag == u32::MAX {
            sc.stamp.fill(u32::MAX);
            sc.tag = 0;
        }
        let t = t as usize;
        let tag = sc.tag;
        sc.stamp[t] = tag;
        sc.dist[t] = 0;
        for &u in g.neighbours(t) {
            sc.stamp[u as usize] = tag;
            sc.dist[u as usize] = 1;
        }
        for &u in &hop2.nodes[hop2.offsets[t]..hop2.offsets[t + 1]] {
            sc.stamp[u as usize] = tag;
            sc.dist[u as usize] = 2;
        }
        for (is, &s) in sc.src.iter().enumerate() {
            if sc.stamp[s as usize] == tag {
                sc.cost[is * nd + jd] = sc.dist[s as usize];
            }
        }
    }
    let w1 = transport::solve(&sc.supply, &sc.demand, &sc.cost, MAX_PHASES, &mut sc.ws)
        .ok_or(Error::TransportPhases { i: x as u32, j: y as u32, phases: MAX_PHASES })?;
    Ok(1.0 - w1)
}
