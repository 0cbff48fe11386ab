//! Bad input gives a clear error or a documented value, never a panic.

mod common;

use analysis::{AnalysisConfig, Error, Graph, NodeData, analyse};
use common::*;

#[test]
fn ids_out_of_range_are_named() {
    let err = Graph::new(3, &[(0, 1), (1, 7)], None).unwrap_err();
    assert!(matches!(err, Error::NodeOutOfRange { edge: 1, id: 7, nodes: 3, .. }), "{err}");
    assert!(err.to_string().contains("node id 7 out of range 0..3"), "{err}");
}

#[test]
fn nan_negative_and_infinite_weights_are_rejected() {
    for bad in [f64::NAN, -1.0, f64::INFINITY] {
        let err = Graph::new(3, &[(0, 1), (1, 2)], Some(&[1.0, bad])).unwrap_err();
        assert!(matches!(err, Error::BadWeight { edge: 1, what: "weight", .. }), "{err}");
    }
    let g = Graph::new(3, &[(0, 1), (1, 2)], None).unwrap();
    let err = analyse(&g, Some(&[1.0, f64::NAN]), None, &AnalysisConfig::default()).unwrap_err();
    assert!(matches!(err, Error::BadWeight { what: "distance", .. }), "{err}");
}

#[test]
fn self_loops_duplicates_and_lengths_are_rejected() {
    assert!(matches!(Graph::new(3, &[(1, 1)], None), Err(Error::SelfLoop { node: 1, .. })));
    assert!(matches!(
        Graph::new(3, &[(0, 1), (2, 0), (1, 0)], None),
        Err(Error::DuplicateEdge { edge: 2, first: 0, i: 0, j: 1 })
    ));
    assert!(matches!(Graph::new(3, &[(0, 1)], Some(&[])), Err(Error::Length { .. })));
    let g = Graph::new(2, &[(0, 1)], None).unwrap();
    let theta = [0.0];
    let force = [[0.0, 0.0]; 2];
    let err = analyse(&g, None, Some(NodeData { theta: &theta, force: &force }), &Default::default()).unwrap_err();
    assert!(matches!(err, Error::Length { what: "theta", got: 1, expected: 2 }), "{err}");
    let theta = [0.0, f64::NAN];
    let err = analyse(&g, None, Some(NodeData { theta: &theta, force: &force }), &Default::default()).unwrap_err();
    assert!(matches!(err, Error::BadNodeValue { node: 1, what: "theta", .. }), "{err}");
}

#[test]
fn bad_settings_are_named() {
    let g = Graph::new(2, &[(0, 1)], None).unwrap();
    for cfg in [
        AnalysisConfig { louvain_seeds: 0, ..Default::default() },
        AnalysisConfig { resolution: f64::NAN, ..Default::default() },
        AnalysisConfig { ricci_alpha: 1.0, ..Default::default() },
        AnalysisConfig { path_sources: 1, ..Default::default() },
    ] {
        assert!(matches!(analyse(&g, None, None, &cfg), Err(Error::Config { .. })));
    }
}

#[test]
fn isolated_nodes_and_zero_weights_have_documented_values() {
    // A triangle with one zero-weight edge, plus two isolated nodes.
    let g = Graph::new(5, &[(0, 1), (1, 2), (0, 2)], Some(&[1.0, 0.0, 2.0])).unwrap();
    let a = run(&g);
    let d = &a.descriptors;
    assert_eq!(d.components, 3);
    assert_eq!(d.spectral_gap, 0.0);
    assert_eq!(d.spectral_gap_weighted, 0.0);
    assert_eq!(a.nodes.closeness[3], 0.0);
    assert_eq!(a.nodes.degree[4], 0);
    assert!(a.ricci.iter().all(|k| k.is_finite()));
    // Every weight zero: the weighted descriptors are undefined, the rest are not.
    let z = Graph::new(3, &[(0, 1), (1, 2)], Some(&[0.0, 0.0])).unwrap();
    let a = run(&z);
    let d = &a.descriptors;
    assert!(d.modularity.is_nan() && d.avg_clustering_weighted.is_nan());
    assert_eq!(d.spectral_gap_weighted, 0.0);
    assert!(d.modularity_unweighted.is_finite() && d.spectral_gap.is_finite());
    assert!(a.ricci.iter().all(|k| k.is_nan()), "μ undefined without any force");
}
