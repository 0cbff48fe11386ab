//! Transfer: a checkpoint applied to another run (`pinn predict --model`), its refusals,
//! the burn-free pass against burn's, and a learned-force rollout with a transferred model.

use std::path::Path;

use egnn::{Dataset, Split};
use pinn::train::{Domain, PinnConfig, TrainOptions, train};
use pinn::transfer::{Model, Predictor, Source, check, predict_run};

fn tiny_scene() -> shared::Scene {
    shared::Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/scenes/tiny.toml")).unwrap()
}

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/fixtures/egnn");

/// Trains `config` for two epochs on the tiny fixture with its checkpoint in `dir`, and
/// records the scene there as the pipeline does.
fn trained(scene: &shared::Scene, mut config: PinnConfig, dir: &Path) {
    let data = Dataset::load(Path::new(FIXTURE)).unwrap().snapshots;
    let split = Split::from_scene(scene, data.len()).unwrap();
    config.epochs = 2;
    config.batch_size = 4;
    let options = TrainOptions { checkpoint_dir: Some(dir.to_path_buf()), trace_steps: false, warm_start: None };
    train(&data, &split, Domain::of(scene), &config, &options, &mut |_| {}).unwrap();
    std::fs::write(dir.join(pinn::transfer::SCENE_FILE), scene.to_toml()).unwrap();
}

fn copy_run(to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for t in ["particles", "pairs", "edges"] {
        let f = format!("{t}.parquet");
        std::fs::copy(Path::new(FIXTURE).join(&f), to.join(&f)).unwrap();
    }
}

#[test]
fn a_transferred_egnn_predicts_another_run_and_labels_its_rows_with_its_origin() {
    let scene = tiny_scene();
    let tmp = tempfile::tempdir().unwrap();
    let model_dir = tmp.path().join("source/pinn/egnn");
    trained(&scene, PinnConfig::egnn_only(&scene), &model_dir);
    let target = tmp.path().join("target");
    copy_run(&target);
    let line = predict_run(&scene, &target, &model_dir).unwrap();
    assert!(line.contains("`egnn@tiny`") && line.contains("burn-free"), "{line}");
    let pairs: shared::tables::PairPredictionsTable =
        shared::io::read_table(&shared::stage::table_path(&target, "pair_predictions")).unwrap();
    let metrics: shared::tables::MetricsTable =
        shared::io::read_table(&shared::stage::table_path(&target, "metrics")).unwrap();
    let data = Dataset::load(&target).unwrap();
    let total: usize = data.snapshots.iter().map(|s| s.pairs.len()).sum();
    assert_eq!(pairs.run.len(), total);
    assert!(pairs.run.iter().all(|r| r == "egnn@tiny"));
    assert_eq!(metrics.split, vec!["all".to_string()]);
    assert!(metrics.condition[0].starts_with("transfer from "));

    // The burn-free pass of the transfer equals burn's forward pass on the same model.
    let model = Model::load(&model_dir).unwrap();
    assert!(model.egnn_only());
    let refs: Vec<&egnn::Snapshot> = data.snapshots.iter().collect();
    let burn = pinn::predict::predict(&model.trained, &refs);
    let mut predictor = Predictor::new(model.trained.clone());
    for (s, b) in data.snapshots.iter().zip(&burn) {
        let ours = predictor.predict(s);
        let scale = b.pair_force.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for (x, y) in ours.pair_force.iter().zip(&b.pair_force) {
            assert!((x[0] - y[0]).abs().max((x[1] - y[1]).abs()) <= 1e-4 * scale, "{x:?} vs {y:?}");
        }
    }
}

#[test]
fn a_run_that_cannot_provide_the_models_inputs_is_refused_in_one_line() {
    let scene = tiny_scene();
    let tmp = tempfile::tempdir().unwrap();
    let egnn_dir = tmp.path().join("source/pinn/egnn");
    trained(&scene, PinnConfig::egnn_only(&scene), &egnn_dir);
    let egnn = Model::load(&egnn_dir).unwrap();
    let mut other = scene.clone();
    other.force.cutoff *= 0.9;
    let e = check(&egnn, &other).unwrap_err().to_string();
    assert!(e.contains("force.cutoff") && !e.contains('\n'), "{e}");
    let mut dry = scene.clone();
    dry.fluid = None;
    check(&egnn, &dry).expect("the EGNN alone needs no fluid");

    let full_dir = tmp.path().join("source/pinn/pinn");
    let mut full = PinnConfig::from_scene(&scene);
    full.lambda_topo = 0.0;
    trained(&scene, full, &full_dir);
    let full = Model::load(&full_dir).unwrap();
    let e = check(&full, &dry).unwrap_err().to_string();
    assert!(e.contains("stress") && e.contains("no fluid") && !e.contains('\n'), "{e}");

    let e = Model::load(tmp.path()).unwrap_err().to_string();
    assert!(!e.contains('\n'), "{e}");
}

#[test]
fn transfer_from_resolves_a_scene_to_its_sibling_run() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("large");
    match Source::resolve("paper", &out).unwrap() {
        Source::Scene { scene, run } => {
            assert_eq!(scene.name, "paper");
            assert_eq!(run, tmp.path().join("paper"));
        }
        other => panic!("{other:?}"),
    }
    let e = Source::resolve("no-such-scene", &out).unwrap_err().to_string();
    assert!(e.contains("learning.transfer_from"), "{e}");
    let e = Source::resolve("paper", &tmp.path().join("paper")).unwrap_err().to_string();
    assert!(e.contains("own scene"), "{e}");
}

#[test]
fn a_transferred_egnn_drives_a_stable_rollout() {
    let scene = tiny_scene();
    let tmp = tempfile::tempdir().unwrap();
    let model_dir = tmp.path().join("source/pinn/egnn");
    trained(&scene, PinnConfig::egnn_only(&scene), &model_dir);
    let model = Model::load(&model_dir).unwrap();
    let label = model.label();
    let mut learned = pinn::rollout::LearnedForces::new(model.trained, label);
    let options = particles::rollout::RolloutOptions { steps: Some(20), every: 5, ..Default::default() };
    let rc = pinn::rollout::compare_rollouts(&scene, &mut learned, &options).unwrap();
    assert!(rc.comparison.instability.is_none());
    assert_eq!(learned.evaluations(), 20);
    assert!(rc.model_steps_per_second > 0.0 && rc.reference_steps_per_second > 0.0);
}
