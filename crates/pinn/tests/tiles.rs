//! Joint training in spatial tiles: the tiles' L_data sum to the untiled L_data and their
//! accumulated gradients equal the untiled gradients for every parameter of the EGNN and
//! the refinement (the EGNN alone through egnn's burn-free backward pass), a tiled run follows the untiled one (tiled validation included), and a
//! batch that needs tiles is refused while a term that needs whole snapshots is on.

use burn::module::{Module, ModuleVisitor, Param, ParamId};
use burn::optim::GradientsParams;
use burn::prelude::*;
use egnn::tile::{self, Tiling};
use egnn::{Snapshot, Split};
use pinn::Joint;
use pinn::train::{Domain, PinnConfig, Timings, TrainOptions, data_gradients, device, train};
use shared::scene::LossForm;

const SIDE: f64 = 40.0;
const CUTOFF: f64 = 2.0;

fn scene() -> shared::Scene {
    let mut s = shared::Scene::default();
    s.domain.side = SIDE;
    s.force.cutoff = CUTOFF;
    let l = &mut s.learning;
    (l.width, l.layers, l.pinn_width, l.fourier_features) = (8, 2, 8, 8);
    s
}

fn snapshots(count: usize) -> Vec<Snapshot> {
    let scene = scene();
    (0..count as u64).map(|k| egnn::synthetic::snapshot(&scene, k, 400, SIDE, 0.6, 23)).collect()
}

/// The scene's full model (EGNN + refinement) with the data loss only.
fn config(epochs: usize) -> PinnConfig {
    let mut c = PinnConfig::from_scene(&scene());
    (c.epochs, c.batch_size, c.huber_epochs, c.patience) = (epochs, 2, 1, 0);
    (c.lambda_phys, c.lambda_topo, c.topo_form) = (0.0, 0.0, LossForm::Paper);
    c
}

fn tiling(max_edges_per_batch: usize) -> Tiling {
    Tiling { max_edges_per_batch, side: SIDE, cutoff: CUTOFF }
}

fn directed_edges(refs: &[&Snapshot]) -> usize {
    refs.iter().map(|s| 2 * s.pairs.len()).sum()
}

fn split() -> Split {
    Split { train: vec![0, 1], validation: vec![2], test: vec![3] }
}

struct Collect<'a> {
    grads: &'a GradientsParams,
    out: Vec<(ParamId, Vec<f32>)>,
}

impl ModuleVisitor for Collect<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let g = self.grads.get::<D>(param.id).expect("every parameter has a gradient");
        self.out.push((param.id, g.into_data().try_into_vec::<f32>().unwrap()));
    }
}

fn gradients(model: &Joint, grads: &GradientsParams) -> Vec<(ParamId, Vec<f32>)> {
    let mut v = Collect { grads, out: Vec::new() };
    model.visit(&mut v);
    v.out
}

fn worst_relative(a: &[(ParamId, Vec<f32>)], b: &[(ParamId, Vec<f32>)]) -> f64 {
    assert_eq!(a.len(), b.len());
    let mut worst = 0.0f64;
    for ((ia, ga), (ib, gb)) in a.iter().zip(b) {
        assert_eq!(ia, ib);
        let scale = ga.iter().fold(0.0f64, |m, x| m.max(x.abs() as f64)).max(1e-12);
        let diff = ga.iter().zip(gb).fold(0.0f64, |m, (x, y)| m.max((x - y).abs() as f64));
        worst = worst.max(diff / scale);
    }
    worst
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(1e-30)
}

