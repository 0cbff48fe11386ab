//! Training on the tiny scene's recorded data: the validation loss falls below a fixed threshold,
//! runs are bit-for-bit reproducible, resume equals an uninterrupted run, and a saved
//! checkpoint predicts exactly what the in-memory model predicts.

use egnn::data::{Snapshot, Split};
use egnn::predict::predict;
use egnn::train::{Checkpoint, TrainOptions, TrainingConfig, device, train};

/// burn's flex device RNG is process-global: two trainings seeding it from parallel test
/// threads interleave their draws. Every test here that trains takes this lock, so each
/// run sees only its own seed (a real run trains one model per process).
static DEVICE_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn tiny_scene() -> shared::Scene {
    shared::Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/scenes/tiny.toml")).unwrap()
}

/// The tiny scene's recorded ground truth (11 snapshots of 24 particles), written by the
/// simulate and graph stages into `data/fixtures/egnn/`.
fn tiny_data(_scene: &shared::Scene) -> Vec<Snapshot> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/fixtures/egnn");
    let data = egnn::Dataset::load(std::path::Path::new(dir)).unwrap();
    assert_eq!(data.snapshots.len(), 11);
    assert_eq!(data.unmatched_pairs.0, 0);
    data.snapshots
}

fn config(scene: &shared::Scene, epochs: usize) -> TrainingConfig {
    TrainingConfig::from_scene(scene).with_epochs(epochs).with_batch_size(1)
}

#[test]
fn validation_loss_falls_below_threshold() {
    let _serial = DEVICE_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let scene = tiny_scene();
    let data = tiny_data(&scene);
    let split = Split::from_scene(&scene, data.len()).unwrap();
    let cfg = config(&scene, 60);
    let trained = train(&data, &split, &cfg, &TrainOptions::default(), &mut |_| {}).unwrap();
    let h = &trained.state.history;
    let first = h[0].validation_loss;
    let best = trained.state.best_validation_loss;
    eprintln!("validation loss: epoch 0 {first:.4}, best {best:.4} at epoch {}", trained.state.best_epoch);
    // Epoch 0 is about 0.4; a model that learned the pair law is below 0.05 (measured 0.0116).
    assert!(best < 0.05, "best validation loss {best}");
    assert!(best < 0.1 * first);
}

#[test]
fn same_seed_same_run_and_resume_equals_uninterrupted() {
    let _serial = DEVICE_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let scene = tiny_scene();
    let data = tiny_data(&scene);
    let split = Split::from_scene(&scene, data.len()).unwrap();
    // Restart period 1 epoch so the resumed part crosses a warm restart (optimizer reset).
    let cfg = config(&scene, 4).with_restart_period(1).with_restart_mult(1);
    let dir = tempfile::tempdir().unwrap();
    let ck = dir.path().join("egnn");

    let full = train(&data, &split, &cfg, &TrainOptions::default(), &mut |_| {}).unwrap();
    let again = train(&data, &split, &cfg, &TrainOptions::default(), &mut |_| {}).unwrap();
    assert_eq!(full.state.history, again.state.history, "same seed, same losses to the bit");

    let half = cfg.clone().with_epochs(2);
    let opts = TrainOptions { checkpoint_dir: Some(ck.clone()), resume: true };
    train(&data, &split, &half, &TrainOptions { resume: false, ..opts.clone() }, &mut |_| {}).unwrap();
    // Resuming with a larger epoch budget (the only change allowed) continues the run.
    let saved = Checkpoint::latest(&ck).unwrap().unwrap();
    assert_eq!(saved.state().unwrap().epochs_done, 2);
    let resumed = train(&data, &split, &cfg, &opts, &mut |_| {}).unwrap();
    assert_eq!(resumed.state.history, full.state.history, "resume replays the uninterrupted run");

    let refs: Vec<&Snapshot> = data.iter().collect();
    let a = predict(&full.model, &refs, &full.scaling, 4);
    let b = predict(&resumed.model, &refs, &resumed.scaling, 4);
    assert_eq!(a, b);
}

#[test]
fn checkpoint_round_trip_predicts_identically() {
    let _serial = DEVICE_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let scene = tiny_scene();
    let data = tiny_data(&scene);
    let split = Split::from_scene(&scene, data.len()).unwrap();
    let cfg = config(&scene, 3);
    let dir = tempfile::tempdir().unwrap();
    let opts = TrainOptions { checkpoint_dir: Some(dir.path().to_path_buf()), resume: false };
    let trained = train(&data, &split, &cfg, &opts, &mut |_| {}).unwrap();
    let loaded = Checkpoint::latest(dir.path()).unwrap().unwrap().load_best(&device()).unwrap();
    assert_eq!(loaded.scaling, trained.scaling);
    assert_eq!(loaded.split, trained.split);
    let refs: Vec<&Snapshot> = data.iter().collect();
    let a = predict(&trained.model, &refs, &trained.scaling, 4);
    let b = predict(&loaded.model, &refs, &loaded.scaling, 4);
    assert_eq!(a, b, "bitwise identical predictions after save/load");
}

/// Found by the `checkpoint` fuzz target: a `latest` pointer holding `\0\n\n;` put its
/// newlines into the error message. A pointer that is not one folder name is refused in
/// one line.
#[test]
fn fuzz_checkpoint_latest_with_control_characters_is_a_one_line_error() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["\0\n\n;", "../elsewhere", "a/b", ".", ""] {
        std::fs::write(dir.path().join("latest"), bad).unwrap();
        let e = Checkpoint::latest(dir.path()).unwrap_err().to_string();
        assert!(e.contains("latest: names ") && !e.contains('\n'), "{bad:?}: {e}");
    }
}
