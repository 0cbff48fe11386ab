//! Every descriptor on graphs whose values are known in closed form (derivations in
//! the comments; unit weights, so weighted and unweighted variants coincide).

mod common;

use std::f64::consts::PI;

use analysis::community::{louvain, modularity};
use common::*;

/// Power-iteration results (eigenvector, Katz) carry NetworkX's 1e-6-per-node stopping
/// tolerance.
const POWER: f64 = 1e-4;
const EXACT: f64 = 1e-10;

#[test]
fn complete_graph() {
    let n = 6u32;
    let g = graph(n as usize, &complete(n));
    let a = run(&g);
    let d = &a.descriptors;
    close(d.mean_degree, 5.0, EXACT);
    close(d.median_degree, 5.0, EXACT);
    close(d.avg_clustering, 1.0, EXACT);
    close(d.avg_clustering_weighted, 1.0, EXACT);
    assert!(d.assortativity.is_nan(), "regular graph: zero degree variance");
    // Normalised Laplacian of K_n: 0 and n/(n − 1) (n − 1 times); L: 0 and n.
    close(d.spectral_gap, 6.0 / 5.0, EXACT);
    close(d.spectral_gap_weighted, 6.0 / 5.0, EXACT);
    close(d.algebraic_connectivity, 6.0, EXACT);
    close(d.modularity, 0.0, 1e-12);
    close(d.modularity_unweighted, 0.0, 1e-12);
    assert_eq!(d.triangles, 20);
    close(d.avg_shortest_path, 1.0, EXACT);
    assert!(d.connected);
    assert_eq!((d.components, d.largest_component), (1, 6));
    close(d.interaction_strength, 15.0, EXACT);
    assert!(d.rich_club.is_nan(), "k = 5: no node of degree > 5");
    let nm = &a.nodes;
    all_close(&nm.clustering, 1.0, EXACT);
    all_close(&nm.closeness, 1.0, EXACT);
    all_close(&nm.betweenness, 0.0, EXACT);
    all_close(&nm.eigenvector, 1.0 / 6f64.sqrt(), POWER);
    all_close(&nm.katz, 1.0 / 6f64.sqrt(), POWER);
    // μ_x − μ_y = (½ − 1/(2(n−1)))(δ_x − δ_y): κ = 1 − (n − 2)/(2(n − 1)) = n/(2(n − 1)).
    all_close(&a.ricci, 6.0 / 10.0, EXACT);
}

#[test]
fn cycle_graph() {
    let n = 8u32;
    let g = graph(n as usize, &cycle(n));
    let a = run(&g);
    let d = &a.descriptors;
    close(d.mean_degree, 2.0, EXACT);
    close(d.median_degree, 2.0, EXACT);
    close(d.avg_clustering, 0.0, EXACT);
    assert!(d.assortativity.is_nan());
    // L = 2I − A has eigenvalues 2 − 2cos(2πk/n); the normalised one is half of it.
    close(d.spectral_gap, 1.0 - (2.0 * PI / 8.0).cos(), EXACT);
    close(d.algebraic_connectivity, 2.0 - 2.0 * (2.0 * PI / 8.0).cos(), EXACT);
    assert_eq!(d.triangles, 0);
    // Σ_v d(0, v) = n²/4 for even n.
    close(d.avg_shortest_path, 16.0 / 7.0, EXACT);
    let nm = &a.nodes;
    all_close(&nm.closeness, 7.0 / 16.0, EXACT);
    // Even n = 2k: per node (k − 1)²/2 pair-paths, ×2/((n − 1)(n − 2)).
    all_close(&nm.betweenness, 9.0 / 42.0, EXACT);
    all_close(&nm.eigenvector, 1.0 / 8f64.sqrt(), POWER);
    all_close(&nm.katz, 1.0 / 8f64.sqrt(), POWER);
    // Excess {x: ¼, x−1: ¼} to deficit {y: ¼, y+1: ¼}: W₁ = 1, κ = 0 for n ≥ 6.
    all_close(&a.ricci, 0.0, EXACT);
    // Shorter cycles: C5 → ¼ (d(x−1, y+1) = 2), C4 → ½.
    all_close(&run(&graph(5, &cycle(5))).ricci, 0.25, EXACT);
    all_close(&run(&graph(4, &cycle(4))).ricci, 0.5, EXACT);
}

