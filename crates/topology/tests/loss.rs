//! The loss against hand values and its gradient against central finite differences.

mod common;

use common::random_graph;
use shared::rng::SplitMix64;
use topology::generate::{WeightKind, random_geometric_graph};
use topology::{GraphRef, LossConfig, PersistenceOptions, loss_of_diagram, persistence, topo_loss, topo_loss_batch};

fn loss_value(nodes: usize, i: &[u32], j: &[u32], w: &[f64], cfg: &LossConfig) -> f64 {
    topo_loss(GraphRef::new(nodes, i, j, w), cfg).unwrap().value
}

#[test]
fn cycle_loss_is_the_square_of_the_essential_loop_and_of_the_h0_bars() {
    // Raw weights 1..=5 normalise to 1, .75, .5, .25, 0 on the 5-cycle: H0 bars of length
    // 0 (dropped), .25, .5, .75; the loop is born at 0 (the weakest edge): length 0.
    let (i, j) = ([0, 1, 2, 3, 4], [1, 2, 3, 4, 0]);
    let l = topo_loss(GraphRef::new(5, &i, &j, &[5.0, 4.0, 3.0, 2.0, 1.0]), &LossConfig::default()).unwrap();
    assert!((l.l0 - (0.25f64.powi(2) + 0.5f64.powi(2) + 0.75f64.powi(2))).abs() < 1e-15);
    assert_eq!(l.l1, 0.0);
    // With an extra pendant edge of raw weight 0 the weights become 1, .8, .6, .4, .2, 0 and
    // the loop is born at 0.2: L1 = 0.04.
    let (i, j) = ([0, 1, 2, 3, 4, 0], [1, 2, 3, 4, 0, 5]);
    let l = topo_loss(GraphRef::new(6, &i, &j, &[5.0, 4.0, 3.0, 2.0, 1.0, 0.0]), &LossConfig::default()).unwrap();
    assert!((l.l1 - 0.04).abs() < 1e-15, "{}", l.l1);
}

#[test]
fn several_components_cost_one_each_and_epsilon_zeroes_short_bars() {
    // Two components (equal weights: no finite bar has length): the second essential H0
    // bar has length 1 and is not a target.
    let l = topo_loss(GraphRef::new(4, &[0, 2], &[1, 3], &[1.0, 1.0]), &LossConfig::default()).unwrap();
    assert_eq!(l.l0, 1.0);
    // A bar of length 5e-5 < ε counts as zero; with ε = 0 it counts.
    let w = [1.0, 1.0 - 5e-5, 0.0];
    let (i, j) = ([0, 1, 2], [1, 2, 3]);
    assert_eq!(loss_value(4, &i, &j, &w, &LossConfig::default()), 1.0);
    let with = loss_value(4, &i, &j, &w, &LossConfig { epsilon: 0.0, ..LossConfig::default() });
    assert!((with - (1.0 + 2.5e-9)).abs() < 1e-15, "{with}");
}

#[test]
fn missing_target_bars_count_as_length_zero() {
    // β1* = 1 on a tree: no H1 bar, so the target term adds 1.
    let cfg = LossConfig { beta1: 1, ..LossConfig::default() };
    let l = topo_loss(GraphRef::new(3, &[0, 1], &[1, 2], &[1.0, 0.0]), &cfg).unwrap();
    assert_eq!(l.l1, 1.0);
}

#[test]
fn single_edge_or_equal_weights_normalise_to_one_with_zero_gradient() {
    let l = topo_loss(GraphRef::new(2, &[0], &[1], &[0.3]), &LossConfig::default()).unwrap();
    assert_eq!(l.weights, vec![1.0]);
    assert_eq!(l.grad_raw, vec![0.0]);
    assert_eq!(l.value, 0.0);
}

/// Node count and edge columns.
type Case = (usize, Vec<u32>, Vec<u32>, Vec<f64>);

