//! Property tests: invariance under node relabelling, modularity against its
//! definition, the fused BFS and the eigenvector/Katz iterations against rustworkx-core,
//! dense against sparse eigen-solvers, exact transport certified by duality.

mod common;

use analysis::community::modularity;
use analysis::spectral::{self, Solver};
use analysis::transport::{TransportWorkspace, solve, solve_full};
use analysis::{AnalysisConfig, Graph, analyse};
use common::*;
use proptest::prelude::*;

/// A random simple graph: n nodes, each pair present with probability p, weights in
/// (0.05, 1.05).
fn random_graph() -> impl Strategy<Value = Graph> {
    (2usize..24, 0.05f64..0.6, any::<u64>()).prop_map(|(n, p, seed)| {
        let mut rng = SplitMix64::new(seed);
        let mut edges = Vec::new();
        let mut w = Vec::new();
        for i in 0..n as u32 {
            for j in i + 1..n as u32 {
                if rng.uniform() < p {
                    edges.push((i, j));
                    w.push(0.05 + rng.uniform());
                }
            }
        }
        Graph::new(n, &edges, Some(&w)).unwrap()
    })
}

fn permutation(n: usize, seed: u64) -> Vec<u32> {
    let mut rng = SplitMix64::new(seed);
    let mut p: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        p.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
    }
    p
}

