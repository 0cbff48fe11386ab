//! Test helpers: a plain boundary-matrix reduction, random graphs, an exact bottleneck
//! distance.

#![allow(dead_code)]

use std::collections::HashMap;

use shared::rng::SplitMix64;
use topology::{Bar, Simplex};

/// One pair of the reference reduction, in the crate's terms.
pub type Pair = (u32, Simplex, Option<Simplex>, u64, u64, Option<u32>, Option<u32>);

/// Canonical tuple of a bar (f64 as bits so that tuples sort and compare exactly).
pub fn key(b: &Bar) -> Pair {
    (b.dim, b.creator, b.destroyer, b.birth.to_bits(), b.death.to_bits(), b.birth_edge, b.death_edge)
}

/// The plain algorithm: every simplex of the flag complex in the documented total order,
/// the full boundary matrix, the standard left-to-right column reduction mod 2.
pub fn reference(nodes: usize, i: &[u32], j: &[u32], w: &[f64]) -> Vec<Pair> {
    let m = w.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| w[b].total_cmp(&w[a]).then(a.cmp(&b)));
    let mut rank = vec![0usize; m];
    for (r, &e) in order.iter().enumerate() {
        rank[e] = r;
    }
    let mut edge_of = HashMap::new();
    for e in 0..m {
        edge_of.insert((i[e].min(j[e]), i[e].max(j[e])), e);
    }
    // Triangles by brute force over triples.
    let mut tris: Vec<([u32; 3], [usize; 3])> = Vec::new();
    for a in 0..nodes as u32 {
        for b in a + 1..nodes as u32 {
            for c in b + 1..nodes as u32 {
                if let (Some(&x), Some(&y), Some(&z)) =
                    (edge_of.get(&(a, b)), edge_of.get(&(a, c)), edge_of.get(&(b, c)))
                {
                    tris.push(([a, b, c], [x, y, z]));
                }
            }
        }
    }
    let tri_key = |t: &[usize; 3]| {
        let mut r = [rank[t[0]], rank[t[1]], rank[t[2]]];
        r.sort_unstable();
        (r[2], r[1])
    };
    tris.sort_by_key(|t| tri_key(&t.1));
    // The filtration: vertices, then each edge followed by the triangles it completes.
    #[derive(Clone, Copy)]
    enum S {
        V(u32),
        E(usize),
        T(usize),
    }
    let mut simplices: Vec<S> = (0..nodes as u32).map(S::V).collect();
    let mut t = 0;
    for r in 0..m {
        simplices.push(S::E(order[r]));
        while t < tris.len() && tri_key(&tris[t].1).0 == r {
            simplices.push(S::T(t));
            t += 1;
        }
    }
    let mut pos_edge = vec![0usize; m];
    for (p, s) in simplices.iter().enumerate() {
        if let S::E(e) = s {
            pos_edge[*e] = p;
        }
    }
    let boundary = |s: &S| -> Vec<usize> {
        let mut v = match *s {
            S::V(_) => vec![],
            S::E(e) => vec![i[e] as usize, j[e] as usize],
            S::T(t) => tris[t].1.iter().map(|&e| pos_edge[e]).collect(),
        };
        v.sort_unstable();
        v
    };
    let mut reduced: Vec<Vec<usize>> = Vec::with_capacity(simplices.len());
    let mut pivot_of: HashMap<usize, usize> = HashMap::new();
    for (col, s) in simplices.iter().enumerate() {
        let mut c = boundary(s);
        while let Some(&low) = c.last() {
            let Some(&k) = pivot_of.get(&low) else { break };
            c = sym_diff(&c, &reduced[k]);
        }
        if let Some(&low) = c.last() {
            pivot_of.insert(low, col);
        }
        reduced.push(c);
    }
    let value = |s: &S| match *s {
        S::V(_) => 1.0,
        S::E(e) => w[e],
        S::T(t) => w[order[tri_key(&tris[t].1).0]],
    };
    let name = |s: &S| match *s {
        S::V(v) => Simplex::Vertex(v),
        S::E(e) => Simplex::Edge(e as u32),
        S::T(t) => Simplex::Triangle(tris[t].0),
    };
    let value_edge = |s: &S| match *s {
        S::V(_) => None,
        S::E(e) => Some(e as u32),
        S::T(t) => Some(order[tri_key(&tris[t].1).0] as u32),
    };
    let dim = |s: &S| match s {
        S::V(_) => 0,
        S::E(_) => 1,
        S::T(_) => 2,
    };
    let mut pairs = Vec::new();
    for (col, c) in reduced.iter().enumerate() {
        if let Some(&low) = c.last() {
            let (a, b) = (&simplices[low], &simplices[col]);
            pairs.push((
                dim(a),
                name(a),
                Some(name(b)),
                value(a).to_bits(),
                value(b).to_bits(),
                value_edge(a),
                value_edge(b),
            ));
        } else if !pivot_of.contains_key(&col) && dim(&simplices[col]) <= 1 {
            let a = &simplices[col];
            pairs.push((dim(a), name(a), None, value(a).to_bits(), 0f64.to_bits(), value_edge(a), None));
        }
    }
    pairs.sort();
    pairs
}

