//! Joint training on the tiny scene's recorded data (data/fixtures/egnn): the topological
//! loss through burn equals the topology crate's value and gradient, the data loss switches
//! from Huber to MSE on schedule, warm restarts reset the optimizer, a run is reproducible
//! bit for bit, λ_topo = 0 computes no persistence, and divergence stops with a clear
//! message that keeps the best checkpoint.

use burn::prelude::*;
use egnn::{Dataset, Snapshot, Split};
use pinn::loss::topo_term;
use pinn::predict::{Outputs, predict_all};
use pinn::train::{Domain, PinnConfig, TrainOptions, device, train};
use topology::{GraphRef, LossConfig};

fn tiny_scene() -> shared::Scene {
    shared::Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/scenes/tiny.toml")).unwrap()
}

fn tiny_data() -> Vec<Snapshot> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/fixtures/egnn");
    let data = Dataset::load(std::path::Path::new(dir)).unwrap();
    assert_eq!(data.snapshots.len(), 11);
    data.snapshots
}

fn config(scene: &shared::Scene, epochs: usize) -> PinnConfig {
    let mut c = PinnConfig::from_scene(scene);
    c.epochs = epochs;
    c.batch_size = 2;
    c.patience = 0;
    c.lambda_topo = 0.05; // the tiny scene's λ_topo is "auto"
    c
}

#[test]
fn topological_loss_through_burn_equals_the_topology_crate() {
    let data = tiny_data();
    // Three snapshots in one batch: two with the label magnitudes as weights, one with all
    // weights equal (constant loss, zero gradient).
    let snaps: Vec<&Snapshot> = vec![&data[0], &data[5], &data[9]];
    let mut raw: Vec<Vec<f64>> = snaps[..2]
        .iter()
        .map(|s| s.pair_force.as_ref().unwrap().iter().map(|f| (f[0].hypot(f[1]) as f32) as f64).collect())
        .collect();
    raw.push(vec![0.75; snaps[2].pairs.len()]);
    let mut offsets = vec![0];
    for r in &raw {
        offsets.push(offsets.last().unwrap() + r.len());
    }
    let flat: Vec<f32> = raw.iter().flatten().map(|&x| x as f32).collect();
    let p = flat.len();
    let ad = device().autodiff();
    let w = Tensor::<1>::from_data(TensorData::new(flat, [p]), &ad).require_grad();
    let nodes: Vec<usize> = snaps.iter().map(|s| s.num_particles()).collect();
    let pairs: Vec<&[[u32; 2]]> = snaps.iter().map(|s| s.pairs.as_slice()).collect();
    let cfg = LossConfig::default();
    let (value, stats) = topo_term(w.clone(), &nodes, &pairs, &offsets, &cfg).unwrap();
    assert_eq!(stats.diagrams, 3);
    assert!(stats.active_bars > 0);
    let grads = value.backward();
    let g: Vec<f32> = w.grad(&grads).unwrap().into_data().convert::<f32>().try_to_vec::<f32>().unwrap();

    let mut expected_value = 0.0;
    let mut expected_grad = Vec::new();
    for (s, r) in snaps.iter().zip(&raw) {
        let i: Vec<u32> = s.pairs.iter().map(|p| p[0]).collect();
        let j: Vec<u32> = s.pairs.iter().map(|p| p[1]).collect();
        let l = topology::topo_loss(GraphRef::new(s.num_particles(), &i, &j, r), &cfg).unwrap();
        expected_value += l.value / 3.0;
        expected_grad.extend(l.grad_raw.iter().map(|g| g / 3.0));
    }
    let v = value.into_scalar::<f32>() as f64;
    eprintln!("L_topo burn {v} topology {expected_value}");
    assert!((v - expected_value).abs() <= 1e-5 * expected_value.abs().max(1.0), "{v} vs {expected_value}");
    let scale = expected_grad.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(scale > 0.0);
    let worst = g.iter().zip(&expected_grad).map(|(a, b)| (*a as f64 - b).abs()).fold(0.0, f64::max);
    eprintln!("max |grad burn − grad topology| = {worst:.3e} (max |grad| {scale:.3e})");
    assert!(worst <= 1e-4 * scale, "gradient mismatch {worst} (scale {scale})");
    // The constant snapshot gets no gradient.
    assert!(g[offsets[2]..].iter().all(|&x| x == 0.0));
}

