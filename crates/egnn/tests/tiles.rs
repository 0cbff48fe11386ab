//! Training in spatial tiles: the tiles' losses sum to the untiled loss, their accumulated
//! gradients equal the untiled gradients for every parameter, tiled validation and the
//! burn-free validation of a whole chunk equal untiled validation, a tiled training run
//! follows the untiled one, and a layout whose tiles would wrap around the box is refused
//! with a message naming the scene key.

use burn::module::{Module, ModuleVisitor, Param, ParamId};
use burn::optim::GradientsParams;
use burn::prelude::*;
use egnn::tile::{self, Tiling};
use egnn::train::{TrainOptions, egnn_loss, evaluate_loss, seeded_init, step_gradients, train};
use egnn::{Egnn, EgnnConfig, GraphBatch, Scaling, Snapshot, Split, TrainingConfig};

const SIDE: f64 = 40.0;
const CUTOFF: f64 = 2.0;

fn scene() -> shared::Scene {
    let mut s = shared::Scene::default();
    s.domain.side = SIDE;
    s.force.cutoff = CUTOFF;
    s.learning.width = 8;
    s.learning.layers = 2;
    s
}

/// `count` labelled snapshots of 400 particles (the scene's pair law, propulsion along e_i).
fn snapshots(count: usize) -> Vec<Snapshot> {
    let scene = scene();
    (0..count as u64).map(|k| egnn::synthetic::snapshot(&scene, k, 400, SIDE, 0.6, 17)).collect()
}

fn tiling(max_edges_per_batch: usize) -> Tiling {
    Tiling { max_edges_per_batch, side: SIDE, cutoff: CUTOFF }
}

