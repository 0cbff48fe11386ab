//! The fast route against the plain boundary-matrix reduction, known answers, invariances
//! and the stability theorem.

mod common;

use common::{bottleneck, key, random_graph, reference, tied};
use shared::rng::SplitMix64;
use topology::generate::{WeightKind, random_geometric_graph, triangular_torus};
use topology::{Diagram, GraphRef, PersistenceOptions, Simplex, persistence, persistence_batch};

const KEEP: PersistenceOptions = PersistenceOptions { keep_zero_length: true };
const DROP: PersistenceOptions = PersistenceOptions { keep_zero_length: false };

fn fast(nodes: usize, i: &[u32], j: &[u32], w: &[f64], opt: &PersistenceOptions) -> Diagram {
    persistence(GraphRef::new(nodes, i, j, w), opt).expect("valid graph")
}

fn sorted_keys(d: &Diagram) -> Vec<common::Pair> {
    let mut k: Vec<_> = d.bars.iter().map(key).collect();
    k.sort();
    k
}

/// Every pair (creator, destroyer, values, edges), zero-length ones included, equals the
/// standard reduction's; with zero-length bars dropped, exactly the non-zero ones remain.
fn check_against_reference(rng: &mut SplitMix64, ties: bool, cases: usize) -> usize {
    let mut nonzero_h1 = 0;
    for case in 0..cases {
        let nodes = 3 + rng.below(10) as usize;
        let p = [0.3, 0.6, 0.9][case % 3];
        let (i, j, w) =
            if ties { random_graph(rng, nodes, p, tied) } else { random_graph(rng, nodes, p, |r| r.uniform()) };
        let expected = reference(nodes, &i, &j, &w);
        let d = fast(nodes, &i, &j, &w, &KEEP);
        assert_eq!(sorted_keys(&d), expected, "case {case}: n={nodes} i={i:?} j={j:?} w={w:?}");
        let nonzero: Vec<_> = expected.iter().filter(|p| p.2.is_none() || p.3 != p.4).cloned().collect();
        assert_eq!(sorted_keys(&fast(nodes, &i, &j, &w, &DROP)), nonzero, "case {case} (zero-length dropped)");
        nonzero_h1 += nonzero.iter().filter(|p| p.0 == 1).count();
    }
    nonzero_h1
}

#[test]
fn matches_plain_reduction_with_distinct_weights() {
    let h1 = check_against_reference(&mut SplitMix64::new(1), false, 300);
    assert!(h1 > 100, "the cases must exercise H1 ({h1} bars)");
}

#[test]
fn matches_plain_reduction_with_ties() {
    let h1 = check_against_reference(&mut SplitMix64::new(2), true, 300);
    assert!(h1 > 50, "the cases must exercise H1 ({h1} bars)");
}

#[test]
fn matches_plain_reduction_on_geometric_graphs() {
    // Larger, denser cases where column reductions and emergent pairs both occur.
    for (seed, kind) in [(3, WeightKind::Uniform), (4, WeightKind::Smooth), (5, WeightKind::Uniform)] {
        let g = random_geometric_graph(40, 10.0, kind, seed);
        let d = fast(g.nodes, &g.i, &g.j, &g.w, &KEEP);
        assert_eq!(sorted_keys(&d), reference(g.nodes, &g.i, &g.j, &g.w), "seed {seed}");
        assert!(d.stats.apparent_pairs > 0 && d.stats.emergent_pairs + d.stats.reduced_columns > 0, "{:?}", d.stats);
    }
    let g = random_geometric_graph(40, 10.0, WeightKind::Uniform, 3);
    assert!(fast(g.nodes, &g.i, &g.j, &g.w, &DROP).stats.reduced_columns > 0, "columns reduced");
}

#[test]
fn cycle_has_one_essential_h1_born_at_its_weakest_edge() {
    let n = 7u32;
    let i: Vec<u32> = (0..n).collect();
    let j: Vec<u32> = (0..n).map(|k| (k + 1) % n).collect();
    let w = [0.9, 0.35, 0.8, 0.6, 0.2, 0.7, 0.5];
    let d = fast(n as usize, &i, &j, &w, &DROP);
    let h1: Vec<_> = d.dim(1).collect();
    assert_eq!(h1.len(), 1);
    assert!(h1[0].essential && h1[0].birth == 0.2 && h1[0].death == 0.0 && h1[0].birth_edge == Some(4));
    assert_eq!(d.dim(0).filter(|b| b.essential).count(), 1);
    // The other six edges kill the six younger vertices at their own weights.
    let mut deaths: Vec<f64> = d.dim(0).filter(|b| !b.essential).map(|b| b.death).collect();
    deaths.sort_by(f64::total_cmp);
    assert_eq!(deaths, vec![0.35, 0.5, 0.6, 0.7, 0.8, 0.9]);
}