#[test]
fn star_graph() {
    let k = 5u32;
    let g = graph(6, &star(k));
    let a = run(&g);
    let d = &a.descriptors;
    close(d.mean_degree, 10.0 / 6.0, EXACT);
    close(d.median_degree, 1.0, EXACT);
    close(d.avg_clustering, 0.0, EXACT);
    close(d.assortativity, -1.0, EXACT);
    // Star spectra: normalised Laplacian {0, 1, 2}, L {0, 1, k + 1}.
    close(d.spectral_gap, 1.0, EXACT);
    close(d.algebraic_connectivity, 1.0, EXACT);
    // The best partition of a star is one community (any split has Q < 0).
    close(d.modularity, 0.0, 1e-12);
    // k centre–leaf pairs at 1, C(k, 2) leaf pairs at 2: Σ = k², pairs k(k + 1)/2.
    close(d.avg_shortest_path, 2.0 * 5.0 / 6.0, EXACT);
    assert!(d.rich_club.is_nan(), "k = round(5/3) = 2: only the centre has degree > 2");
    let nm = &a.nodes;
    close(nm.betweenness[0], 1.0, EXACT);
    all_close(&nm.betweenness[1..], 0.0, EXACT);
    close(nm.closeness[0], 1.0, EXACT);
    all_close(&nm.closeness[1..], 5.0 / 9.0, EXACT);
    close(nm.eigenvector[0], 0.5f64.sqrt(), POWER);
    all_close(&nm.eigenvector[1..], 0.1f64.sqrt(), POWER);
    // Katz: x_c = (1 + αk)/(1 − α²k), x_l = 1 + αx_c, α = 0.9/√k, then L2-normalised.
    let alpha = 0.9 / 5f64.sqrt();
    let xc = (1.0 + alpha * 5.0) / (1.0 - alpha * alpha * 5.0);
    let xl = 1.0 + alpha * xc;
    let norm = (xc * xc + 5.0 * xl * xl).sqrt();
    close(nm.katz[0], xc / norm, POWER);
    all_close(&nm.katz[1..], xl / norm, POWER);
    // Leaf ℓ lacks (k − 1)/(2k), the other leaves hold it at distance 2: κ = 1/k.
    all_close(&a.ricci, 1.0 / 5.0, EXACT);
}

#[test]
fn path_graph() {
    let n = 6u32;
    let g = graph(6, &path(n));
    let a = run(&g);
    let d = &a.descriptors;
    close(d.mean_degree, 10.0 / 6.0, EXACT);
    close(d.median_degree, 2.0, EXACT);
    // Ten edge ends: μ = 1.8, var 0.16, cov −0.04 → r = −1/4 (P4 gives −1/2).
    close(d.assortativity, -0.25, EXACT);
    close(run(&graph(4, &path(4))).descriptors.assortativity, -0.5, EXACT);
    // P_n: normalised Laplacian 1 − cos(πk/(n − 1)), L 2 − 2cos(πk/n).
    close(d.spectral_gap, 1.0 - (PI / 5.0).cos(), EXACT);
    close(d.algebraic_connectivity, 2.0 - 2.0 * (PI / 6.0).cos(), EXACT);
    close(d.avg_shortest_path, 7.0 / 3.0, EXACT);
    assert!(d.rich_club.is_nan());
    let nm = &a.nodes;
    for i in 0..6 {
        let fi = i as f64;
        close(nm.betweenness[i], fi * (5.0 - fi) / 10.0, EXACT);
        let total = fi * (fi + 1.0) / 2.0 + (5.0 - fi) * (6.0 - fi) / 2.0;
        close(nm.closeness[i], 5.0 / total, EXACT);
    }
    // End edge: W₁ = ¼·2 → ½; inner edges as on a long cycle → 0.
    close(a.ricci[0], 0.5, EXACT);
    close(a.ricci[4], 0.5, EXACT);
    all_close(&a.ricci[1..4], 0.0, EXACT);
}

