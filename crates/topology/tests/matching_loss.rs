//! The match loss: zero on equal diagrams, hand values, agreement with W2², and its
//! gradient against central finite differences.

mod common;

use common::random_graph;
use shared::rng::SplitMix64;
use topology::{
    Bar, Diagram, GraphRef, Ground, MatchTerm, PersistenceOptions, Simplex, match_gradient, match_loss, persistence,
    wasserstein,
};

fn diagram_of(nodes: usize, i: &[u32], j: &[u32], w: &[f64], opts: &PersistenceOptions) -> Diagram {
    persistence(GraphRef::new(nodes, i, j, w), opts).unwrap()
}

fn bar(dim: u32, birth: f64, death: f64, birth_edge: Option<u32>, death_edge: Option<u32>) -> Bar {
    Bar {
        dim,
        birth,
        death,
        essential: death_edge.is_none(),
        creator: Simplex::Vertex(0),
        destroyer: None,
        birth_edge,
        death_edge,
    }
}

fn diagram(bars: Vec<Bar>) -> Diagram {
    Diagram { bars, ..Diagram::default() }
}

#[test]
fn zero_with_zero_gradient_on_equal_diagrams() {
    let mut rng = SplitMix64::new(17);
    for case in 0..100 {
        let nodes = 3 + rng.below(12) as usize;
        let (i, j, w) = if case % 2 == 0 {
            random_graph(&mut rng, nodes, 0.6, common::tied)
        } else {
            random_graph(&mut rng, nodes, 0.6, |r| r.uniform())
        };
        let opts = PersistenceOptions { keep_zero_length: case % 4 < 2 };
        let d = diagram_of(nodes, &i, &j, &w, &opts);
        let l = match_loss(&d, &d.clone());
        assert_eq!((l.value, l.h0, l.h1), (0.0, 0.0, 0.0), "case {case}");
        assert_eq!(l.terms.len(), d.bars.len());
        assert!(l.terms.iter().all(|t| t.target.is_some() || t.birth == t.death), "case {case}");
        let g = match_gradient(&l.terms, w.len());
        assert!(g.iter().all(|&x| x == 0.0), "case {case}: {g:?}");
    }
}

#[test]
fn hand_values() {
    // H0: deaths (pred) .9, .5, essential 0 against (truth) .8, essential 0: sorted pairs
    // (.9, .8), (.5, 0) and the pred's essential bar to the diagonal.
    // H1: pred (.6, .2) against truth (.7, .3) and (.4, .35).
    let pred = diagram(vec![
        bar(0, 1.0, 0.5, None, Some(3)),
        bar(0, 1.0, 0.9, None, Some(1)),
        bar(0, 1.0, 0.0, None, None),
        bar(1, 0.6, 0.2, Some(4), Some(0)),
    ]);
    let truth = diagram(vec![
        bar(0, 1.0, 0.0, None, None),
        bar(0, 1.0, 0.8, None, Some(0)),
        bar(1, 0.7, 0.3, Some(1), Some(2)),
        bar(1, 0.4, 0.35, Some(3), Some(4)),
    ]);
    let l = match_loss(&pred, &truth);
    let h0 = 0.1f64.powi(2) + 0.5f64.powi(2) + 0.5;
    let h1 = 0.1f64.powi(2) * 2.0 + 0.05f64.powi(2) / 2.0;
    assert!((l.h0 - h0).abs() < 1e-15, "{} vs {h0}", l.h0);
    assert!((l.h1 - h1).abs() < 1e-15, "{} vs {h1}", l.h1);
    assert_eq!(l.value, l.h0 + l.h1);
    let targets: Vec<Option<(f64, f64)>> = l.terms.iter().map(|t| t.target).collect();
    assert_eq!(targets, vec![Some((1.0, 0.0)), Some((1.0, 0.8)), None, Some((0.7, 0.3))]);
    let g = match_gradient(&l.terms, 5);
    let expect = [2.0 * (0.2 - 0.3), 2.0 * (0.9 - 0.8), 0.0, 2.0 * 0.5, 2.0 * (0.6 - 0.7)];
    for (e, (&got, &want)) in g.iter().zip(&expect).enumerate() {
        assert!((got - want).abs() < 1e-15, "edge {e}: {got} vs {want}");
    }
    // A bar sent to the diagonal: dL/db = b − d, dL/dd = −(b − d).
    let t = MatchTerm { dim: 1, birth_edge: Some(0), death_edge: Some(1), birth: 0.7, death: 0.2, target: None };
    assert_eq!(match_gradient(&[t], 2), vec![0.7 - 0.2, -(0.7 - 0.2)]);
}

