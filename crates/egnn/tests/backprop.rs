//! The burn-free backward pass (`egnn::backprop`) against burn's autodiff on whole
//! snapshots: the same loss and, for every parameter, the same gradient up to f32
//! summation order, for the squared error and the Huber form, with and without pair
//! labels and across layer counts; and the same bits on 1 and 3 threads.

use burn::module::{Module, ModuleVisitor, Param, ParamId};
use burn::optim::GradientsParams;
use burn::prelude::*;
use egnn::backprop::Backprop;
use egnn::train::{egnn_loss, loss_spec, seeded_init};
use egnn::{Egnn, EgnnConfig, GraphBatch, Scaling, Snapshot, TrainingConfig};

const SIDE: f64 = 24.0;

fn snapshots(count: usize) -> Vec<Snapshot> {
    let mut scene = shared::Scene::default();
    (scene.domain.side, scene.force.cutoff) = (SIDE, 2.5);
    (0..count as u64).map(|k| egnn::synthetic::snapshot(&scene, k, 300, SIDE, 0.6, 29)).collect()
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

/// Largest |a − b| of a parameter relative to its largest |a|, worst parameter.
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

/// The native loss and gradients of the batch `refs`.
fn native(
    model: &Egnn,
    refs: &[&Snapshot],
    scaling: &Scaling,
    config: &TrainingConfig,
    huber: bool,
) -> (f64, GradientsParams) {
    let spec = loss_spec(refs, config, huber);
    let mut backprop = Backprop::new(model, scaling);
    let value = refs.iter().map(|s| backprop.accumulate(s, None, &spec)).sum();
    (value, backprop.gradients(model))
}

#[test]
fn native_gradients_equal_burns() {
    let ad = egnn::train::device().autodiff();
    for layers in [1, 3] {
        for pairs in [true, false] {
            let mut data = snapshots(2);
            if !pairs {
                data[1].pair_force = None;
            }
            let refs: Vec<&Snapshot> = data.iter().collect();
            let scaling = Scaling::fit(data.iter());
            let config =
                TrainingConfig::new(EgnnConfig::new().with_width(16).with_layers(layers)).with_huber_delta(0.3);
            let model = seeded_init(&ad, 5, || config.model.init(&ad));
            let batch = GraphBatch::new(&refs, &scaling, &ad);
            for huber in [false, true] {
                let loss = egnn_loss(&model, &batch, &config, huber);
                let v0 = loss.clone().into_scalar::<f32>() as f64;
                let g0 = gradients(&model, &GradientsParams::from_grads(loss.backward(), &model));
                let (v, g) = native(&model, &refs, &scaling, &config, huber);
                let g = gradients(&model, &g);
                let (dv, dg) = ((v - v0).abs() / v0, worst_relative(&g0, &g));
                println!(
                    "{layers} layers, pair labels {pairs}, huber {huber}: loss {v0} vs {v} (rel {dv:.1e}), worst gradient rel {dg:.1e}"
                );
                assert!(dv < 1e-5, "loss: burn {v0}, native {v}");
                assert!(dg < 1e-4, "gradients differ by {dg:.2e} (relative)");
                assert!(g.iter().all(|(_, v)| v.iter().all(|x| x.is_finite())));
            }
        }
    }
}

#[test]
fn native_gradients_are_the_same_on_any_thread_count() {
    let data = snapshots(1);
    let refs: Vec<&Snapshot> = data.iter().collect();
    let scaling = Scaling::fit(data.iter());
    let config = TrainingConfig::new(EgnnConfig::new().with_width(16).with_layers(2));
    let ad = egnn::train::device().autodiff();
    let model = seeded_init(&ad, 8, || config.model.init(&ad));
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let (v, g) = native(&model, &refs, &scaling, &config, false);
            (v, gradients(&model, &g))
        })
    };
    let (v1, g1) = run(1);
    let (v3, g3) = run(3);
    assert_eq!(v1.to_bits(), v3.to_bits());
    for ((_, a), (_, b)) in g1.iter().zip(&g3) {
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()), "gradients differ between 1 and 3 threads");
    }
}
