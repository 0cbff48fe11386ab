//! Bad input gives a clear error naming the edge, node or value, and nothing is written.

use topology::{Error, GraphRef, LossConfig, PersistenceOptions, persistence, topo_loss};

fn diagram_err(nodes: usize, i: &[u32], j: &[u32], w: &[f64]) -> Error {
    persistence(GraphRef::new(nodes, i, j, w), &PersistenceOptions::default()).unwrap_err()
}

fn loss_err(nodes: usize, i: &[u32], j: &[u32], w: &[f64]) -> Error {
    topo_loss(GraphRef::new(nodes, i, j, w), &LossConfig::default()).unwrap_err()
}

#[test]
fn non_finite_negative_and_out_of_range_weights() {
    for (w, needle) in [(f64::NAN, "not finite"), (f64::INFINITY, "not finite"), (-0.5, "outside"), (1.5, "outside")] {
        let e = diagram_err(3, &[0, 1], &[1, 2], &[0.5, w]);
        assert!(matches!(e, Error::BadWeight { edge: 1, .. }), "{e}");
        assert!(e.to_string().contains(needle), "{e}");
    }
    for (w, needle) in [(f64::NAN, "not finite"), (f64::NEG_INFINITY, "not finite"), (-1e-300, "negative")] {
        let e = loss_err(3, &[0, 1], &[1, 2], &[0.5, w]);
        assert!(matches!(e, Error::BadWeight { edge: 1, .. }) && e.to_string().contains(needle), "{e}");
    }
    // −0.0 is a valid weight and sorts as 0.
    let d = persistence(GraphRef::new(3, &[0, 1], &[1, 2], &[-0.0, 0.5]), &PersistenceOptions::default()).unwrap();
    assert_eq!(d.dim(0).filter(|b| !b.essential).map(|b| b.death_edge).collect::<Vec<_>>(), [Some(1), Some(0)]);
}

#[test]
fn self_loops_duplicates_and_ids_beyond_the_count() {
    let e = diagram_err(3, &[0, 2], &[1, 2], &[0.5, 0.5]);
    assert!(matches!(e, Error::SelfLoop { edge: 1, node: 2 }), "{e}");
    let e = loss_err(3, &[0, 1, 2], &[1, 2, 1], &[1.0, 2.0, 3.0]);
    assert!(matches!(e, Error::DuplicateEdge { edge: 2, first: 1, i: 1, j: 2 }), "{e}");
    let e = diagram_err(3, &[0, 1], &[1, 3], &[0.5, 0.5]);
    assert!(matches!(e, Error::NodeOutOfRange { edge: 1, node: 3, nodes: 3 }), "{e}");
    assert_eq!(e.to_string(), "edge 1: node 3 is outside 0..3");
}

#[test]
fn empty_graph_and_mismatched_columns() {
    assert!(matches!(diagram_err(0, &[], &[], &[]), Error::NoNodes));
    assert!(matches!(loss_err(0, &[], &[], &[]), Error::NoNodes));
    assert!(matches!(diagram_err(3, &[0], &[1, 2], &[0.5]), Error::LengthMismatch { i: 1, j: 2, w: 1 }));
    // Nodes without edges are a valid graph: one essential H0 bar each, loss = n − 1.
    let l = topo_loss(GraphRef::new(3, &[], &[], &[]), &LossConfig::default()).unwrap();
    assert_eq!((l.value, l.diagram.bars.len()), (2.0, 3));
}

#[test]
fn bad_epsilon_is_a_config_error() {
    let cfg = LossConfig { epsilon: f64::NAN, ..LossConfig::default() };
    let e = topo_loss(GraphRef::new(2, &[0], &[1], &[1.0]), &cfg).unwrap_err();
    assert!(matches!(e, Error::Config { .. }) && e.to_string().contains("epsilon"), "{e}");
}
