//! One EGNN training step (forward, backward, global clipping, AdamW) at N = 100, 1 000
//! and 10 000 particles, mean degree ≈ 28 (number density 28/(π r_c²), r_c = 3), width 64,
//! 3 layers, one snapshot per step. Also the forward pass alone, to split the time, and the
//! same step with the burn-free backward pass (`native_step`, what tiles over
//! `learning.max_edges_per_batch` use).

use std::hint::black_box;

use burn::module::Module as _;
use burn::optim::GradientsParams;
use criterion::{Criterion, criterion_group, criterion_main};
use egnn::backprop::Backprop;
use egnn::optim::clip_global_norm;
use egnn::train::{TrainingConfig, device, egnn_loss, loss_spec};
use egnn::{EgnnConfig, GraphBatch, Scaling};

fn bench(c: &mut Criterion) {
    let scene = shared::Scene::default();
    let density = 28.0 / (std::f64::consts::PI * 9.0);
    let mut group = c.benchmark_group("egnn_step");
    group.sample_size(10);
    for n in [100usize, 1_000, 10_000] {
        let side = (n as f64 / density).sqrt();
        let snap = egnn::synthetic::snapshot(&scene, 0, n, side, 0.45, 7);
        let scaling = Scaling::fit([&snap]);
        let ad = device().autodiff();
        ad.seed(1);
        let config = TrainingConfig::new(EgnnConfig::new().with_width(64).with_layers(3));
        let batch = GraphBatch::new(&[&snap], &scaling, &ad);
        let mut model = config.model.init(&ad);
        let mut optim = config.optimizer();
        eprintln!("N = {n}: {} directed edges, mean degree {:.1}", 2 * snap.pairs.len(), scaling.mean_degree);
        group.bench_function(format!("train_step/{n}"), |b| {
            b.iter(|| {
                let loss = egnn_loss(&model, &batch, &config, false);
                let mut grads = GradientsParams::from_grads(loss.backward(), &model);
                black_box(clip_global_norm(&model, &mut grads, 1.0));
                model = optim.step(1e-3, model.clone(), grads);
            })
        });
        let spec = loss_spec(&[&snap], &config, false);
        group.bench_function(format!("native_step/{n}"), |b| {
            b.iter(|| {
                let mut backprop = Backprop::new(&model, &scaling);
                black_box(backprop.accumulate(&snap, None, &spec));
                let mut grads = backprop.gradients(&model);
                black_box(clip_global_norm(&model, &mut grads, 1.0));
                model = optim.step(1e-3, model.clone(), grads);
            })
        });
        let valid = model.valid();
        let vbatch = GraphBatch::new(&[&snap], &scaling, &device());
        group.bench_function(format!("forward/{n}"), |b| {
            b.iter(|| black_box(egnn_loss(&valid, &vbatch, &config, false).into_scalar::<f32>()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