#[test]
fn tiled_data_objective_and_gradients_equal_the_untiled_ones() {
    let data = snapshots(4);
    // One epoch first, so that the refinement's output layer (zero at the start) and
    // everything behind it have non-zero gradients.
    let trained =
        train(&data, &split(), Domain::of(&scene()), &config(1), &TrainOptions::default(), &mut |_| {}).unwrap();
    let ad = device().autodiff();
    let joint = trained.model.clone().fork(&ad).train();
    // The EGNN alone, whose tiles take egnn's burn-free backward pass.
    let alone = Joint { refinement: None, ..joint.clone() };
    assert!(alone.egnn_only() && !joint.egnn_only());
    let refs: Vec<&Snapshot> = vec![&data[0], &data[1]];
    let total = directed_edges(&refs);
    let cfg = config(1);
    for (model, huber) in [(&joint, false), (&joint, true), (&alone, false), (&alone, true)] {
        let name = if model.egnn_only() { "EGNN alone" } else { "EGNN + refinement" };
        let mut t = Timings::default();
        let (v0, g0) =
            data_gradients(model, &refs, None, &trained.scaling, trained.fourier.as_ref(), &cfg, huber, &ad, &mut t);
        let g0 = gradients(model, &g0);
        assert!(g0.len() > if model.egnn_only() { 15 } else { 20 }, "{name}: every parameter");
        for (fraction, per_side) in [(0.6, 2), (0.36, 3)] {
            let layout = tile::plan(&refs, Some(&tiling((total as f64 * fraction) as usize)), 2).unwrap().unwrap();
            assert_eq!(layout.per_side, per_side);
            let (v, g) = data_gradients(
                model,
                &refs,
                Some(&layout),
                &trained.scaling,
                trained.fourier.as_ref(),
                &cfg,
                huber,
                &ad,
                &mut t,
            );
            let g = gradients(model, &g);
            let (dv, dg) = (relative(v0, v), worst_relative(&g0, &g));
            println!(
                "{name}, huber {huber}, {per_side}x{per_side} tiles: L_data {v0} vs {v} (rel {dv:.2e}), worst gradient rel {dg:.2e}"
            );
            assert!(dv < 1e-5, "L_data {v0} untiled vs {v} tiled");
            assert!(dg < 1e-4, "gradients differ by {dg:.2e} (relative)");
        }
    }
}

#[test]
fn a_tiled_joint_training_run_follows_the_untiled_run() {
    let data = snapshots(4);
    let limit = directed_edges(&[&data[0], &data[1]]) * 6 / 10;
    let runs: Vec<_> = [None, Some(tiling(limit))]
        .into_iter()
        .map(|t| {
            let config = PinnConfig { tiling: t, ..config(2) };
            train(&data, &split(), Domain::of(&scene()), &config, &TrainOptions::default(), &mut |_| {}).unwrap()
        })
        .collect();
    for (a, b) in runs[0].state.history.iter().zip(&runs[1].state.history) {
        println!(
            "epoch {}: train {} / {}, validation {} / {}, grad norm {} / {}",
            a.epoch, a.train_loss, b.train_loss, a.validation_loss, b.validation_loss, a.grad_norm, b.grad_norm
        );
        assert!(relative(a.train_loss, b.train_loss) < 1e-4);
        assert!(relative(a.grad_norm, b.grad_norm) < 1e-4);
        assert!(relative(a.validation_loss, b.validation_loss) < 1e-4);
    }
}

#[test]
fn tiles_are_refused_while_a_term_needs_whole_snapshots() {
    let data = snapshots(4);
    let limit = directed_edges(&[&data[0], &data[1]]) * 6 / 10;
    let run = |c: PinnConfig| {
        train(&data, &split(), Domain::of(&scene()), &c, &TrainOptions::default(), &mut |_| {}).unwrap_err().to_string()
    };
    let tiled = PinnConfig { tiling: Some(tiling(limit)), ..config(1) };
    for (key, c) in [
        ("learning.lambda_topo", PinnConfig { lambda_topo: 0.05, ..tiled.clone() }),
        ("learning.lambda_phys", PinnConfig { lambda_phys: 0.1, ..tiled.clone() }),
    ] {
        let err = run(c);
        println!("{err}");
        assert!(err.starts_with(&format!("config `{key}` = ")), "{err}");
        assert!(err.contains("needs whole snapshots") && err.contains(&format!("set {key} to 0")), "{err}");
        assert!(err.contains(&format!("learning.max_edges_per_batch = {limit}")) && !err.contains('\n'), "{err}");
    }
    // Within the limit the same terms train as before.
    let whole = PinnConfig { lambda_phys: 0.1, tiling: Some(tiling(1_000_000)), ..config(1) };
    train(&data, &split(), Domain::of(&scene()), &whole, &TrainOptions::default(), &mut |_| {}).unwrap();
    // A tile layout that would wrap around the box.
    let mut deep = PinnConfig { tiling: Some(tiling(limit)), ..config(1) };
    deep.model.layers = 10;
    let err = run(deep);
    println!("{err}");
    assert!(err.starts_with(&format!("config `learning.max_edges_per_batch` = {limit}:")), "{err}");
}

#[test]
fn configurations_saved_without_tiling_still_load() {
    let config = PinnConfig::from_scene(&scene());
    assert_eq!(config.tiling, Some(tiling(500_000)));
    let mut value = serde_json::to_value(&config).unwrap();
    value.as_object_mut().unwrap().remove("tiling");
    let old: PinnConfig = serde_json::from_value(value).unwrap();
    assert_eq!(old.tiling, None);
    let back: PinnConfig = serde_json::from_str(&serde_json::to_string(&config).unwrap()).unwrap();
    assert_eq!(back, config);
}
