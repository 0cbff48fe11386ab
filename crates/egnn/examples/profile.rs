//! Where the time of one training step goes, at N particles (default 1000), width 64:
//! `cargo run --release -p egnn --example profile -- [N]`. Prints medians of repeated runs
//! of the step's parts and of its elementary operations at the step's shapes.

use std::time::Instant;

use burn::module::Module as _;
use burn::nn::LinearConfig;
use burn::optim::GradientsParams;
use burn::prelude::*;
use burn::tensor::IndexingUpdateOp;
use burn::tensor::activation::relu;
use egnn::optim::clip_global_norm;
use egnn::train::{TrainingConfig, device, egnn_loss};
use egnn::{EgnnConfig, GraphBatch, Scaling};

fn median(mut f: impl FnMut(), reps: usize) -> f64 {
    f();
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn main() {
    let n: usize = std::env::args().nth(1).map_or(1000, |a| a.parse().unwrap());
    let scene = shared::Scene::default();
    let density = 28.0 / (std::f64::consts::PI * 9.0);
    let snap = egnn::synthetic::snapshot(&scene, 0, n, (n as f64 / density).sqrt(), 0.45, 7);
    let scaling = Scaling::fit([&snap]);
    let ad = device().autodiff();
    ad.seed(1);
    let config = TrainingConfig::new(EgnnConfig::new().with_width(64).with_layers(3));
    let batch = GraphBatch::new(&[&snap], &scaling, &ad);
    let e = 2 * snap.pairs.len();
    let reps = (20_000 / n).clamp(5, 50);
    let mut model = config.model.init(&ad);
    let mut optim = config.optimizer();
    println!("N = {n}, E = {e} directed edges, width 64, {reps} repetitions (median ms)");
    let step = median(
        || {
            let loss = egnn_loss(&model, &batch, &config, false);
            let mut grads = GradientsParams::from_grads(loss.backward(), &model);
            clip_global_norm(&model, &mut grads, 1.0);
            model = optim.step(1e-3, model.clone(), grads);
        },
        reps,
    );
    let fwd = median(
        || {
            let _ = egnn_loss(&model, &batch, &config, false).into_scalar::<f32>();
        },
        reps,
    );
    let fwd_bwd = median(|| drop(egnn_loss(&model, &batch, &config, false).backward()), reps);
    let loss = egnn_loss(&model, &batch, &config, false);
    let grads0 = GradientsParams::from_grads(loss.backward(), &model);
    let clip = median(
        || {
            let mut g = GradientsParams::from_grads(egnn_loss(&model, &batch, &config, false).backward(), &model);
            clip_global_norm(&model, &mut g, 1.0);
        },
        reps,
    ) - fwd_bwd;
    drop(grads0);
    let valid = model.valid();
    let vbatch = GraphBatch::new(&[&snap], &scaling, &device());
    let fwd_plain = median(
        || {
            let _ = egnn_loss(&valid, &vbatch, &config, false).into_scalar::<f32>();
        },
        reps,
    );
    println!(
        "train step {step:.2}  forward (autodiff) {fwd:.2}  forward+backward {fwd_bwd:.2}  clip {clip:.2}  forward (no autodiff) {fwd_plain:.2}"
    );
    println!("optimizer step ≈ {:.2}", step - fwd_bwd - clip.max(0.0));

    let d = device();
    let x = Tensor::<2>::random([e, 64], burn::tensor::Distribution::Normal(0.0, 1.0), &d);
    let h = Tensor::<2>::random([n, 64], burn::tensor::Distribution::Normal(0.0, 1.0), &d);
    let lin = LinearConfig::new(64, 64).init(&d);
    let recv = vbatch.receivers.clone();
    type Op<'a> = (&'static str, Box<dyn Fn() + 'a>);
    let ops: Vec<Op> = vec![
        ("linear [E,64]x[64,64]", Box::new(|| drop(lin.forward(x.clone()).into_data()))),
        ("relu [E,64]", Box::new(|| drop(relu(x.clone()).into_data()))),
        ("add [E,64]", Box::new(|| drop((x.clone() + x.clone()).into_data()))),
        ("select gather [N,64]->[E,64]", Box::new(|| drop(h.clone().select(0, recv.clone()).into_data()))),
        (
            "select_assign add [E,64]->[N,64]",
            Box::new(|| {
                drop(
                    Tensor::<2>::zeros([n, 64], &d)
                        .select_assign(0, recv.clone(), x.clone(), IndexingUpdateOp::Add)
                        .into_data(),
                )
            }),
        ),
        (
            "matmul [E,64]^T x [E,64] (weight grad)",
            Box::new(|| drop(x.clone().transpose().matmul(x.clone()).into_data())),
        ),
    ];
    for (name, f) in ops {
        println!("{name:<42} {:.3}", median(&f, reps));
    }
}
