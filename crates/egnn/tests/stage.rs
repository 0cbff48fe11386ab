//! The stage end to end on tables written to a run directory: inputs are joined into
//! snapshots, a model is trained with its checkpoint in `<dir>/egnn/`, and the three
//! output tables are written with provenance; with `split_by = "seed"` the held-out
//! sets come from other simulations, each of which gets its own prediction tables.

use shared::io::{read_provenance, read_table, write_table};
use shared::stage::table_path;
use shared::tables::{
    EdgesTable, MetricsTable, PairPredictionsTable, PairsTable, ParticlePredictionsTable, ParticlesTable,
};

fn write_inputs(scene: &shared::Scene, dir: &std::path::Path, steps: usize) -> Vec<egnn::Snapshot> {
    let n = scene.particles.count;
    let side = scene.domain.side;
    let snaps: Vec<egnn::Snapshot> =
        (0..steps).map(|k| egnn::synthetic::snapshot(scene, 10 * k as u64, n, side, 0.5, scene.seed ^ 3)).collect();
    let (mut p, mut pr, mut e) = (ParticlesTable::default(), PairsTable::default(), EdgesTable::default());
    for s in &snaps {
        let f = s.force.as_ref().unwrap();
        for id in 0..n {
            p.step.push(s.step);
            p.id.push(id as u32);
            p.x.push(s.positions[id][0]);
            p.y.push(s.positions[id][1]);
            p.theta.push(s.theta[id]);
            p.f_x.push(f[id][0]);
            p.f_y.push(f[id][1]);
            for col in [
                &mut p.vx,
                &mut p.vy,
                &mut p.drift_x,
                &mut p.drift_y,
                &mut p.ux,
                &mut p.uy,
                &mut p.sxx,
                &mut p.sxy,
                &mut p.f_int_x,
                &mut p.f_int_y,
                &mut p.f_prop_x,
                &mut p.f_prop_y,
                &mut p.f_hyd_x,
                &mut p.f_hyd_y,
            ] {
                col.push(f64::NAN);
            }
        }
        for (k, (&[i, j], d)) in s.pairs.iter().zip(&s.r_ij).enumerate() {
            let f = s.pair_force.as_ref().unwrap()[k];
            pr.step.push(s.step);
            pr.i.push(i);
            pr.j.push(j);
            pr.fx.push(f[0]);
            pr.fy.push(f[1]);
            e.step.push(s.step);
            e.i.push(i);
            e.j.push(j);
            e.dx.push(d[0]);
            e.dy.push(d[1]);
            e.r2.push(d[0] * d[0] + d[1] * d[1]);
            e.rel_angle.push(f64::NAN);
        }
    }
    let prov = shared::Provenance::new("test", "0", &scene.hash(), scene.seed);
    write_table(&table_path(dir, "particles"), &p, &prov).unwrap();
    write_table(&table_path(dir, "pairs"), &pr, &prov).unwrap();
    write_table(&table_path(dir, "edges"), &e, &prov).unwrap();
    snaps
}

#[test]
fn stage_trains_and_writes_three_tables() {
    let mut scene = shared::Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/scenes/tiny.toml")).unwrap();
    scene.learning.epochs = 2;
    let dir = tempfile::tempdir().unwrap();
    let snaps = write_inputs(&scene, dir.path(), 6);
    let data = egnn::Dataset::load(dir.path()).unwrap();
    assert_eq!(data.snapshots, snaps, "tables round-trip into the same snapshots");
    assert_eq!(data.unmatched_pairs.0, 0);

    let summary = egnn::stage::run(&scene, dir.path()).unwrap();
    assert!(summary.starts_with("egnn: 6 snapshots"), "{summary}");
    let pairs: PairPredictionsTable = read_table(&table_path(dir.path(), "pair_predictions")).unwrap();
    let parts: ParticlePredictionsTable = read_table(&table_path(dir.path(), "particle_predictions")).unwrap();
    let metrics: MetricsTable = read_table(&table_path(dir.path(), "metrics")).unwrap();
    assert_eq!(pairs.step.len(), snaps.iter().map(|s| s.pairs.len()).sum::<usize>());
    assert_eq!(parts.step.len(), 6 * scene.particles.count);
    assert_eq!(metrics.split, vec!["validation".to_string(), "test".to_string()]);
    assert!(metrics.r2[1].is_finite() && metrics.pair_r2[1].is_finite());
    let prov = read_provenance(&table_path(dir.path(), "metrics")).unwrap().unwrap();
    assert_eq!(prov.stage, "egnn");
    assert!(egnn::train::Checkpoint::latest(&egnn::stage::checkpoint_dir(dir.path())).unwrap().is_some());
}