#[test]
fn complete_graph_has_no_essential_h1_and_none_at_all_with_equal_weights() {
    let n = 7;
    let (mut i, mut j) = (Vec::new(), Vec::new());
    for a in 0..n {
        for b in a + 1..n {
            i.push(a);
            j.push(b);
        }
    }
    let mut rng = SplitMix64::new(9);
    let w: Vec<f64> = i.iter().map(|_| rng.uniform()).collect();
    let d = fast(n as usize, &i, &j, &w, &DROP);
    assert_eq!(d.dim(1).filter(|b| b.essential).count(), 0);
    assert_eq!(d.stats.components, 1);
    let d = fast(n as usize, &i, &j, &vec![0.5; i.len()], &DROP);
    assert_eq!(d.dim(1).count(), 0);
    assert_eq!(d.dim(0).filter(|b| !b.essential).count(), (n - 1) as usize);
}

#[test]
fn disjoint_components_give_one_essential_h0_each_created_by_their_oldest_vertex() {
    // Triangles {0,1,2} and {3,4,5}, an edge {6,7} and an isolated node 8.
    let i = [0, 1, 2, 4, 3, 5, 7];
    let j = [1, 2, 0, 3, 5, 4, 6];
    let w = [0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3];
    let d = fast(9, &i, &j, &w, &DROP);
    let creators: Vec<_> = d.dim(0).filter(|b| b.essential).map(|b| b.creator).collect();
    assert_eq!(creators, [0, 3, 6, 8].map(Simplex::Vertex));
    assert_eq!(d.dim(1).count(), 0);
}

#[test]
fn periodic_triangular_lattice_is_a_torus() {
    for seed in [None, Some(11), Some(12)] {
        let (n, i, j, w) = triangular_torus(6, seed);
        let d = fast(n, &i, &j, &w, &DROP);
        assert_eq!(d.dim(1).filter(|b| b.essential).count(), 2, "seed {seed:?}");
        assert_eq!(d.dim(0).filter(|b| b.essential).count(), 1);
        assert_eq!(d.stats.triangles, Some(2 * n as u64));
        if seed.is_none() {
            assert_eq!(d.bars.len(), 3, "equal weights: only the essential bars have length");
        }
    }
}

/// (dim, birth bits, death bits, essential, birth edge, death edge).
type Values = (u32, u64, u64, bool, Option<u32>, Option<u32>);

fn values(d: &Diagram) -> Vec<Values> {
    let mut v: Vec<_> = d
        .bars
        .iter()
        .map(|b| (b.dim, b.birth.to_bits(), b.death.to_bits(), b.essential, b.birth_edge, b.death_edge))
        .collect();
    v.sort();
    v
}

#[test]
fn relabelling_nodes_and_flipping_edges_changes_nothing_but_vertex_names() {
    let mut rng = SplitMix64::new(21);
    for case in 0..60 {
        let nodes = 4 + rng.below(12) as usize;
        let (i, j, w) = if case % 2 == 0 {
            random_graph(&mut rng, nodes, 0.6, tied)
        } else {
            random_graph(&mut rng, nodes, 0.6, |r| r.uniform())
        };
        let mut perm: Vec<u32> = (0..nodes as u32).collect();
        for k in (1..nodes).rev() {
            perm.swap(k, rng.below(k as u64 + 1) as usize);
        }
        // Relabel and swap the orientation of every edge.
        let pi: Vec<u32> = j.iter().map(|&x| perm[x as usize]).collect();
        let pj: Vec<u32> = i.iter().map(|&x| perm[x as usize]).collect();
        let a = fast(nodes, &i, &j, &w, &KEEP);
        let b = fast(nodes, &pi, &pj, &w, &KEEP);
        assert_eq!(values(&a), values(&b), "case {case}");
    }
}