#[test]
fn two_cliques_joined_by_a_bridge() {
    let m = 4u32;
    let g = graph(8, &two_cliques(m));
    let a = run(&g);
    let d = &a.descriptors;
    close(d.mean_degree, 26.0 / 8.0, EXACT);
    close(d.median_degree, 3.0, EXACT);
    assert_eq!(d.triangles, 8);
    // Six nodes at 1, the two bridge ends at 2·3/(4·3) = ½.
    close(d.avg_clustering, 7.0 / 8.0, EXACT);
    // 26 edge ends: var 36/169, cov −3/169.
    close(d.assortativity, -1.0 / 12.0, EXACT);
    // Σ over pairs of hops = 52 over 28 pairs.
    close(d.avg_shortest_path, 13.0 / 7.0, EXACT);
    // k = round(3.25) = 3: the bridge ends, joined by one edge.
    close(d.rich_club, 1.0, EXACT);
    // The two cliques: Q = m(m − 1)/E − ½ = 12/13 − ½.
    close(d.modularity, 11.0 / 26.0, 1e-12);
    close(d.modularity_std, 0.0, 1e-12);
    let labels: Vec<u32> = (0..8).map(|v| (v >= 4) as u32).collect();
    close(modularity(&g, &labels, true, 1.0), 11.0 / 26.0, 1e-15);
    let found = louvain(&g, true, 1.0, 1e-7, 3);
    assert_eq!(found, labels);
    // 12 of the 28 pairs cross the bridge through node 3: 2·12/(7·6).
    close(a.nodes.betweenness[3], 4.0 / 7.0, EXACT);
    // Bridge: excess at a and A∖a, deficit at b and B∖b, a Lipschitz potential
    // 0|1|2|3 certifies W₁ = 2(m − 1)/m: κ = (2 − m)/m.
    let bridge = g.edges().iter().position(|&e| e == (3, 4)).unwrap();
    close(a.ricci[bridge], -0.5, EXACT);
    // (0, 1) inside a clique: only ⅓ moves from 0 to 1, κ = ⅔.
    close(a.ricci[0], 2.0 / 3.0, EXACT);
    // (0, 3) to the bridge end: ⅓ to node 3 at cost 1, ⅛ to node 4 at cost 2: κ = 5/12.
    let e03 = g.edges().iter().position(|&e| e == (0, 3)).unwrap();
    close(a.ricci[e03], 5.0 / 12.0, EXACT);
}

#[test]
fn grid_graph() {
    let (r, c) = (5u32, 6u32);
    let g = graph(30, &grid(r, c));
    let a = run(&g);
    let d = &a.descriptors;
    assert_eq!(d.edges, 5 * 5 + 6 * 4);
    assert_eq!(d.triangles, 0);
    close(d.avg_clustering, 0.0, EXACT);
    // Cartesian product P5 □ P6: λ₂ = min over factors = 2 − 2cos(π/6).
    close(d.algebraic_connectivity, 2.0 - 2.0 * (PI / 6.0).cos(), EXACT);
    // Manhattan distances: Σ = b²·a(a² − 1)/3 + a²·b(b² − 1)/3 = 3190 over 870 pairs.
    close(d.avg_shortest_path, 3190.0 / 870.0, EXACT);
    // An edge between two interior nodes with interior neighbours: W₁ = 1, κ = 0
    // (the x coordinate is a 1-Lipschitz potential attaining it).
    let (x, y) = (2 * c + 2, 2 * c + 3);
    let e = g.edges().iter().position(|&p| p == (x, y)).unwrap();
    close(a.ricci[e], 0.0, EXACT);
}