fn same(a: f64, b: f64, what: &str) -> Result<(), TestCaseError> {
    if a.is_nan() && b.is_nan() {
        return Ok(());
    }
    prop_assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()), "{}: {} vs {}", what, a, b);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn descriptors_are_invariant_under_relabelling(g in random_graph(), seed in any::<u64>()) {
        let perm = permutation(g.node_count(), seed);
        let h = g.relabel(&perm).unwrap();
        let cfg = AnalysisConfig { louvain_seeds: 1, ..AnalysisConfig::default() };
        let a = analyse(&g, None, None, &cfg).unwrap();
        let b = analyse(&h, None, None, &cfg).unwrap();
        let (da, db) = (&a.descriptors, &b.descriptors);
        for (name, x, y) in [
            ("mean_degree", da.mean_degree, db.mean_degree),
            ("median_degree", da.median_degree, db.median_degree),
            ("avg_clustering", da.avg_clustering, db.avg_clustering),
            ("avg_clustering_weighted", da.avg_clustering_weighted, db.avg_clustering_weighted),
            ("assortativity", da.assortativity, db.assortativity),
            ("spectral_gap", da.spectral_gap, db.spectral_gap),
            ("spectral_gap_weighted", da.spectral_gap_weighted, db.spectral_gap_weighted),
            ("algebraic_connectivity", da.algebraic_connectivity, db.algebraic_connectivity),
            ("interaction_strength", da.interaction_strength, db.interaction_strength),
            ("rich_club", da.rich_club, db.rich_club),
        ] {
            same(x, y, name)?;
        }
        prop_assert_eq!(da.triangles, db.triangles);
        prop_assert_eq!(&da.component_sizes, &db.component_sizes);
        prop_assert_eq!(da.connected, db.connected);
        // With two largest components of equal size, the one holding the smallest id is
        // measured (documented), which relabelling may change: compare without a tie.
        let sizes = &da.component_sizes;
        if sizes.len() < 2 || sizes[0] > sizes[1] {
            same(da.avg_shortest_path, db.avg_shortest_path, "avg_shortest_path")?;
        }
        for v in 0..g.node_count() {
            let u = perm[v] as usize;
            let (na, nb) = (&a.nodes, &b.nodes);
            prop_assert_eq!(na.degree[v], nb.degree[u]);
            same(na.clustering[v], nb.clustering[u], "clustering")?;
            same(na.closeness[v], nb.closeness[u], "closeness")?;
            same(na.betweenness[v], nb.betweenness[u], "betweenness")?;
            prop_assert!((na.eigenvector[v] - nb.eigenvector[u]).abs() < 1e-5 || na.eigenvector[v].is_nan());
            prop_assert!((na.katz[v] - nb.katz[u]).abs() < 1e-5);
        }
        for (e, &(i, j)) in g.edges().iter().enumerate() {
            let (pi, pj) = (perm[i as usize], perm[j as usize]);
            let f = h.edges().iter().position(|&p| p == (pi.min(pj), pi.max(pj))).unwrap();
            same(a.ricci[e], b.ricci[f], "ricci")?;
        }
        // The modularity of a fixed partition, carried through the relabelling.
        let labels: Vec<u32> = (0..g.node_count() as u32).map(|v| v % 3).collect();
        let mut moved = vec![0u32; g.node_count()];
        for v in 0..g.node_count() {
            moved[perm[v] as usize] = labels[v];
        }
        same(modularity(&g, &labels, true, 1.0), modularity(&h, &moved, true, 1.0), "modularity")?;
    }

    #[test]
    fn modularity_matches_its_definition(g in random_graph(), k in 1u32..5, seed in any::<u64>(), gamma in 0.5f64..2.0) {
        let n = g.node_count();
        let mut rng = SplitMix64::new(seed);
        let labels: Vec<u32> = (0..n).map(|_| (rng.next_u64() % k as u64) as u32).collect();
        for weighted in [false, true] {
            // Q = 1/(2m) Σ_ij [A_ij − γ k_i k_j / (2m)] δ(c_i, c_j), straight from the matrix.
            let mut a = vec![vec![0.0; n]; n];
            for (e, &(i, j)) in g.edges().iter().enumerate() {
                let w = if weighted { g.weights()[e] } else { 1.0 };
                a[i as usize][j as usize] = w;
                a[j as usize][i as usize] = w;
            }
            let deg: Vec<f64> = a.iter().map(|r| r.iter().sum()).collect();
            let two_m: f64 = deg.iter().sum();
            let q = modularity(&g, &labels, weighted, gamma);
            if two_m == 0.0 {
                prop_assert!(q.is_nan());
                continue;
            }
            let mut expected = 0.0;
            for i in 0..n {
                for j in 0..n {
                    if labels[i] == labels[j] {
                        expected += a[i][j] - gamma * deg[i] * deg[j] / two_m;
                    }
                }
            }
            expected /= two_m;
            prop_assert!((q - expected).abs() < 1e-12, "{} vs {}", q, expected);
        }
    }

    #[test]
    fn fused_bfs_matches_rustworkx(g in random_graph()) {
        use rustworkx_core::centrality::{betweenness_centrality, closeness_centrality};
        use rustworkx_core::petgraph::graph::UnGraph;
        let pg = UnGraph::<(), ()>::from_edges(g.edges().iter().map(|&(i, j)| (i, j)));
        let mut pg = pg;
        while pg.node_count() < g.node_count() {
            pg.add_node(());
        }
        let a = analyse(&g, None, None, &AnalysisConfig { edge_metrics: false, louvain_seeds: 1, ..Default::default() }).unwrap();
        let bc = betweenness_centrality(&pg, false, true, usize::MAX);
        let cc = closeness_centrality(&pg, true, usize::MAX);
        for v in 0..g.node_count() {
            prop_assert!((a.nodes.betweenness[v] - bc[v].unwrap()).abs() < 1e-12);
            prop_assert!((a.nodes.closeness[v] - cc[v].unwrap()).abs() < 1e-12);
        }
    }

    #[test]
    fn centralities_match_rustworkx(g in random_graph()) {
        use rustworkx_core::centrality::{eigenvector_centrality, katz_centrality};
        use rustworkx_core::petgraph::graph::UnGraph;
        let mut pg = UnGraph::<(), ()>::from_edges(g.edges().iter().map(|&(i, j)| (i, j)));
        while pg.node_count() < g.node_count() {
            pg.add_node(());
        }
        let one = |_| Ok::<f64, std::convert::Infallible>(1.0);
        let lambda = spectral::adjacency_max(&g, Solver::Auto).unwrap();
        let alpha = if lambda > 0.0 { analysis::centrality::KATZ_ALPHA_FRACTION / lambda } else { 0.0 };
        let ev = analysis::centrality::eigenvector(&g);
        let kz = analysis::centrality::katz(&g, lambda);
        let rev = eigenvector_centrality(&pg, one, Some(10_000), Some(1e-6)).unwrap();
        let rkz = katz_centrality(&pg, one, Some(alpha), None, Some(1.0), None, Some(1e-6)).unwrap();
        if let (Some(rev), Some(rkz)) = (rev, rkz) {
            for v in 0..g.node_count() {
                prop_assert!((ev[v] - rev[v]).abs() < 1e-12, "eigenvector {}: {} vs {}", v, ev[v], rev[v]);
                prop_assert!((kz[v] - rkz[v]).abs() < 1e-12, "katz {}: {} vs {}", v, kz[v], rkz[v]);
            }
        }
    }

    #[test]
    fn transport_is_certified_by_duality(m in 1usize..9, n in 1usize..9, seed in any::<u64>(), hop in any::<bool>()) {
        let mut rng = SplitMix64::new(seed);
        let mut a: Vec<f64> = (0..m).map(|_| 0.01 + rng.uniform()).collect();
        let mut b: Vec<f64> = (0..n).map(|_| 0.01 + rng.uniform()).collect();
        let (sa, sb): (f64, f64) = (a.iter().sum(), b.iter().sum());
        a.iter_mut().for_each(|x| *x /= sa);
        b.iter_mut().for_each(|x| *x /= sb);
        // Hop-like costs 1..=3, or any costs 0..=20.
        let c: Vec<u8> = (0..m * n).map(|_| if hop { 1 + (rng.next_u64() % 3) as u8 } else { (rng.next_u64() % 21) as u8 }).collect();
        let t = solve_full(&a, &b, &c, 10_000, &mut TransportWorkspace::default()).unwrap();
        // Primal feasibility.
        let mut rows = vec![0.0; m];
        let mut cols = vec![0.0; n];
        for &(i, j, f) in &t.flows {
            prop_assert!(f >= 0.0);
            rows[i] += f;
            cols[j] += f;
        }
        for i in 0..m { prop_assert!((rows[i] - a[i]).abs() < 1e-12); }
        for j in 0..n { prop_assert!((cols[j] - b[j]).abs() < 1e-12); }
        // Dual feasibility and equal objectives: optimal by LP duality.
        for i in 0..m {
            for j in 0..n {
                prop_assert!(t.u[i] + t.v[j] <= f64::from(c[i * n + j]) + 1e-9);
            }
        }
        prop_assert!((t.cost - t.dual_objective(&a, &b)).abs() < 1e-12);
        // The cost-only path (which skips the last search) agrees.
        let cost = solve(&a, &b, &c, 10_000, &mut TransportWorkspace::default()).unwrap();
        prop_assert!((cost - t.cost).abs() < 1e-12);
    }
}