#[test]
fn h1_part_is_the_squared_2_wasserstein_distance() {
    let mut rng = SplitMix64::new(23);
    for case in 0..60 {
        let nodes = 5 + rng.below(10) as usize;
        let (i, j, w) = random_graph(&mut rng, nodes, 0.6, |r| r.uniform());
        let (i2, j2, w2) = random_graph(&mut rng, nodes, 0.6, |r| r.uniform());
        let opts = PersistenceOptions::default();
        let (p, t) = (diagram_of(nodes, &i, &j, &w, &opts), diagram_of(nodes, &i2, &j2, &w2, &opts));
        let l = match_loss(&p, &t);
        let pts = |d: &Diagram| d.dim(1).map(|b| (b.birth, b.death)).collect::<Vec<_>>();
        let w2d = wasserstein(&pts(&p), &pts(&t), 2.0, Ground::L2);
        assert!((l.h1 - w2d * w2d).abs() <= 1e-12 * (1.0 + l.h1), "case {case}: {} vs {}", l.h1, w2d * w2d);
        // The value recomputed from the terms (pred side) plus the unmatched true bars.
        let pred_part: f64 = l
            .terms
            .iter()
            .map(|t| match t.target {
                Some((b, d)) => (t.birth - b).powi(2) + (t.death - d).powi(2),
                None => (t.birth - t.death).powi(2) / 2.0,
            })
            .sum();
        assert!(pred_part <= l.value + 1e-12, "case {case}");
    }
}

#[test]
fn gradient_matches_central_finite_differences() {
    let mut rng = SplitMix64::new(29);
    let opts = PersistenceOptions::default();
    let h = 1e-7;
    let (mut checked, mut skipped, mut worst) = (0usize, 0usize, 0.0f64);
    for case in 0..40 {
        let nodes = 4 + rng.below(9) as usize;
        // Distinct weights away from 0 and 1.
        let (i, j, w) = random_graph(&mut rng, nodes, 0.6, |r| 0.05 + 0.9 * r.uniform());
        let truth = if case % 2 == 0 {
            // The same graph under other weights, or another graph.
            let w2: Vec<f64> = w.iter().map(|_| 0.05 + 0.9 * rng.uniform()).collect();
            diagram_of(nodes, &i, &j, &w2, &opts)
        } else {
            let n2 = 4 + rng.below(9) as usize;
            let (i2, j2, w2) = random_graph(&mut rng, n2, 0.6, |r| 0.05 + 0.9 * r.uniform());
            diagram_of(n2, &i2, &j2, &w2, &opts)
        };
        let base = match_loss(&diagram_of(nodes, &i, &j, &w, &opts), &truth);
        let g = match_gradient(&base.terms, w.len());
        let shape = |terms: &[MatchTerm]| -> Vec<_> {
            terms.iter().map(|t| (t.dim, t.birth_edge, t.death_edge, t.target)).collect()
        };
        for e in 0..w.len() {
            let at = |s: f64| {
                let mut wp = w.clone();
                wp[e] += s * h;
                match_loss(&diagram_of(nodes, &i, &j, &wp, &opts), &truth)
            };
            let (plus, minus) = (at(1.0), at(-1.0));
            if shape(&plus.terms) != shape(&base.terms) || shape(&minus.terms) != shape(&base.terms) {
                skipped += 1;
                continue;
            }
            let fd = (plus.value - minus.value) / (2.0 * h);
            let err = (fd - g[e]).abs();
            assert!(err <= 1e-6 * (1.0 + g[e].abs()), "case {case} edge {e}: analytic {} vs fd {fd}", g[e]);
            worst = worst.max(err);
            checked += 1;
        }
    }
    println!("{checked} edges checked, {skipped} skipped (pairing changed), largest |fd - analytic| {worst:.3e}");
    assert!(checked > 500 && skipped * 20 < checked, "checked {checked}, skipped {skipped}");
}
