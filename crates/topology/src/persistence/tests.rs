//! Tests of the whole computation that reach inside the workspace: every code path gives
//! the same pairs, the AVX2 walk finds the scalar one's partners, the routing samples
//! well, and a duplicate edge is reported alike in every vertex order.

use super::*;
use crate::generate::{GeometricGraph, WeightKind, random_geometric_graph};
use crate::test_support::avx2_or_allowed_skip;

/// Triangles of a graph, by brute force over an edge set.
fn triangle_count(g: &GeometricGraph) -> u64 {
    let mut nbrs = vec![std::collections::BTreeSet::new(); g.nodes];
    for (&i, &j) in g.i.iter().zip(&g.j) {
        nbrs[i as usize].insert(j);
        nbrs[j as usize].insert(i);
    }
    let mut count = 0;
    for (&i, &j) in g.i.iter().zip(&g.j) {
        count += nbrs[i as usize].intersection(&nbrs[j as usize]).count() as u64;
    }
    count / 3
}

#[test]
fn the_sampled_column_share_is_near_the_counted_one_and_routes_the_benchmark_kinds() {
    for (kind, takes_rank_pass) in [(WeightKind::Smooth, false), (WeightKind::Uniform, true)] {
        let g = random_geometric_graph(1000, 28.0, kind, 7);
        // The walk for every graph: its stats count the columns that were needed.
        let mut ws = Workspace { tuning: Tuning { prune_max_nodes: 0, ..Tuning::default() }, ..Workspace::default() };
        let s = ws.compute(g.as_ref(), &PersistenceOptions::default()).unwrap().stats;
        let outside = (g.w.len() - s.forest_edges) as f64;
        let counted = (outside - s.apparent_pairs as f64) / outside;
        // The workspace still holds this graph's rows and forest.
        let sampled = ws.walk.column_share(&ws.rows, &ws.forest.in_forest);
        assert!((sampled - counted).abs() < 0.04, "{kind:?}: sampled {sampled}, counted {counted}");
        assert_eq!(sampled >= PRUNE_SHARE_MIN, takes_rank_pass, "{kind:?}: {sampled}");
        let d = Workspace::new().compute(g.as_ref(), &PersistenceOptions::default()).unwrap();
        assert_eq!(d.stats.triangles.is_some(), takes_rank_pass);
    }
}

/// A route through the code: its name and the switch points that select it.
struct Path {
    /// What the path takes, for the messages and the lookups.
    name: &'static str,
    /// The switch points that select it.
    tuning: Tuning,
}

/// The walk and the reduction over keys, in input vertex order, columns by merges up to
/// the default heap switch, no bit rows, with AVX2 where the processor has it.
const WALK: Tuning = Tuning {
    relabel_min_nodes: usize::MAX,
    heap_switch_len: HEAP_SWITCH_LEN,
    bitset_max_nodes: 0,
    prune_max_nodes: 0,
    prune_share_min: PRUNE_SHARE_MIN,
    simd: true,
};

/// The rank-order pass wherever the size allows it, whatever the columns.
const RANK_PASS: Tuning = Tuning { prune_max_nodes: usize::MAX, prune_share_min: 0.0, ..WALK };

/// Every vertex order, column representation, pass and enumeration.
const PATHS: [Path; 12] = [
    Path { name: "walk", tuning: WALK },
    Path { name: "walk, forest order", tuning: Tuning { relabel_min_nodes: 0, ..WALK } },
    Path { name: "walk, forest order, heap only", tuning: Tuning { relabel_min_nodes: 0, heap_switch_len: 0, ..WALK } },
    Path { name: "walk, merges only", tuning: Tuning { heap_switch_len: usize::MAX, ..WALK } },
    Path {
        name: "walk, forest order, heap from 8 keys",
        tuning: Tuning { relabel_min_nodes: 0, heap_switch_len: 8, ..WALK },
    },
    Path { name: "walk, bit rows", tuning: Tuning { bitset_max_nodes: usize::MAX, ..WALK } },
    Path {
        name: "walk, bit rows, forest order, heap only",
        tuning: Tuning { relabel_min_nodes: 0, heap_switch_len: 0, bitset_max_nodes: usize::MAX, ..WALK },
    },
    Path { name: "rank pass", tuning: RANK_PASS },
    Path { name: "rank pass, forest order", tuning: Tuning { relabel_min_nodes: 0, heap_switch_len: 0, ..RANK_PASS } },
    Path { name: "bit-row pass", tuning: Tuning { bitset_max_nodes: usize::MAX, ..RANK_PASS } },
    Path {
        name: "bit-row pass, forest order",
        tuning: Tuning { relabel_min_nodes: 0, heap_switch_len: usize::MAX, bitset_max_nodes: usize::MAX, ..RANK_PASS },
    },
    Path { name: "walk without AVX2", tuning: Tuning { simd: false, ..WALK } },
];