#[test]
fn huber_switches_to_mse_and_restarts_reset_the_optimizer() {
    let scene = tiny_scene();
    let data = tiny_data();
    let split = Split::from_scene(&scene, data.len()).unwrap();
    let mut c = config(&scene, 7);
    c.huber_epochs = 3;
    c.restart_period = 1; // cycles of 1, 2, 4 epochs: restarts at the start of epochs 1 and 3
    c.lambda_topo = 0.0;
    let options = TrainOptions { checkpoint_dir: None, trace_steps: true, warm_start: None };
    let t = train(&data, &split, Domain::of(&scene), &c, &options, &mut |_| {}).unwrap();
    let forms: Vec<&str> = t.state.history.iter().map(|r| r.loss_form.as_str()).collect();
    assert_eq!(forms, ["huber", "huber", "huber", "mse", "mse", "mse", "mse"]);
    let steps_per_epoch = split.train.len().div_ceil(c.batch_size);
    let restarts: Vec<usize> = t.trace.iter().filter(|s| s.restarted).map(|s| s.step).collect();
    assert_eq!(restarts, [steps_per_epoch, 3 * steps_per_epoch]);
    for s in &t.trace {
        if s.restarted || s.step == 0 {
            assert_eq!(s.learning_rate, c.learning_rate, "step {}", s.step);
            assert_eq!(s.optimizer_states, 0, "moments not reset at step {}", s.step);
        } else {
            assert!(s.learning_rate < c.learning_rate);
            assert!(s.optimizer_states > 0);
        }
    }
}

#[test]
fn same_seed_same_checkpoint_and_metrics_and_no_persistence_without_topology() {
    let scene = tiny_scene();
    let data = tiny_data();
    let split = Split::from_scene(&scene, data.len()).unwrap();
    let c = config(&scene, 3);
    assert!(c.lambda_topo > 0.0);
    let run = |c: &PinnConfig| {
        let dir = tempfile::tempdir().unwrap();
        let options =
            TrainOptions { checkpoint_dir: Some(dir.path().to_path_buf()), trace_steps: false, warm_start: None };
        let t = train(&data, &split, Domain::of(&scene), c, &options, &mut |_| {}).unwrap();
        assert!(dir.path().join("best.bpk").exists());
        let mut out = Outputs::default();
        predict_all(&t, &data, "pinn", "full", c.lambda_topo, &mut out).unwrap();
        let reloaded = pinn::train::load(dir.path()).unwrap();
        let mut again = Outputs::default();
        predict_all(&reloaded, &data, "pinn", "full", c.lambda_topo, &mut again).unwrap();
        assert_eq!(out.particles.fx, again.particles.fx, "a reloaded checkpoint predicts the same");
        (t, out)
    };
    let (a, out_a) = run(&c);
    let (b, out_b) = run(&c);
    // Parameter ids inside best.bpk are random per process, so compare what the weights do.
    assert_eq!(out_a.particles.fx, out_b.particles.fx);
    assert_eq!(out_a.metrics.r2, out_b.metrics.r2);
    assert_eq!(out_a.pairs.fx, out_b.pairs.fx);
    assert_eq!(a.state.history.len(), b.state.history.len());
    assert!(a.state.timings.diagrams > 0);
    assert!(a.state.history.iter().all(|r| r.topology.is_some()));
    let m = out_a.test.unwrap();
    assert!(m.topology.is_some() && m.force.is_some());

    let mut off = c.clone();
    off.lambda_topo = 0.0;
    let t = train(&data, &split, Domain::of(&scene), &off, &TrainOptions::default(), &mut |_| {}).unwrap();
    assert_eq!(t.state.timings.diagrams, 0, "λ_topo = 0 must build no persistence diagram");
    assert!(t.state.history.iter().all(|r| r.topology.is_none()));
}

