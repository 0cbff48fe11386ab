//! The stage on a tiny run directory: tables in, three tables out with provenance;
//! bad tables give one clear error and write nothing.

use analysis::stage;
use shared::io::{read_provenance, read_table, write_table};
use shared::stage::table_path;
use shared::tables::{DescriptorsTable, EdgeMetricsTable, EdgesTable, NodeMetricsTable, PairsTable, ParticlesTable};

fn write_inputs(dir: &std::path::Path, drop_pair: bool) {
    let scene = shared::Scene::embedded_default();
    let prov = shared::stage::provenance("test", "0", &scene, &[]).unwrap();
    let mut particles = ParticlesTable::default();
    let mut pairs = PairsTable::default();
    let mut edges = EdgesTable::default();
    for step in [10u64, 20] {
        // Four particles; a triangle 0-1-2 plus 2-3 at step 10, a path at step 20.
        for id in 0..4u32 {
            particles.step.push(step);
            particles.id.push(id);
            particles.x.push(id as f64);
            particles.y.push(0.0);
            particles.theta.push(0.3 * id as f64);
            for col in [
                &mut particles.vx,
                &mut particles.vy,
                &mut particles.drift_x,
                &mut particles.drift_y,
                &mut particles.ux,
                &mut particles.uy,
                &mut particles.sxx,
                &mut particles.sxy,
                &mut particles.f_int_x,
                &mut particles.f_int_y,
                &mut particles.f_prop_x,
                &mut particles.f_prop_y,
                &mut particles.f_hyd_x,
                &mut particles.f_hyd_y,
                &mut particles.f_x,
                &mut particles.f_y,
            ] {
                col.push(0.0);
            }
        }
        let list: &[(u32, u32)] =
            if step == 10 { &[(0, 1), (1, 2), (0, 2), (2, 3)] } else { &[(0, 1), (1, 2), (2, 3)] };
        for (k, &(i, j)) in list.iter().enumerate() {
            edges.step.push(step);
            edges.i.push(i);
            edges.j.push(j);
            edges.dx.push(1.0);
            edges.dy.push(0.0);
            edges.r2.push(1.0 + k as f64);
            edges.rel_angle.push(0.0);
            if !(drop_pair && k == 1) {
                pairs.step.push(step);
                pairs.i.push(i);
                pairs.j.push(j);
                pairs.fx.push(3.0 * (k + 1) as f64);
                pairs.fy.push(4.0 * (k + 1) as f64);
            }
        }
    }
    write_table(&table_path(dir, "particles"), &particles, &prov).unwrap();
    write_table(&table_path(dir, "pairs"), &pairs, &prov).unwrap();
    write_table(&table_path(dir, "edges"), &edges, &prov).unwrap();
}

#[test]
fn stage_writes_three_tables_with_provenance() {
    let dir = tempfile::tempdir().unwrap();
    write_inputs(dir.path(), false);
    let scene = shared::Scene::embedded_default();
    let line = stage::run(&scene, dir.path()).unwrap();
    assert!(line.starts_with("analysed 2 steps"), "{line}");
    let d: DescriptorsTable = read_table(&table_path(dir.path(), "descriptors")).unwrap();
    assert_eq!(d.step, vec![10, 20]);
    assert_eq!(d.run, vec!["ground_truth", "ground_truth"]);
    assert_eq!(d.triangles, vec![1.0, 0.0]);
    // ‖f‖ = 5, 10, 15, 20 at step 10.
    assert_eq!(d.interaction_strength[0], 50.0);
    let n: NodeMetricsTable = read_table(&table_path(dir.path(), "node_metrics")).unwrap();
    assert_eq!(n.id.len(), 8);
    let e: EdgeMetricsTable = read_table(&table_path(dir.path(), "edge_metrics")).unwrap();
    assert_eq!(e.i.len(), 7);
    let prov = read_provenance(&table_path(dir.path(), "edge_metrics")).unwrap().unwrap();
    assert_eq!(prov.stage, "analysis");
    assert_eq!(prov.inputs.len(), 3);
}

#[test]
fn an_edge_without_a_force_is_an_error_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    write_inputs(dir.path(), true);
    let err = stage::run(&shared::Scene::embedded_default(), dir.path()).unwrap_err();
    assert!(err.to_string().contains("step 10, edge (1, 2) has no row in the pairs table"), "{err}");
    for t in stage::OUTPUTS {
        assert!(!table_path(dir.path(), t).exists());
    }
}

#[test]
fn the_scene_sets_the_path_sources_and_a_smaller_limit_samples() {
    let mut scene = shared::Scene::embedded_default();
    assert_eq!(stage::config(&scene).path_sources, 2000);
    scene.topology.path_sources = 3;
    let cfg = stage::config(&scene);
    assert_eq!((cfg.path_sources, cfg.seed), (3, scene.seed));
    // Four particles, three sources: the same columns, estimated values.
    let dir = tempfile::tempdir().unwrap();
    write_inputs(dir.path(), false);
    stage::run(&scene, dir.path()).unwrap();
    let n: NodeMetricsTable = read_table(&table_path(dir.path(), "node_metrics")).unwrap();
    assert_eq!(n.id.len(), 8);
    assert!(n.betweenness.iter().chain(&n.closeness).all(|v| v.is_finite() && *v >= 0.0));
    let d: DescriptorsTable = read_table(&table_path(dir.path(), "descriptors")).unwrap();
    assert!(d.avg_shortest_path.iter().all(|v| v.is_finite() && *v >= 1.0));
}
