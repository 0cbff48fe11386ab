//! `cargo xtask pipeline --scene data/scenes/tiny.toml` runs every stage that exists,
//! and a rerun skips the stages that are up to date.

use std::path::Path;

use shared::Scene;

fn tiny() -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/scenes/tiny.toml")).unwrap()
}

#[test]
fn pipeline_runs_then_skips_up_to_date_stages() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny();
    let first = xtask::pipeline::run_scene(&scene, dir.path(), false).unwrap();
    assert!(!first.is_empty(), "at least one stage exists");
    assert!(first.iter().all(|o| o.status == "ran"), "{first:?}");
    for stage in xtask::pipeline::stages() {
        for table in stage.outputs {
            let path = shared::stage::table_path(dir.path(), table);
            assert!(path.exists(), "stage {} wrote {}", stage.name, path.display());
        }
    }
    let second = xtask::pipeline::run_scene(&scene, dir.path(), false).unwrap();
    assert!(second.iter().all(|o| o.status == "skipped"), "{second:?}");

    // A changed scene makes every stage stale again.
    let mut changed = scene.clone();
    changed.seed += 1;
    let third = xtask::pipeline::run_scene(&changed, dir.path(), false).unwrap();
    assert!(third.iter().all(|o| o.status == "ran"), "{third:?}");
}

#[test]
fn a_seed_split_simulates_the_held_out_sets_and_learns_across_them() {
    let dir = tempfile::tempdir().unwrap();
    let mut scene = tiny();
    scene.learning.split_by = shared::scene::SplitBy::Seed;
    scene.learning.epochs = 2;
    let first = xtask::pipeline::run_scene(&scene, dir.path(), false).unwrap();
    let names: Vec<&str> = first.iter().map(|o| o.stage.as_str()).collect();
    assert_eq!(
        names,
        [
            "simulate",
            "simulate (validation set, seed 8)",
            "simulate (test set, seed 9)",
            "graph",
            "graph (validation set, seed 8)",
            "graph (test set, seed 9)",
            "pinn",
            "topology",
            "analysis"
        ]
    );
    let pinn = first.iter().find(|o| o.stage == "pinn").unwrap();
    assert!(pinn.summary.contains("from 3 simulations (11/11/11)"), "{}", pinn.summary);
    for seed in [8, 9] {
        let run = dir.path().join("seeds").join(seed.to_string());
        let held_out = Scene::load(run.join("scene.toml")).unwrap();
        assert_eq!(held_out.seed, seed);
        for table in ["particles", "edges", "pair_predictions", "particle_predictions"] {
            assert!(shared::stage::table_path(&run, table).exists(), "{table} in {}", run.display());
        }
    }
    let second = xtask::pipeline::run_scene(&scene, dir.path(), false).unwrap();
    assert!(second.iter().all(|o| o.status == "skipped"), "{second:?}");
    let ran = |outcomes: &[xtask::pipeline::StageOutcome]| -> Vec<String> {
        outcomes.iter().filter(|o| o.status == "ran").map(|o| o.stage.clone()).collect()
    };
    // A deleted table of a held-out simulation is rebuilt, bit for bit: nothing after it reruns.
    let edges = shared::stage::table_path(&dir.path().join("seeds/9"), "edges");
    std::fs::remove_file(&edges).unwrap();
    let third = xtask::pipeline::run_scene(&scene, dir.path(), false).unwrap();
    assert_eq!(ran(&third), ["graph (test set, seed 9)"], "{third:?}");
    // A changed one makes the learning stage stale, and only it.
    let mut table: shared::tables::EdgesTable = shared::io::read_table(&edges).unwrap();
    let prov = shared::io::read_provenance(&edges).unwrap().unwrap();
    let rows = shared::Table::len(&table);
    let _last = shared::Table::split_off(&mut table, rows - 1);
    shared::io::write_table(&edges, &table, &prov).unwrap();
    let fourth = xtask::pipeline::run_scene(&scene, dir.path(), false).unwrap();
    assert_eq!(ran(&fourth), ["pinn"], "{fourth:?}");
}