#[test]
fn seed_split_trains_on_the_run_and_tests_on_other_simulations() {
    let mut scene = shared::Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/scenes/tiny.toml")).unwrap();
    scene.learning.epochs = 2;
    scene.learning.split_by = shared::scene::SplitBy::Seed;
    let dir = tempfile::tempdir().unwrap();
    let own = write_inputs(&scene, dir.path(), 4);

    // Without the held-out simulations: an error naming the first one's directory and seed.
    let runs = shared::stage::seed_runs(&scene, dir.path()).unwrap();
    assert_eq!(runs.iter().map(|r| (r.set, r.seed)).collect::<Vec<_>>(), vec![("validation", 8), ("test", 9)]);
    let e = egnn::stage::run(&scene, dir.path()).unwrap_err().to_string();
    assert!(
        e.contains("validation set") && e.contains("seed 8") && e.contains(&runs[0].dir.display().to_string()),
        "{e}"
    );
    assert!(!table_path(dir.path(), "metrics").exists(), "nothing written on error");

    let mut held_out = Vec::new();
    for (run, steps) in runs.iter().zip([3, 2]) {
        std::fs::create_dir_all(&run.dir).unwrap();
        held_out.push(write_inputs(&run.scene(&scene), &run.dir, steps));
    }
    assert_ne!(held_out[0][0].positions, own[0].positions, "another seed, another simulation");
    let data = egnn::SplitData::load(&scene, dir.path()).unwrap();
    assert_eq!(
        (data.split.train.clone(), data.split.validation.clone(), data.split.test.clone()),
        ((0..4).collect(), (4..7).collect(), (7..9).collect())
    );
    assert_eq!(data.data.snapshots[4..7], held_out[0][..]);

    let summary = egnn::stage::run(&scene, dir.path()).unwrap();
    assert!(summary.starts_with("egnn: 9 snapshots (4 train / 3 validation / 2 test)"), "{summary}");
    // Each run directory holds the predictions of its own snapshots.
    for (d, snaps) in [(dir.path(), &own), (runs[0].dir.as_path(), &held_out[0]), (runs[1].dir.as_path(), &held_out[1])]
    {
        let pairs: PairPredictionsTable = read_table(&table_path(d, "pair_predictions")).unwrap();
        let parts: ParticlePredictionsTable = read_table(&table_path(d, "particle_predictions")).unwrap();
        let expected: Vec<u64> = snaps.iter().flat_map(|s| std::iter::repeat_n(s.step, s.pairs.len())).collect();
        assert_eq!(pairs.step, expected, "{}", d.display());
        let keys: Vec<(u32, u32)> = snaps.iter().flat_map(|s| s.pairs.iter().map(|&[i, j]| (i, j))).collect();
        assert_eq!(pairs.i.iter().copied().zip(pairs.j.iter().copied()).collect::<Vec<_>>(), keys);
        assert_eq!(parts.step.len(), snaps.len() * scene.particles.count);
    }
    let metrics: MetricsTable = read_table(&table_path(dir.path(), "metrics")).unwrap();
    assert_eq!(metrics.split, vec!["validation".to_string(), "test".to_string()]);
    assert!(!table_path(&runs[1].dir, "metrics").exists());
    // The provenance records the tables of all three simulations.
    let prov = read_provenance(&table_path(dir.path(), "metrics")).unwrap().unwrap();
    assert_eq!(prov.inputs.len(), 9, "{:?}", prov.inputs.keys());
    assert!(prov.inputs.contains_key("seeds/9/edges.parquet"), "{:?}", prov.inputs.keys());
}