#[test]
fn reordering_edges_keeps_the_diagram_even_with_ties() {
    let mut rng = SplitMix64::new(22);
    for case in 0..60 {
        let nodes = 4 + rng.below(12) as usize;
        let (i, j, w) = random_graph(&mut rng, nodes, 0.7, tied);
        let m = w.len();
        let mut perm: Vec<usize> = (0..m).collect();
        for k in (1..m).rev() {
            perm.swap(k, rng.below(k as u64 + 1) as usize);
        }
        let (pi, pj, pw): (Vec<u32>, Vec<u32>, Vec<f64>) = (
            perm.iter().map(|&e| i[e]).collect(),
            perm.iter().map(|&e| j[e]).collect(),
            perm.iter().map(|&e| w[e]).collect(),
        );
        let dv = |d: &Diagram| {
            let mut v: Vec<_> =
                d.bars.iter().map(|b| (b.dim, b.birth.to_bits(), b.death.to_bits(), b.essential)).collect();
            v.sort();
            v
        };
        assert_eq!(dv(&fast(nodes, &i, &j, &w, &DROP)), dv(&fast(nodes, &pi, &pj, &pw, &DROP)), "case {case}");
    }
}

fn points(d: &Diagram, dim: u32, essential: bool) -> Vec<(f64, f64)> {
    d.dim(dim).filter(|b| b.essential == essential).map(|b| (b.birth, b.death)).collect()
}

#[test]
fn bottleneck_distance_is_at_most_the_largest_weight_change() {
    let mut rng = SplitMix64::new(31);
    let mut largest_ratio: f64 = 0.0;
    for case in 0..150 {
        let nodes = 4 + rng.below(10) as usize;
        let (i, j, w) = if case % 3 == 0 {
            random_graph(&mut rng, nodes, 0.7, tied)
        } else {
            random_graph(&mut rng, nodes, 0.7, |r| r.uniform())
        };
        let h = [1e-3, 0.05, 0.3][case % 3];
        let w2: Vec<f64> = w.iter().map(|&x| (x + h * (2.0 * rng.uniform() - 1.0)).clamp(0.0, 1.0)).collect();
        let dw = w.iter().zip(&w2).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let (a, b) = (fast(nodes, &i, &j, &w, &DROP), fast(nodes, &i, &j, &w2, &DROP));
        for dim in [0, 1] {
            let d = bottleneck(&points(&a, dim, false), &points(&b, dim, false));
            let (mut ea, mut eb) = (points(&a, dim, true), points(&b, dim, true));
            assert_eq!(ea.len(), eb.len(), "essential classes are those of the whole complex");
            ea.sort_by(|p, q| p.0.total_cmp(&q.0));
            eb.sort_by(|p, q| p.0.total_cmp(&q.0));
            let de = ea.iter().zip(&eb).map(|(p, q)| (p.0 - q.0).abs()).fold(0.0, f64::max);
            assert!(d.max(de) <= dw + 1e-12, "case {case} dim {dim}: bottleneck {d}, essential {de} > {dw}");
            if dw > 0.0 {
                largest_ratio = largest_ratio.max(d.max(de) / dw);
            }
        }
    }
    // The bound is not vacuous: some perturbations move the diagram by a good part of it.
    assert!(largest_ratio > 0.5, "largest ratio {largest_ratio}");
}

#[test]
fn bottleneck_helper_on_hand_cases() {
    assert_eq!(common::bottleneck(&[(1.0, 0.0)], &[(0.9, 0.0)]), 1.0 - 0.9);
    assert_eq!(common::bottleneck(&[(1.0, 0.6)], &[]), 0.2);
    assert_eq!(common::bottleneck(&[(1.0, 0.0), (0.5, 0.4)], &[(1.0, 0.3)]), 0.3);
}

#[test]
fn batch_is_sequential_and_thread_count_independent() {
    let graphs: Vec<_> = (0..12)
        .map(|s| random_geometric_graph(60, 14.0, if s % 2 == 0 { WeightKind::Smooth } else { WeightKind::Uniform }, s))
        .collect();
    let refs: Vec<GraphRef<'_>> = graphs.iter().map(|g| g.as_ref()).collect();
    let sequential: Vec<Diagram> = refs.iter().map(|g| persistence(*g, &KEEP).unwrap()).collect();
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let batch = pool.install(|| persistence_batch(&refs, &KEEP)).unwrap();
        assert_eq!(batch, sequential, "{threads} threads");
    }
}
