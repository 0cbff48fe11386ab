//! The undirected simple graph every descriptor works on: compressed sparse rows with
//! sorted neighbour lists, one weight per undirected edge.
//!
//! Input is validated once here (ids in range, no self-loops, no repeated edge, weights
//! finite and ≥ 0), so the algorithms downstream index without checks and never panic.

use crate::error::{Error, Result};

/// An undirected simple graph on nodes `0..n` with a non-negative weight per edge.
#[derive(Debug, Clone, PartialEq)]
pub struct Graph {
    n: usize,
    offsets: Vec<usize>,
    targets: Vec<u32>,
    arc_edge: Vec<u32>,
    edges: Vec<(u32, u32)>,
    weights: Vec<f64>,
}

impl Graph {
    /// Builds a graph on `n` nodes from undirected edges (either orientation) and
    /// optional weights (one per edge, finite, ≥ 0; absent means 1 for every edge).
    ///
    /// Errors: an id ≥ `n` ([`Error::NodeOutOfRange`]), a self-loop, a repeated edge, a
    /// NaN, infinite or negative weight, or a weight array of the wrong length.
    ///
    /// ```
    /// let g = analysis::Graph::new(3, &[(0, 1), (2, 1)], None).unwrap();
    /// assert_eq!(g.degree(1), 2);
    /// assert!(analysis::Graph::new(2, &[(0, 2)], None).is_err());
    /// ```
    pub fn new(n: usize, edges: &[(u32, u32)], weights: Option<&[f64]>) -> Result<Self> {
        if n > u32::MAX as usize {
            return Err(Error::TooManyNodes { nodes: n });
        }
        if let Some(w) = weights
            && w.len() != edges.len()
        {
            return Err(Error::Length { what: "weights", got: w.len(), expected: edges.len() });
        }
        let mut canon = Vec::with_capacity(edges.len());
        for (e, &(a, b)) in edges.iter().enumerate() {
            for id in [a, b] {
                if id as usize >= n {
                    return Err(Error::NodeOutOfRange { edge: e, i: a as u64, j: b as u64, id: id as u64, nodes: n });
                }
            }
            if a == b {
                return Err(Error::SelfLoop { edge: e, node: a });
            }
            let (i, j) = if a < b { (a, b) } else { (b, a) };
            if let Some(w) = weights {
                let value = w[e];
                if !value.is_finite() || value < 0.0 {
                    return Err(Error::BadWeight { edge: e, i, j, what: "weight", value });
                }
            }
            canon.push((i, j));
        }
        let weights = weights.map_or_else(|| vec![1.0; edges.len()], <[f64]>::to_vec);

        let mut offsets = vec![0usize; n + 1];
        for &(i, j) in &canon {
            offsets[i as usize + 1] += 1;
            offsets[j as usize + 1] += 1;
        }
        for v in 0..n {
            offsets[v + 1] += offsets[v];
        }
        let mut fill = offsets.clone();
        let mut arcs = vec![(0u32, 0u32); 2 * canon.len()];
        for (e, &(i, j)) in canon.iter().enumerate() {
            arcs[fill[i as usize]] = (j, e as u32);
            fill[i as usize] += 1;
            arcs[fill[j as usize]] = (i, e as u32);
            fill[j as usize] += 1;
        }
        for v in 0..n {
            let row = &mut arcs[offsets[v]..offsets[v + 1]];
            row.sort_unstable();
            for k in 1..row.len() {
                if row[k].0 == row[k - 1].0 {
                    let (first, edge) = (row[k - 1].1 as usize, row[k].1 as usize);
                    let (i, j) = canon[edge];
                    return Err(Error::DuplicateEdge { edge: edge.max(first), first: edge.min(first), i, j });
                }
            }
        }
        let (targets, arc_edge) = arcs.into_iter().unzip();
        Ok(Self { n, offsets, targets, arc_edge, edges: canon, weights })
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.n
    }

    /// Number of undirected edges.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// Edges as (i, j) with i < j, in input order.
    pub fn edges(&self) -> &[(u32, u32)] {
        &self.edges
    }

    /// One weight per edge, in input order.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Degree of node `v`.
    pub fn degree(&self, v: usize) -> usize {
        self.offsets[v + 1] - self.offsets[v]
    }

    /// All degrees.
    pub fn degrees(&self) -> Vec<usize> {
        (0..self.n).map(|v| self.degree(v)).collect()
    }

    /// Sorted neighbours of `v`.
    pub fn neighbours(&self, v: usize) -> &[u32] {
        &self.targets[self.offsets[v]..self.offsets[v + 1]]
    }

    /// Edge indices of `v`'s arcs, aligned with [`Graph::neighbours`].
    pub fn neighbour_edges(&self, v: usize) -> &[u32] {
        &self.arc_edge[self.offsets[v]..self.offsets[v + 1]]
    }

    /// Weights of `v`'s arcs, aligned with [`Graph::neighbours`].
    pub fn neighbour_weights(&self, v: usize) -> impl Iterator<Item = f64> + '_ {
        self.neighbour_edges(v).iter().map(|&e| self.weights[e as usize])
    }

    /// The same graph with every weight 1.
    pub fn unweighted(&self) -> Self {
        Self { weights: vec![1.0; self.edges.len()], ..self.clone() }
    }

    /// The graph with nodes renamed by `perm` (node v becomes `perm[v]`); edge order
    /// and weights are kept. `perm` must be a permutation of `0..n`.
    pub fn relabel(&self, perm: &[u32]) -> Result<Self> {
        if perm.len() != self.n {
            return Err(Error::Length { what: "permutation", got: perm.len(), expected: self.n });
        }
        let edges: Vec<_> = self.edges.iter().map(|&(i, j)| (perm[i as usize], perm[j as usize])).collect();
        Self::new(self.n, &edges, Some(&self.weights))
    }
}