/// Raw weights, distinct and well separated, on graphs that have every kind of term.
fn gradient_cases() -> Vec<Case> {
    let mut rng = SplitMix64::new(41);
    let mut cases = Vec::new();
    for c in 0..30 {
        let nodes = 4 + rng.below(10) as usize;
        let (i, j, w) = random_graph(&mut rng, nodes, [0.3, 0.5, 0.8][c % 3], |r| 0.5 + 2.0 * r.uniform());
        cases.push((nodes, i, j, w));
    }
    for (seed, kind) in [(1, WeightKind::Smooth), (2, WeightKind::Uniform)] {
        let g = random_geometric_graph(50, 12.0, kind, seed);
        let raw: Vec<f64> = g.w.iter().map(|w| 0.2 + 3.0 * w).collect();
        cases.push((g.nodes, g.i, g.j, raw));
    }
    cases
}

#[test]
fn gradient_matches_central_differences() {
    let cfg = LossConfig::default();
    let h = 1e-7;
    let mut checked = 0;
    for (c, (nodes, i, j, w)) in gradient_cases().into_iter().enumerate() {
        let mut sorted = w.clone();
        sorted.sort_by(f64::total_cmp);
        let gap = sorted.windows(2).map(|p| p[1] - p[0]).fold(f64::INFINITY, f64::min);
        if gap < 1e3 * h {
            continue; // a tie within the step would switch the pairing
        }
        let loss = topo_loss(GraphRef::new(nodes, &i, &j, &w), &cfg).unwrap();
        let near_eps = loss.terms.iter().any(|t| t.length > 0.0 && (t.length - cfg.epsilon).abs() < 1e-4);
        if near_eps {
            continue;
        }
        for k in 0..w.len() {
            let (mut up, mut down) = (w.clone(), w.clone());
            up[k] += h;
            down[k] -= h;
            let fd = (loss_value(nodes, &i, &j, &up, &cfg) - loss_value(nodes, &i, &j, &down, &cfg)) / (2.0 * h);
            let g = loss.grad_raw[k];
            assert!(
                (fd - g).abs() <= 1e-6 * (1.0 + g.abs()),
                "case {c} edge {k}: analytic {g}, finite difference {fd}"
            );
            checked += 1;
        }
        // The normalised gradient, by differences of the normalised weights (inside (0, 1):
        // the end points cannot move both ways).
        for k in 0..w.len() {
            if loss.weights[k] == 0.0 || loss.weights[k] == 1.0 {
                continue;
            }
            let (mut up, mut down) = (loss.weights.clone(), loss.weights.clone());
            up[k] += h;
            down[k] -= h;
            let f = |x: &[f64]| {
                let d = persistence(GraphRef::new(nodes, &i, &j, x), &PersistenceOptions::default()).unwrap();
                let (l0, l1, _) = loss_of_diagram(&d, &cfg);
                l0 + l1
            };
            let fd = (f(&up) - f(&down)) / (up[k] - down[k]);
            let g = loss.grad_normalised[k];
            assert!((fd - g).abs() <= 1e-6 * (1.0 + g.abs()), "case {c} edge {k}: dL/dw̃ {g}, finite difference {fd}");
        }
    }
    assert!(checked > 500, "only {checked} derivatives checked");
}

#[test]
fn gradient_is_nonzero_where_bars_are_and_batch_matches_single() {
    let g = random_geometric_graph(80, 14.0, WeightKind::Uniform, 5);
    let raw: Vec<f64> = g.w.iter().map(|w| 1.0 + w).collect();
    let single = topo_loss(GraphRef::new(g.nodes, &g.i, &g.j, &raw), &LossConfig::default()).unwrap();
    assert!(single.l1 > 0.0 && single.grad_raw.iter().any(|&x| x != 0.0));
    let graphs = vec![GraphRef::new(g.nodes, &g.i, &g.j, &raw); 5];
    let batch = topo_loss_batch(&graphs, &LossConfig::default()).unwrap();
    assert!(batch.iter().all(|b| *b == single));
}