/// Problems wider than one 64-bit word on either side (the bit sets span several words),
/// hop-like and wide cost ranges: primal feasible, dual feasible, equal objectives.
#[test]
fn large_transport_problems_are_certified_by_duality() {
    let mut ws = TransportWorkspace::default();
    for (case, (m, n)) in [(70usize, 5usize), (5, 70), (130, 129), (64, 65), (200, 3)].into_iter().enumerate() {
        for hop in [true, false] {
            let mut rng = SplitMix64::new(1000 + case as u64);
            let mut a: Vec<f64> = (0..m).map(|_| 0.01 + rng.uniform()).collect();
            let mut b: Vec<f64> = (0..n).map(|_| 0.01 + rng.uniform()).collect();
            let (sa, sb): (f64, f64) = (a.iter().sum(), b.iter().sum());
            a.iter_mut().for_each(|x| *x /= sa);
            b.iter_mut().for_each(|x| *x /= sb);
            let c: Vec<u8> = (0..m * n)
                .map(|_| if hop { 1 + (rng.next_u64() % 3) as u8 } else { (rng.next_u64() % 40) as u8 })
                .collect();
            let t = solve_full(&a, &b, &c, 10_000, &mut ws).unwrap();
            let mut rows = vec![0.0; m];
            let mut cols = vec![0.0; n];
            for &(i, j, f) in &t.flows {
                rows[i] += f;
                cols[j] += f;
            }
            for i in 0..m {
                assert!((rows[i] - a[i]).abs() < 1e-12, "case {case}: row {i}");
            }
            for j in 0..n {
                assert!((cols[j] - b[j]).abs() < 1e-12, "case {case}: column {j}");
            }
            for i in 0..m {
                for j in 0..n {
                    assert!(t.u[i] + t.v[j] <= f64::from(c[i * n + j]) + 1e-9, "case {case}: dual ({i}, {j})");
                }
            }
            assert!((t.cost - t.dual_objective(&a, &b)).abs() < 1e-12, "case {case}: duality gap");
            let cost = solve(&a, &b, &c, 10_000, &mut ws).unwrap();
            assert!((cost - t.cost).abs() < 1e-12, "case {case}: cost-only path");
            if hop {
                assert!(t.phases <= 3, "case {case}: {} phases for costs 1..=3", t.phases);
            }
        }
    }
}

#[test]
fn dense_and_sparse_eigensolvers_agree() {
    for (n, chords, seed) in [(260u32, 300usize, 1u64), (400, 150, 2), (330, 900, 3)] {
        let g = ring_plus_chords(n, chords, seed);
        let pairs = [
            (
                "fiedler",
                spectral::fiedler_value(&g, Solver::Dense).unwrap(),
                spectral::fiedler_value(&g, Solver::Sparse).unwrap(),
            ),
            (
                "normalised",
                spectral::normalized_gap(&g, false, Solver::Dense).unwrap(),
                spectral::normalized_gap(&g, false, Solver::Sparse).unwrap(),
            ),
            (
                "normalised weighted",
                spectral::normalized_gap(&g, true, Solver::Dense).unwrap(),
                spectral::normalized_gap(&g, true, Solver::Sparse).unwrap(),
            ),
            (
                "adjacency",
                spectral::adjacency_max(&g, Solver::Dense).unwrap(),
                spectral::adjacency_max(&g, Solver::Sparse).unwrap(),
            ),
        ];
        for (what, d, s) in pairs {
            assert!((d - s).abs() < 1e-8 * (1.0 + d.abs()), "n = {n}, {what}: dense {d} vs sparse {s}");
            assert!(d > 0.0, "{what} = {d}");
        }
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let g = ring_plus_chords(300, 1500, 9);
    let cfg = AnalysisConfig::default();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| analyse(&g, None, None, &cfg).unwrap());
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| analyse(&g, None, None, &cfg).unwrap());
    let (d1, d3) = (&one.descriptors, &three.descriptors);
    assert_eq!(format!("{d1:?}"), format!("{d3:?}"));
    let (n1, n3) = (&one.nodes, &three.nodes);
    assert_eq!(n1.betweenness, n3.betweenness, "betweenness");
    assert_eq!(n1.closeness, n3.closeness, "closeness");
    assert_eq!(n1.clustering, n3.clustering, "clustering");
    assert_eq!(n1.eigenvector, n3.eigenvector, "eigenvector");
    assert_eq!(n1.katz, n3.katz, "katz");
    assert_eq!(one.ricci, three.ricci, "ricci");
}