#[test]
fn every_vertex_order_and_column_representation_gives_the_same_pairs() {
    let keep = PersistenceOptions { keep_zero_length: true };
    for (n, degree, kind, seed) in
        [(250, 28.0, WeightKind::Uniform, 1), (250, 28.0, WeightKind::Smooth, 2), (5000, 12.0, WeightKind::Uniform, 3)]
    {
        let g = random_geometric_graph(n, degree, kind, seed);
        let results: Vec<(&str, Diagram)> = PATHS
            .iter()
            .map(|path| {
                let mut ws = Workspace { tuning: path.tuning, ..Workspace::default() };
                let d = ws.compute(g.as_ref(), &keep).unwrap();
                // The workspace, reused, gives the same again.
                assert_eq!(ws.compute(g.as_ref(), &keep).unwrap(), d, "{}", path.name);
                (path.name, d)
            })
            .collect();
        let stats = |name: &str| results.iter().find(|r| r.0 == name).expect("a path of that name").1.stats;
        assert!(stats("walk").column_additions > 0, "n = {n} seed {seed}");
        let walk = &results.iter().find(|r| r.0 == "walk").expect("the walk").1;
        for (name, d) in &results {
            assert!(d.bars == walk.bars, "{name}: n = {n} seed {seed}");
        }
        // Pruning changes the columns, not the pairs: the same additions, fewer keys.
        let (full, pruned, bit_rows) = (stats("walk"), stats("rank pass"), stats("bit-row pass"));
        assert_eq!(full.column_additions, pruned.column_additions);
        // Only the rank-order passes list the triangles, and count them right.
        let truth = triangle_count(&g);
        assert_eq!((full.triangles, pruned.triangles, bit_rows.triangles), (None, Some(truth), Some(truth)));
        assert!(pruned.merged_entries < full.merged_entries, "{full:?} {pruned:?}");
        // Coboundaries written out by the bit-row pass (n <= 256): the same additions.
        assert_eq!(bit_rows.column_additions, full.column_additions);
    }
}

#[test]
fn the_avx2_walk_finds_the_scalar_walks_apparent_partners() {
    if !avx2_or_allowed_skip("the_avx2_walk_finds_the_scalar_walks_apparent_partners") {
        return;
    }
    // Degree 6 makes rows shorter than a block of eight steps, degree 90 rows of about
    // 90 arcs, so walks past one block.
    for (n, degree, kind, seed) in [
        (3000, 6.0, WeightKind::Uniform, 4),
        (3000, 28.0, WeightKind::Uniform, 5),
        (3000, 28.0, WeightKind::Smooth, 7),
        (1500, 90.0, WeightKind::Uniform, 6),
    ] {
        let g = random_geometric_graph(n, degree, kind, seed);
        let partners = |simd: bool| {
            let tuning = Tuning { prune_max_nodes: 0, simd, ..Tuning::default() };
            let mut ws = Workspace { tuning, ..Workspace::default() };
            let d = ws.compute(g.as_ref(), &PersistenceOptions::default()).unwrap();
            assert_eq!(d.stats.triangles, None, "the walk ran");
            (ws.walk.partner, d.stats.apparent_pairs)
        };
        let (scalar, simd) = (partners(false), partners(true));
        assert!(scalar.1 > 0 && scalar.0.len() == g.i.len());
        assert_eq!(simd, scalar, "n = {n}, degree {degree}");
    }
}

#[test]
fn a_duplicate_is_reported_alike_in_every_vertex_order() {
    let g = random_geometric_graph(5000, 8.0, WeightKind::Uniform, 4);
    let (mut i, mut j, mut w) = (g.i.clone(), g.j.clone(), g.w.clone());
    for k in [4000, 17, 9000] {
        i.push(g.j[k]);
        j.push(g.i[k]);
        w.push(0.5);
    }
    let graph = GraphRef::new(g.nodes, &i, &j, &w);
    let errors: Vec<String> = [0, usize::MAX]
        .into_iter()
        .map(|relabel_min_nodes| {
            let mut ws =
                Workspace { tuning: Tuning { relabel_min_nodes, ..Tuning::default() }, ..Workspace::default() };
            ws.compute(graph, &PersistenceOptions::default()).unwrap_err().to_string()
        })
        .collect();
    assert_eq!(errors[0], errors[1]);
}