fn sym_diff(a: &[usize], b: &[usize]) -> Vec<usize> {
    let (mut x, mut y, mut out) = (0, 0, Vec::with_capacity(a.len() + b.len()));
    while x < a.len() || y < b.len() {
        if y == b.len() || (x < a.len() && a[x] < b[y]) {
            out.push(a[x]);
            x += 1;
        } else if x == a.len() || b[y] < a[x] {
            out.push(b[y]);
            y += 1;
        } else {
            x += 1;
            y += 1;
        }
    }
    out
}

/// A random simple graph on `nodes` nodes with edge probability `p`, edges in random order
/// and random orientation, weights from `weight`.
pub fn random_graph(
    rng: &mut SplitMix64,
    nodes: usize,
    p: f64,
    mut weight: impl FnMut(&mut SplitMix64) -> f64,
) -> (Vec<u32>, Vec<u32>, Vec<f64>) {
    let mut edges = Vec::new();
    for a in 0..nodes as u32 {
        for b in a + 1..nodes as u32 {
            if rng.uniform() < p {
                edges.push(if rng.uniform() < 0.5 { (a, b) } else { (b, a) });
            }
        }
    }
    for k in (1..edges.len()).rev() {
        edges.swap(k, rng.below(k as u64 + 1) as usize);
    }
    let w = (0..edges.len()).map(|_| weight(rng)).collect();
    (edges.iter().map(|e| e.0).collect(), edges.iter().map(|e| e.1).collect(), w)
}

/// Weights with many ties, including 0 and 1.
pub fn tied(rng: &mut SplitMix64) -> f64 {
    rng.below(5) as f64 / 4.0
}

/// Exact bottleneck distance (L∞) between two finite diagrams of (birth, death) points,
/// points matched to each other or to the diagonal.
pub fn bottleneck(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let diag = |p: &(f64, f64)| (p.0 - p.1).abs() / 2.0;
    let dist = |p: &(f64, f64), q: &(f64, f64)| (p.0 - q.0).abs().max((p.1 - q.1).abs());
    let mut cands = vec![0.0];
    for p in a {
        cands.push(diag(p));
        for q in b {
            cands.push(dist(p, q));
        }
    }
    cands.extend(b.iter().map(diag));
    cands.sort_by(f64::total_cmp);
    cands.dedup();
    // Left: a's points then b's diagonal copies; right: b's points then a's diagonal copies.
    let (na, nb) = (a.len(), b.len());
    let feasible = |d: f64| {
        let adj = |l: usize| -> Vec<usize> {
            let mut v = Vec::new();
            if l < na {
                for r in 0..nb {
                    if dist(&a[l], &b[r]) <= d {
                        v.push(r);
                    }
                }
                if diag(&a[l]) <= d {
                    v.push(nb + l);
                }
            } else {
                let q = l - na;
                if diag(&b[q]) <= d {
                    v.push(q);
                }
                v.extend(nb..nb + na);
            }
            v
        };
        let graph: Vec<Vec<usize>> = (0..na + nb).map(adj).collect();
        let mut owner = vec![usize::MAX; na + nb];
        fn augment(l: usize, g: &[Vec<usize>], seen: &mut [bool], owner: &mut [usize]) -> bool {
            for &r in &g[l] {
                if !seen[r] {
                    seen[r] = true;
                    if owner[r] == usize::MAX || augment(owner[r], g, seen, owner) {
                        owner[r] = l;
                        return true;
                    }
                }
            }
            false
        }
        (0..na + nb).all(|l| augment(l, &graph, &mut vec![false; na + nb], &mut owner))
    };
    let (mut lo, mut hi) = (0, cands.len() - 1);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if feasible(cands[mid]) { hi = mid } else { lo = mid + 1 }
    }
    cands[lo]
}
