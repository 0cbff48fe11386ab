//! Step 2: H0 by Kruskal's algorithm, and the maximum spanning forest.
//!
//! A union-find (path halving) over the edges in rank order, on input ids: an edge that
//! joins two components kills the younger one, the component whose oldest vertex has the
//! larger id (the elder rule, exactly what the standard reduction pairs), and becomes a
//! forest edge. A forest edge's dimension-1 column is zero, so it is *cleared* (Chen &
//! Kerber 2011): no later step builds it. The loop ends at the edge that completes a
//! spanning tree (n − 1 joins), as no later edge can join two components.

use super::sort::RankedEdges;
use super::{Bar, Diagram, PersistenceOptions, Simplex};

/// The maximum spanning forest: built by H0, read by the later steps.
#[derive(Debug, Default)]
pub(super) struct Forest {
    /// Union-find parent of each vertex (input ids); a root is its component's oldest
    /// vertex.
    parent: Vec<u32>,
    /// Whether the edge of each rank is a forest edge (its column cleared).
    pub(super) in_forest: Vec<bool>,
    /// The forest edges' ends (input ids) in rank order; listed only for graphs whose
    /// vertex labels follow the forest.
    pub(super) edges: Vec<[u32; 2]>,
}

impl Forest {
    /// Kruskal on the edges in rank order, on input ids: the H0 bars, the forest marks
    /// and, if `list_edges`, the forest's edges (for the vertex order).
    pub(super) fn reduce_h0(
        &mut self,
        edges: &RankedEdges,
        list_edges: bool,
        d: &mut Diagram,
        opt: &PersistenceOptions,
    ) {
        let n = d.nodes;
        self.parent.clear();
        self.parent.extend(0..n as u32);
        self.in_forest.clear();
        self.in_forest.resize(edges.len(), false);
        let m = edges.len();
        // Room for every H0 bar at once, rather than by doubling as they come (a
        // process's first calls gain).
        d.bars.reserve(n);
        let mut tree = std::mem::take(&mut self.edges);
        tree.clear();
        let (parent, forest) = (&mut self.parent[..], &mut self.in_forest[..]);
        // Once the forest spans (n − 1 edges), no later edge joins two components.
        let mut joins = n - 1;
        for r in 0..m {
            if joins == 0 {
                break;
            }
            let [a, b] = edges.ends[r];
            let (ra, rb) = (find(parent, a), find(parent, b));
            if ra == rb {
                continue;
            }
            // The root is the component's oldest vertex (smallest input id); the younger
            // dies.
            let (old, young) = if ra < rb { (ra, rb) } else { (rb, ra) };
            parent[young as usize] = old;
            forest[r] = true;
            if list_edges {
                tree.push([a, b]);
            }
            joins -= 1;
            d.stats.forest_edges += 1;
            let w = edges.weight[r];
            if w < 1.0 || opt.keep_zero_length {
                let e = edges.id[r];
                d.bars.push(Bar {
                    dim: 0,
                    birth: 1.0,
                    death: w,
                    essential: false,
                    creator: Simplex::Vertex(young),
                    destroyer: Some(Simplex::Edge(e)),
                    birth_edge: None,
                    death_edge: Some(e),
                });
            }
        }
        self.edges = tree;
        for v in 0..n as u32 {
            if self.parent[v as usize] == v {
                d.stats.components += 1;
                d.bars.push(Bar {
                    dim: 0,
                    birth: 1.0,
                    death: 0.0,
                    essential: true,
                    creator: Simplex::Vertex(v),
                    destroyer: None,
                    birth_edge: None,
                    death_edge: None,
                });
            }
        }
    }
}

/// Union-find root with path halving.
fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = parent[x as usize];
    }
    x
}
