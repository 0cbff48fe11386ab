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
//! or y, hence every ground distance is 1, 2 or 3. With at most 64 sources each source
//! marks its bit on itself and its neighbours; a sink's own bits are then the adjacent
//! sources and the union over its neighbours' bits those two hops away (otherwise each
//! sink stamps its two-hop ball and reads the sources).
//! Parallel over fixed blocks of edges; each edge is solved alone, so the result does
//! not depend on the thread count.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::transport::{self, TransportWorkspace};

/// Phase limit per edge: hop distances are 1, 2 or 3, so the primal-dual solver needs at
/// most three phases; more means a bug, reported as an error rather than a loop.
const MAX_PHASES: usize = 16;

/// Per-worker buffers.
struct Scratch {
    stamp: Vec<u32>,
    dist: Vec<u8>,
    tag: u32,
    /// Bit `is` of `near[z]` (valid where `near_tag[z] == tag`): z is source `is` or one
    /// of its neighbours.
    near: Vec<u64>,
    near_tag: Vec<u32>,
    /// Edges with more sources than this take [`sink_balls`] (64; tests lower it).
    mask_limit: usize,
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
    curvatures(g, alpha, 64)
}

fn curvatures(g: &Graph, alpha: f64, mask_limit: usize) -> Result<Vec<f64>> {
    let n = g.node_count();
    let m = g.edge_count();
    if m == 0 {
        return Ok(vec![]);
    }
    let strength: Vec<f64> = (0..n).map(|v| g.neighbour_weights(v).sum()).collect();
    let block = m.div_ceil(4 * crate::paths::BLOCKS).max(1);
    let parts: Vec<Result<Vec<f64>>> = (0..m.div_ceil(block))
        .into_par_iter()
        .map(|b| {
            let mut sc = Scratch {
                stamp: vec![u32::MAX; n],
                dist: vec![0; n],
                tag: 0,
                near: vec![0; n],
                near_tag: vec![u32::MAX; n],
                mask_limit,
                supply: vec![],
                demand: vec![],
                src: vec![],
                dst: vec![],
                cost: vec![],
                ws: TransportWorkspace::default(),
            };
            let lo = b * block;
            (lo..(lo + block).min(m)).map(|e| edge_curvature(g, &strength, alpha, e, &mut sc)).collect()
        })
        .collect();
    let mut out = Vec::with_capacity(m);
    for p in parts {
        out.extend(p?);
    }
    Ok(out)
}

fn edge_curvature(g: &Graph, strength: &[f64], alpha: f64, e: usize, sc: &mut Scratch) -> Result<f64> {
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
    let (ms, nd) = (sc.src.len(), sc.dst.len());
    sc.cost.clear();
    sc.cost.resize(ms * nd, 3);
    if ms <= sc.mask_limit.min(64) {
        source_masks(g, sc);
    } else {
        sink_balls(g, sc);
    }
    let w1 = transport::solve(&sc.supply, &sc.demand, &sc.cost, MAX_PHASES, &mut sc.ws)
        .ok_or(Error::TransportPhases { i: x as u32, j: y as u32, phases: MAX_PHASES })?;
    Ok(1.0 - w1)
}

/// The next stamp of the scratch arrays (all stamps reset when the counter wraps).
fn next_tag(sc: &mut Scratch) -> u32 {
    sc.tag = sc.tag.wrapping_add(1);
    if sc.tag == u32::MAX {
        sc.stamp.fill(u32::MAX);
        sc.near_tag.fill(u32::MAX);
        sc.tag = 0;
    }
    sc.tag
}

/// Hop distances source → sink into `sc.cost` (1, 2, or the preset 3) for at most 64
/// sources: each source sets its bit on itself and its neighbours, so for a sink t the
/// bits at t are the sources adjacent to it and the union of the bits over t's
/// neighbours adds those two hops away (through a common neighbour). About
/// (sources + sinks) × degree operations per edge, instead of sinks × |2-ball|.
fn source_masks(g: &Graph, sc: &mut Scratch) {
    let tag = next_tag(sc);
    let nd = sc.dst.len();
    for (is, &s) in sc.src.iter().enumerate() {
        let bit = 1u64 << is;
        for &z in std::iter::once(&s).chain(g.neighbours(s as usize)) {
            let z = z as usize;
            if sc.near_tag[z] != tag {
                sc.near_tag[z] = tag;
                sc.near[z] = 0;
            }
            sc.near[z] |= bit;
        }
    }
    let near = |z: usize, sc: &Scratch| if sc.near_tag[z] == tag { sc.near[z] } else { 0 };
    for (jd, &t) in sc.dst.iter().enumerate() {
        let t = t as usize;
        // Sources and sinks are disjoint, so bit is at t means s ~ t.
        let one = near(t, sc);
        let two = g.neighbours(t).iter().fold(one, |acc, &z| acc | near(z as usize, sc));
        for is in 0..sc.src.len() {
            let d = 3 - ((two >> is) & 1) as u8 - ((one >> is) & 1) as u8;
            sc.cost[is * nd + jd] = d;
        }
    }
}

/// The same distances for any number of sources: stamp each sink's closed 2-ball
/// (neighbours of neighbours), then read each source.
fn sink_balls(g: &Graph, sc: &mut Scratch) {
    let nd = sc.dst.len();
    for jd in 0..nd {
        let tag = next_tag(sc);
        let t = sc.dst[jd] as usize;
        sc.stamp[t] = tag;
        sc.dist[t] = 0;
        for &u in g.neighbours(t) {
            sc.stamp[u as usize] = tag;
            sc.dist[u as usize] = 1;
        }
        for &u in g.neighbours(t) {
            for &v in g.neighbours(u as usize) {
                if sc.stamp[v as usize] != tag {
                    sc.stamp[v as usize] = tag;
                    sc.dist[v as usize] = 2;
                }
            }
        }
        for (is, &s) in sc.src.iter().enumerate() {
            if sc.stamp[s as usize] == tag {
                sc.cost[is * nd + jd] = sc.dist[s as usize];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both routes to the hop distances give the same curvature, bit for bit, on a
    /// random graph dense enough that some edges have several dozen sources.
    #[test]
    fn source_masks_and_sink_balls_agree() {
        let n = 90;
        let mut seed = 0x5851_f42d_4c95_7f2du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let (mut edges, mut w) = (Vec::new(), Vec::new());
        for i in 0..n as u32 {
            for j in i + 1..n as u32 {
                if next() % 100 < 35 {
                    edges.push((i, j));
                    w.push(0.05 + (next() % 1000) as f64 / 1000.0);
                }
            }
        }
        let g = Graph::new(n, &edges, Some(&w)).unwrap();
        let masks = curvatures(&g, 0.5, 64).unwrap();
        let balls = curvatures(&g, 0.5, 0).unwrap();
        assert_eq!(masks.len(), edges.len());
        assert!(masks.iter().zip(&balls).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}
