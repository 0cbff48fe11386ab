//! The stage contract: the three tables with provenance, an empty `fields` table
//! without a fluid, and observation noise on the labels only.

mod common;

use particles::stage;
use shared::io::{read_provenance, read_table};
use shared::stage::table_path;
use shared::tables::{FieldsTable, PairsTable, ParticlesTable};

#[test]
fn tiny_writes_three_tables_with_provenance() {
    let scene = common::tiny();
    let dir = tempfile::tempdir().unwrap();
    let summary = stage::run(&scene, dir.path()).unwrap();
    assert!(summary.contains("rows: particles"), "{summary}");
    let p: ParticlesTable = read_table(&table_path(dir.path(), "particles")).unwrap();
    let recorded = scene.record.recorded_steps(scene.time.steps).count();
    assert_eq!(p.step.len(), recorded * scene.particles.count);
    let q: PairsTable = read_table(&table_path(dir.path(), "pairs")).unwrap();
    assert!(!q.step.is_empty());
    let f: FieldsTable = read_table(&table_path(dir.path(), "fields")).unwrap();
    let nodes = scene.fluid.as_ref().unwrap().nodes;
    assert_eq!(f.step.len(), recorded * nodes * nodes);
    for name in stage::OUTPUTS {
        let prov = read_provenance(&table_path(dir.path(), name)).unwrap().unwrap();
        assert_eq!(prov.stage, stage::NAME);
        assert_eq!(prov.scene_hash, scene.hash());
    }
    assert!(p.x.iter().chain(&p.y).all(|v| (0.0..scene.domain.side).contains(v)));
}

#[test]
fn without_fluid_the_fields_table_is_empty_and_the_flow_is_zero() {
    let mut scene = common::tiny();
    scene.fluid = None;
    scene.noise.observation_noise = 0.1;
    let dir = tempfile::tempdir().unwrap();
    stage::run(&scene, dir.path()).unwrap();
    let f: FieldsTable = read_table(&table_path(dir.path(), "fields")).unwrap();
    assert!(f.step.is_empty());
    let p: ParticlesTable = read_table(&table_path(dir.path(), "particles")).unwrap();
    assert!(p.ux.iter().chain(&p.sxx).chain(&p.f_hyd_x).all(|v| *v == 0.0));
    // Observation noise: the label minus its exact terms is N(0, 0.1²).
    let resid: Vec<f64> = (0..p.step.len()).map(|k| p.f_x[k] - p.f_int_x[k] - p.f_prop_x[k] - p.f_hyd_x[k]).collect();
    let m = resid.len() as f64;
    let mean = resid.iter().sum::<f64>() / m;
    let sd = (resid.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt();
    assert!((sd - 0.1).abs() < 5.0 * 0.1 / (2.0 * m).sqrt(), "sd {sd} over {m} rows");
    assert!(mean.abs() < 5.0 * 0.1 / m.sqrt());
}