fn directed_edges(refs: &[&Snapshot]) -> usize {
    refs.iter().map(|s| 2 * s.pairs.len()).sum()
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

fn gradients(model: &Egnn, grads: &GradientsParams) -> Vec<(ParamId, Vec<f32>)> {
    let mut v = Collect { grads, out: Vec::new() };
    model.visit(&mut v);
    v.out
}

/// Largest |a − b| over a parameter's entries relative to its largest |a|, worst parameter.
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
fn tiled_loss_and_gradients_equal_the_untiled_ones() {
    let data = snapshots(2);
    let refs: Vec<&Snapshot> = data.iter().collect();
    let total = directed_edges(&refs);
    let scaling = Scaling::fit(data.iter());
    let ad = egnn::train::device().autodiff();
    let untiled = TrainingConfig::new(EgnnConfig::new().with_width(8).with_layers(2)).with_huber_delta(0.5);
    let model = seeded_init(&ad, 3, || untiled.model.init(&ad));
    for huber in [false, true] {
        let (v0, g0) = step_gradients(&model, &refs, &scaling, &untiled, huber, &ad).unwrap();
        let g0 = gradients(&model, &g0);
        for (fraction, per_side) in [(0.6, 2), (0.36, 3)] {
            let max = (total as f64 * fraction) as usize;
            let config = untiled.clone().with_tiling(Some(tiling(max)));
            let layout = tile::plan(&refs, config.tiling.as_ref(), 2).unwrap().expect("the batch needs tiles");
            assert_eq!(layout.per_side, per_side);
            let (v, g) = step_gradients(&model, &refs, &scaling, &config, huber, &ad).unwrap();
            let g = gradients(&model, &g);
            let (dv, dg) = (relative(v0, v), worst_relative(&g0, &g));
            println!(
                "huber {huber}, {per_side}x{per_side} tiles: loss {v0} vs {v} (rel {dv:.2e}), worst gradient rel {dg:.2e}"
            );
            assert!(dv < 1e-5, "loss {v0} untiled vs {v} tiled");
            assert!(dg < 1e-4, "gradients differ by {dg:.2e} (relative)");
        }
    }
}

#[test]
fn tiled_validation_equals_untiled_validation() {
    let data = snapshots(3);
    let scaling = Scaling::fit(data.iter());
    let base = egnn::train::device();
    let config = TrainingConfig::new(EgnnConfig::new().with_width(8).with_layers(2));
    let model = seeded_init(&base, 5, || config.model.init(&base));
    let chunks: [Vec<&Snapshot>; 2] = [vec![&data[0], &data[1]], vec![&data[2]]];
    let whole: Vec<GraphBatch> = chunks.iter().map(|c| GraphBatch::new(c, &scaling, &base)).collect();
    let mut tiled = Vec::new();
    for c in &chunks {
        let layout = tile::plan(c, Some(&tiling(directed_edges(c) / 3)), 2).unwrap().unwrap();
        let tiles: Vec<GraphBatch> = layout.graph_batches(c, &scaling, &base).collect();
        let sum: f64 = tiles.iter().map(|b| egnn_loss(&model, b, &config, false).into_scalar::<f32>() as f64).sum();
        let one = egnn_loss(&model, &GraphBatch::new(c, &scaling, &base), &config, false).into_scalar::<f32>() as f64;
        assert!(relative(one, sum) < 1e-5, "batch loss {one} untiled vs {sum} summed over tiles");
        tiled.extend(tiles);
    }
    let (a, b) = (evaluate_loss(&model, &whole, &config), evaluate_loss(&model, &tiled, &config));
    println!("validation loss untiled {a}, tiled {b}");
    assert!(relative(a, b) < 1e-5, "validation loss {a} untiled vs {b} tiled");
    // The trainer evaluates a chunk over the limit whole with the burn-free pass.
    let mut inference = egnn::infer::Inference::new(&model, &scaling);
    for (c, batch) in chunks.iter().zip(&whole) {
        let burn = egnn_loss(&model, batch, &config, false).into_scalar::<f32>() as f64;
        let native = egnn::train::native_loss(&mut inference, c, &config);
        println!("chunk of {} snapshots: burn {burn}, native {native}", c.len());
        assert!(relative(burn, native) < 1e-5, "validation loss {burn} burn vs {native} native");
    }
}

#[test]
fn a_tiled_training_run_follows_the_untiled_run() {
    let data = snapshots(4);
    let split = Split { train: vec![0, 1], validation: vec![2], test: vec![3] };
    let base = TrainingConfig::from_scene(&scene()).with_epochs(2).with_batch_size(2).with_huber_epochs(1);
    let limit = directed_edges(&[&data[0], &data[1]]) * 6 / 10;
    let runs: Vec<_> = [None, Some(tiling(limit))]
        .into_iter()
        .map(|t| {
            let config = base.clone().with_tiling(t);
            train(&data, &split, &config, &TrainOptions::default(), &mut |_| {}).unwrap()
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
fn tiles_that_would_wrap_around_the_box_are_refused() {
    let data = snapshots(4);
    let refs = [&data[0]];
    // Ten layers: a halo of 20 on each side of any cell covers the whole box of side 40.
    let err = tile::plan(&refs, Some(&tiling(directed_edges(&refs) / 2)), 10).unwrap_err().to_string();
    println!("{err}");
    assert!(err.contains("learning.max_edges_per_batch"), "{err}");
    assert!(err.contains(&(directed_edges(&refs) / 2).to_string()), "{err}");
    assert!(err.contains("appear twice") && !err.contains('\n'), "{err}");

    let split = Split { train: vec![0, 1], validation: vec![2], test: vec![3] };
    let config = TrainingConfig::new(EgnnConfig::new().with_width(8).with_layers(10))
        .with_epochs(1)
        .with_batch_size(2)
        .with_tiling(Some(tiling(1000)));
    let err = train(&data, &split, &config, &TrainOptions::default(), &mut |_| {}).unwrap_err().to_string();
    println!("{err}");
    assert!(err.starts_with("config `learning.max_edges_per_batch` = 1000:"), "{err}");
}

#[test]
fn configurations_saved_without_tiling_still_load() {
    let config = TrainingConfig::from_scene(&scene());
    assert_eq!(config.tiling, Some(tiling(500_000)));
    let json = burn::config::config_to_json(&config);
    let mut value: serde_json::Value = serde_json::from_str(&json).unwrap();
    value.as_object_mut().unwrap().remove("tiling");
    let old: TrainingConfig = serde_json::from_value(value).unwrap();
    assert_eq!(old.tiling, None);
    let back: TrainingConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back.tiling, config.tiling);
}