#[test]
fn divergence_stops_with_a_message_and_keeps_the_best_checkpoint() {
    let scene = tiny_scene();
    let data = tiny_data();
    let split = Split::from_scene(&scene, data.len()).unwrap();
    let mut c = config(&scene, 40);
    c.learning_rate = 1e4;
    c.grad_clip = 0.0;
    c.restart_period = 40;
    let dir = tempfile::tempdir().unwrap();
    let options = TrainOptions { checkpoint_dir: Some(dir.path().to_path_buf()), trace_steps: false, warm_start: None };
    let err = train(&data, &split, Domain::of(&scene), &c, &options, &mut |_| {}).unwrap_err();
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(msg.starts_with("training diverged at epoch"), "{msg}");
    match &err {
        pinn::Error::Diverged { kept: Some(path), .. } => {
            assert!(msg.contains("the best checkpoint so far"), "{msg}");
            assert!(path.join("best.bpk").exists());
        }
        pinn::Error::Diverged { kept: None, .. } => {
            assert!(msg.contains("no checkpoint had been written yet"), "{msg}")
        }
        other => panic!("unexpected error {other}"),
    }
}

#[test]
fn online_training_sees_the_same_simulation_and_is_reproducible() {
    let scene = tiny_scene();
    let c = config(&scene, 14);
    let run = || pinn::online::train_online(&scene, &c, &TrainOptions::default(), &mut |_| {}).unwrap();
    let a = run();
    // 11 recorded steps; the first epoch starts with the first batch (2 snapshots), then
    // one epoch per new snapshot: 1 + 9 online epochs, then 4 on the complete data.
    assert_eq!(a.snapshots.len(), 11);
    assert_eq!(a.online_epochs, 10);
    assert_eq!(a.trained.state.epochs_done, 14);
    let offline = particles::run::simulate(&scene, &Default::default(), &mut |_, _| {}).unwrap();
    assert_eq!(a.tables.particles.x, offline.tables.particles.x, "the online simulation is the simulation");
    assert_eq!(a.tables.pairs.fx, offline.tables.pairs.fx);
    let b = run();
    let predict = |r: &pinn::online::OnlineRun| {
        let mut out = Outputs::default();
        predict_all(&r.trained, &r.snapshots, "pinn", "full", c.lambda_topo, &mut out).unwrap();
        out.particles.fx
    };
    assert_eq!(predict(&a), predict(&b));
}

#[test]
fn a_huge_topological_weight_without_clipping_stays_finite() {
    // L_topo is bounded (each bar contributes at most 1), so even λ_topo = 1000 without
    // gradient clipping cannot blow the loss up: training runs, every reported term is
    // finite, and the topological term goes down while it dominates.
    let scene = tiny_scene();
    let data = tiny_data();
    let split = Split::from_scene(&scene, data.len()).unwrap();
    let mut c = config(&scene, 6);
    c.lambda_topo = 1000.0;
    c.grad_clip = 0.0;
    let t = train(&data, &split, Domain::of(&scene), &c, &TrainOptions::default(), &mut |_| {}).unwrap();
    let topo: Vec<f64> = t.state.history.iter().map(|r| r.topology.unwrap()).collect();
    assert!(t.state.history.iter().all(|r| r.train_loss.is_finite() && r.validation_loss.is_finite()));
    assert!(topo.last().unwrap() < topo.first().unwrap(), "L_topo per epoch {topo:?}");
}

#[test]
fn online_training_refuses_a_seed_split_before_simulating() {
    let mut scene = tiny_scene();
    scene.learning.split_by = shared::scene::SplitBy::Seed;
    let c = config(&scene, 2);
    let e = pinn::online::train_online(&scene, &c, &TrainOptions::default(), &mut |_| {}).err().unwrap().to_string();
    assert!(e.contains("split_by = `seed`") && e.contains("online"), "{e}");
}
