//! The two-stage training of the learning stage on the tiny scene's recorded data
//! (data/fixtures/egnn): every loss term of the full model is consistent with the truth,
//! the warm start loads the EGNN bit-exactly, and `lambda_topo = "auto"` never reads the
//! test split.

use burn::prelude::*;
use egnn::{Dataset, Snapshot, Split};
use pinn::batch::{PhysicsScaling, PinnBatch};
use pinn::predict::predict;
use pinn::stage::{choose, refine};
use pinn::topo::{TopoPrior, fixed_scale_term};
use pinn::train::{Domain, PinnConfig, TrainOptions, WarmStart, device, initial, train};
use shared::scene::{LambdaTopo, LossForm};
use topology::Diagram;

fn tiny_scene() -> shared::Scene {
    shared::Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/scenes/tiny.toml")).unwrap()
}

fn tiny_data() -> Vec<Snapshot> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/fixtures/egnn");
    Dataset::load(std::path::Path::new(dir)).unwrap().snapshots
}

fn values(t: Tensor<1>) -> Vec<f32> {
    t.into_data().convert::<f32>().try_to_vec::<f32>().unwrap()
}

/// The true pair magnitudes of `snaps`, flat, as an autodiff leaf, and the pair offsets.
fn truth_weights(snaps: &[&Snapshot]) -> (Tensor<1>, Vec<usize>) {
    let mut flat = Vec::new();
    let mut offsets = vec![0];
    for s in snaps {
        flat.extend(s.pair_force.as_ref().unwrap().iter().map(|f| f[0].hypot(f[1]) as f32));
        offsets.push(flat.len());
    }
    let n = flat.len();
    (Tensor::<1>::from_data(TensorData::new(flat, [n]), &device().autodiff()).require_grad(), offsets)
}

#[test]
fn the_truth_sits_at_the_floor_of_every_term_of_the_full_model() {
    let data = tiny_data();
    let scene = tiny_scene();
    let split = Split::from_scene(&scene, data.len()).unwrap();
    let train: Vec<&Snapshot> = split.train.iter().map(|&i| &data[i]).collect();
    let ad = device().autodiff();

    // Data terms: zero with zero gradient at the labels.
    let scaling = egnn::Scaling::fit(train.iter().copied());
    let batch = PinnBatch::new(&train, &scaling, None, &ad);
    let g = &batch.graph;
    let target = g.force_target.clone().unwrap();
    let at_truth = target.clone().require_grad();
    let l = egnn::train::data_loss(at_truth.clone(), target, scaling.force_scale, None);
    assert_eq!(values(l.clone()), [0.0]);
    let grads = l.backward();
    assert!(values(at_truth.grad(&grads).unwrap().reshape([-1])).iter().all(|&x| x == 0.0));

    // Physics: momentum and antisymmetry at the true pair forces, dissipation at the true
    // per-particle forces with the recorded drift velocity.
    let p = g.num_pairs();
    let pair = g.pair_target.clone().unwrap().mul_scalar(scaling.pair_scale);
    let edge_force = Tensor::cat(vec![pair.clone(), pair.neg()], 0).require_grad();
    let force = g.force_target.clone().unwrap().mul_scalar(scaling.force_scale).require_grad();
    let scales = PhysicsScaling::fit(train.iter().copied());
    let terms = pinn::loss::physics_of(edge_force.clone(), force.clone(), &batch, &scales);
    let dissipation = terms.dissipation.clone().expect("the fixture records the drift velocity");
    for (name, v) in [("momentum", terms.momentum.clone()), ("antisymmetry", terms.antisymmetry.clone())] {
        assert!(values(v)[0].abs() < 1e-10, "{name} at the truth");
    }
    assert_eq!(values(dissipation.clone()), [0.0], "dissipation at the truth");
    let grads = terms.total().backward();
    let ge = values(edge_force.grad(&grads).unwrap().reshape([-1]));
    let gf = values(force.grad(&grads).unwrap().reshape([-1]));
    assert_eq!(ge.len(), 4 * p);
    let worst = ge.iter().chain(&gf).fold(0.0f32, |m, x| m.max(x.abs()));
    eprintln!("physics at the truth: largest gradient component {worst:.3e}");
    // What remains is the f32 rounding of each snapshot's sum of f and −f (the momentum
    // gradient is 2 Σ f / s²); one unit-scale perturbation of a force gives gradients of order 1.
    assert!(worst < 1e-4, "physics gradient at the truth: {worst}");
    assert_eq!(
        pinn::loss::ground_truth_dissipation(&train, scaling.force_scale, &scales),
        Some(0.0),
        "the labels pay no dissipation hinge"
    );

    // match: zero with zero gradient at the truth.
    let prior = TopoPrior::fit(LossForm::Match, &train, 1e-4).unwrap();
    let truths: Vec<Diagram> = train.iter().map(|s| prior.truth_diagram(s).unwrap()).collect();
    let truth_refs: Vec<&Diagram> = truths.iter().collect();
    let (w, offsets) = truth_weights(&train);
    let (v, stats) = fixed_scale_term(w.clone(), &prior, &train, &offsets, &truth_refs).unwrap();
    assert!(stats.active_bars > 0);
    let value = values(v.clone())[0];
    assert!(value.abs() < 1e-12, "match at the truth: {value}");
    let grads = v.backward();
    let gw = values(w.grad(&grads).unwrap());
    assert!(gw.iter().all(|x| x.abs() < 1e-5), "match gradient at the truth");

    // prior: β* minimises the truth's mean loss on the training split; the truth is near
    // that floor but, as a prior that pulls every bar to length 0 or 1, not stationary.
    let prior = TopoPrior::fit(LossForm::Prior, &train, 1e-4).unwrap();
    for b0 in 0..4 {
        for b1 in 0..4 {
            let other = TopoPrior { beta: [b0, b1], ..prior.clone() };
            let mean = other.truth_mean(&train).unwrap();
            assert!(mean >= prior.truth_train - 1e-12, "β* = {:?} is not the best: {b0},{b1} gives {mean}", prior.beta);
        }
    }
    eprintln!("prior: β* = {:?}, truth's L_topo on train {:.4}", prior.beta, prior.truth_train);
    assert!(prior.truth_train < 0.5, "per-bar means are below 1/2 at the best β*");

    // paper: the study's form is not at its floor at the truth (why it is kept only for the
    // record): its value is far above 0.
    let i: Vec<u32> = train[0].pairs.iter().map(|p| p[0]).collect();
    let j: Vec<u32> = train[0].pairs.iter().map(|p| p[1]).collect();
    let raw: Vec<f64> = train[0].pair_force.as_ref().unwrap().iter().map(|f| f[0].hypot(f[1])).collect();
    let paper =
        topology::topo_loss(topology::GraphRef::new(train[0].num_particles(), &i, &j, &raw), &Default::default())
            .unwrap();
    assert!(paper.value > 0.1 && paper.grad_raw.iter().any(|g| *g != 0.0), "paper form at the truth: {}", paper.value);
}

