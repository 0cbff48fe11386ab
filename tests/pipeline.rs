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