#[test]
fn disconnected_graph() {
    // K3 ∪ K3 ∪ one isolated node.
    let mut edges = complete(3);
    edges.extend(complete(3).into_iter().map(|(i, j)| (i + 3, j + 3)));
    let g = graph(7, &edges);
    let a = run(&g);
    let d = &a.descriptors;
    close(d.mean_degree, 12.0 / 7.0, EXACT);
    close(d.median_degree, 2.0, EXACT);
    close(d.avg_clustering, 6.0 / 7.0, EXACT);
    assert!(d.assortativity.is_nan());
    assert_eq!(d.spectral_gap, 0.0);
    assert_eq!(d.spectral_gap_weighted, 0.0);
    assert_eq!(d.algebraic_connectivity, 0.0);
    assert!(!d.connected);
    assert_eq!(d.components, 3);
    assert_eq!(d.component_sizes, vec![3, 3, 1]);
    assert_eq!(d.largest_component, 3);
    close(d.avg_shortest_path, 1.0, EXACT);
    assert_eq!(d.triangles, 2);
    // Two triangles: 2(3/6 − (6/12)²).
    close(d.modularity, 0.5, 1e-12);
    let nm = &a.nodes;
    all_close(&nm.closeness[..6], (2.0 / 2.0) * (2.0 / 6.0), EXACT);
    close(nm.closeness[6], 0.0, EXACT);
    all_close(&nm.betweenness, 0.0, EXACT);
    // Katz with α = 0.9/2: 10 on the triangles, 1 on the isolated node.
    all_close(&nm.katz[..6], 10.0 / 601f64.sqrt(), POWER);
    close(nm.katz[6], 1.0 / 601f64.sqrt(), POWER);
    all_close(&nm.eigenvector[..6], 1.0 / 6f64.sqrt(), POWER);
    close(nm.eigenvector[6], 0.0, POWER);
    all_close(&a.ricci, 0.75, EXACT);
}

#[test]
fn tiny_graphs_have_documented_values() {
    let a = run(&graph(0, &[]));
    let d = &a.descriptors;
    for (name, v) in [
        ("mean_degree", d.mean_degree),
        ("median_degree", d.median_degree),
        ("avg_clustering", d.avg_clustering),
        ("assortativity", d.assortativity),
        ("spectral_gap", d.spectral_gap),
        ("algebraic_connectivity", d.algebraic_connectivity),
        ("modularity", d.modularity),
        ("avg_shortest_path", d.avg_shortest_path),
        ("rich_club", d.rich_club),
    ] {
        assert!(v.is_nan(), "{name} = {v} on the empty graph");
    }
    assert_eq!((d.components, d.largest_component, d.connected), (0, 0, false));
    let a = run(&graph(1, &[]));
    let d = &a.descriptors;
    assert_eq!((d.mean_degree, d.avg_clustering, d.avg_shortest_path), (0.0, 0.0, 0.0));
    assert!(d.spectral_gap.is_nan() && d.algebraic_connectivity.is_nan() && d.modularity.is_nan());
    assert!(d.connected);
    assert_eq!(a.nodes.closeness, vec![0.0]);
    close(a.nodes.eigenvector[0], 1.0, EXACT);
    // Single edge: κ = 1 (μ_x = μ_y).
    let a = run(&graph(2, &[(0, 1)]));
    assert_eq!(a.ricci, vec![1.0]);
    close(a.descriptors.spectral_gap, 2.0, EXACT);
    close(a.descriptors.algebraic_connectivity, 2.0, EXACT);
}

#[test]
fn edge_lengths_alignment_and_strength() {
    let g = analysis::Graph::new(4, &[(0, 1), (1, 2), (2, 3)], Some(&[1.0, 2.0, 3.5])).unwrap();
    let theta = [0.0, 0.0, 0.0, 1.0];
    // cos values 1, −1, 0; node 3 has zero net force and is left out.
    let force = [[2.0, 0.0], [-1.0, 0.0], [0.0, 5.0], [0.0, 0.0]];
    let nodes = analysis::NodeData { theta: &theta, force: &force };
    let a = analysis::analyse(&g, Some(&[1.0, 2.0, 3.0]), Some(nodes), &Default::default()).unwrap();
    let d = &a.descriptors;
    close(d.force_alignment_variance, 2.0 / 3.0, EXACT);
    close(d.avg_edge_distance, 2.0, EXACT);
    close(d.distance_variance, 2.0 / 3.0, EXACT);
    close(d.interaction_strength, 6.5, EXACT);
    // Onnela on a triangle with weights 1, 1, 0.5 (max 1): cbrt(0.5) at each node.
    let t = analysis::Graph::new(3, &[(0, 1), (1, 2), (0, 2)], Some(&[1.0, 1.0, 0.5])).unwrap();
    close(run(&t).descriptors.avg_clustering_weighted, 0.5f64.cbrt(), EXACT);
}