#[test]
fn the_warm_start_predicts_exactly_the_egnns_forces() {
    let scene = tiny_scene();
    let data = tiny_data();
    let split = Split::from_scene(&scene, data.len()).unwrap();
    let mut c = PinnConfig::egnn_only(&scene);
    c.epochs = 3;
    let egnn = train(&data, &split, Domain::of(&scene), &c, &TrainOptions::default(), &mut |_| {}).unwrap();
    let mut full = PinnConfig::from_scene(&scene).finetuned(&scene);
    full.lambda_topo = 0.05;
    let options = TrainOptions { warm_start: Some(WarmStart::of(&egnn)), ..Default::default() };
    let start = initial(&data, &split, Domain::of(&scene), &full, &options).unwrap();
    assert!(start.model.refinement.is_some());
    let refs: Vec<&Snapshot> = data.iter().collect();
    let (a, b) = (predict(&egnn, &refs), predict(&start, &refs));
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.force, y.force, "step {}", x.step);
        assert_eq!(x.pair_force, y.pair_force, "step {}", x.step);
    }
    // Fine-tuning then selects by validation loss with the start as the first candidate.
    full.epochs = 2;
    full.restart_period = 2;
    let tuned = train(&data, &split, Domain::of(&scene), &full, &options, &mut |_| {}).unwrap();
    let s = tuned.state.start_validation_loss.unwrap();
    assert_eq!(s, egnn.state.best_validation_loss, "the warm start's validation loss is the EGNN's");
    assert!(tuned.state.best_validation_loss <= s);
    assert_eq!(tuned.state.epochs_done, 2);
}

#[test]
fn auto_lambda_never_reads_the_test_split() {
    let mut scene = tiny_scene();
    scene.learning.lambda_topo = LambdaTopo::Auto;
    scene.learning.lambda_grid = vec![0.0, 0.05];
    scene.learning.finetune_epochs = 2;
    let data = tiny_data();
    let split = Split::from_scene(&scene, data.len()).unwrap();
    let mut c = PinnConfig::egnn_only(&scene);
    c.epochs = 2;
    let egnn = train(&data, &split, Domain::of(&scene), &c, &TrainOptions::default(), &mut |_| {}).unwrap();
    // The same selection with the test snapshots' labels replaced by NaN: any read of
    // them would change a loss or fail.
    let mut poisoned = data.clone();
    for &i in &split.test {
        let s = &mut poisoned[i];
        for f in s.force.iter_mut().flatten().chain(s.pair_force.iter_mut().flatten()) {
            *f = [f64::NAN, f64::NAN];
        }
    }
    let config = PinnConfig::from_scene(&scene).finetuned(&scene);
    let dir = tempfile::tempdir().unwrap();
    let set = |d: &[Snapshot]| Dataset { snapshots: d.to_vec(), unmatched_pairs: (0, 0.0) };
    let clean = refine(&scene, &set(&data), &split, dir.path(), "pinn", &egnn, &config).unwrap();
    let dirty = refine(&scene, &set(&poisoned), &split, dir.path(), "pinn", &egnn, &config).unwrap();
    assert_eq!(clean.curve.len(), 2);
    assert_eq!(clean.curve, dirty.curve, "the validation curve depends on the test split");
    assert!(clean.curve.iter().all(|(_, v)| v.is_finite()));
    assert_eq!(clean.chosen.config.lambda_topo, dirty.chosen.config.lambda_topo);
    assert_eq!(clean.chosen.config.lambda_topo, clean.curve[choose(&clean.curve)].0);
    assert!(dir.path().join("pinn").join("lambda.csv").exists());
    // Ties go to the smaller λ.
    assert_eq!(choose(&[(0.0, 1.0), (0.1, 1.0), (0.5, 0.5), (1.0, 0.5)]), 2);
}
