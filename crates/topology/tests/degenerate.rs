//! Persistence and the loss gradient on degenerate inputs (model.md §10: never silently
//! write NaN): all weights equal, a single edge, a disconnected graph, ties between some
//! weights, and a zero-weight edge. Each case gives finite values and gradients, is
//! deterministic, and does not depend on the order the edges are given in.

use topology::{GraphRef, LossConfig, PersistenceOptions, persistence, topo_loss};

struct Case {
    name: &'static str,
    nodes: usize,
    i: Vec<u32>,
    j: Vec<u32>,
    w: Vec<f64>,
}

fn cases() -> Vec<Case> {
    // K5 edges.
    let (mut ki, mut kj) = (Vec::new(), Vec::new());
    for a in 0..5u32 {
        for b in a + 1..5 {
            ki.push(a);
            kj.push(b);
        }
    }
    vec![
        Case { name: "K5 all equal", nodes: 5, i: ki.clone(), j: kj.clone(), w: vec![0.7; 10] },
        Case { name: "one edge", nodes: 2, i: vec![0], j: vec![1], w: vec![0.3] },
        Case { name: "one edge and isolated nodes", nodes: 5, i: vec![3], j: vec![1], w: vec![0.9] },
        Case {
            name: "disconnected with ties",
            nodes: 8,
            i: vec![0, 1, 2, 4, 5, 6],
            j: vec![1, 2, 0, 5, 6, 7],
            w: vec![1.0, 1.0, 0.5, 1.0, 0.5, 0.5],
        },
        Case {
            name: "cycle with tied weakest edges",
            nodes: 6,
            i: vec![0, 1, 2, 3, 4, 5],
            j: vec![1, 2, 3, 4, 5, 0],
            w: vec![0.9, 0.2, 0.6, 0.2, 0.9, 0.6],
        },
        Case {
            name: "K5 two levels",
            nodes: 5,
            i: ki,
            j: kj,
            w: vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
        },
    ]
}

#[test]
fn degenerate_weights_give_finite_deterministic_losses_and_gradients() {
    let cfg = LossConfig::default();
    for c in cases() {
        let g = GraphRef::new(c.nodes, &c.i, &c.j, &c.w);
        let a = topo_loss(g, &cfg).unwrap_or_else(|e| panic!("{}: {e}", c.name));
        assert!(a.value.is_finite() && a.l0.is_finite() && a.l1.is_finite(), "{}: {}", c.name, a.value);
        assert_eq!(a.grad_raw.len(), c.w.len(), "{}", c.name);
        assert!(a.grad_raw.iter().chain(&a.grad_normalised).chain(&a.weights).all(|v| v.is_finite()), "{}", c.name);
        assert!(a.weights.iter().all(|w| (0.0..=1.0).contains(w)), "{}: {:?}", c.name, a.weights);
        let b = topo_loss(g, &cfg).unwrap();
        assert_eq!(a.value.to_bits(), b.value.to_bits(), "{}", c.name);
        assert_eq!(a.grad_raw, b.grad_raw, "{}", c.name);
        // Reversed edge order (and i, j swapped): the same loss, the gradient permuted.
        let rev = |v: &[u32]| v.iter().rev().copied().collect::<Vec<_>>();
        let (ri, rj) = (rev(&c.j), rev(&c.i));
        let rw: Vec<f64> = c.w.iter().rev().copied().collect();
        let r = topo_loss(GraphRef::new(c.nodes, &ri, &rj, &rw), &cfg).unwrap();
        assert!((r.value - a.value).abs() < 1e-12, "{}: {} vs {}", c.name, r.value, a.value);
        let d = persistence(GraphRef::new(c.nodes, &c.i, &c.j, &c.w), &PersistenceOptions::default()).unwrap();
        let e = persistence(GraphRef::new(c.nodes, &ri, &rj, &rw), &PersistenceOptions::default()).unwrap();
        assert_eq!(d.dim(0).count(), e.dim(0).count(), "{}", c.name);
        assert_eq!(d.dim(1).count(), e.dim(1).count(), "{}", c.name);
    }
}

#[test]
fn equal_weights_and_single_edges_have_zero_gradient_and_components_count_once_each() {
    let cfg = LossConfig::default();
    let all = cases();
    for c in &all[..3] {
        let l = topo_loss(GraphRef::new(c.nodes, &c.i, &c.j, &c.w), &cfg).unwrap();
        assert!(l.grad_raw.iter().all(|g| *g == 0.0), "{}: {:?}", c.name, l.grad_raw);
        assert!(l.weights.iter().all(|w| *w == 1.0), "{}", c.name);
    }
    // One edge and three isolated nodes: four components, three beyond β0* = 1.
    let c = &all[2];
    let l = topo_loss(GraphRef::new(c.nodes, &c.i, &c.j, &c.w), &cfg).unwrap();
    let d = persistence(GraphRef::new(c.nodes, &c.i, &c.j, &c.w), &PersistenceOptions::default()).unwrap();
    assert_eq!(d.dim(0).filter(|b| b.essential).count(), 4);
    assert_eq!(l.l0, 3.0, "{l:?}");
    // The tied cycle keeps exactly one essential H1 bar, born at the tied weakest value.
    let c = &all[4];
    let d = persistence(GraphRef::new(c.nodes, &c.i, &c.j, &c.w), &PersistenceOptions::default()).unwrap();
    let h1: Vec<_> = d.dim(1).collect();
    assert_eq!(h1.len(), 1);
    assert!(h1[0].essential && h1[0].birth == 0.2, "{:?}", h1[0]);
}
