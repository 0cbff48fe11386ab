//! Where the time of one training step goes, at N particles (default 1000), width 64:
//! `cargo run --release -p egnn --example profile -- [N [K]]` (with K: only K training
//! steps, for `perf record`). Prints medians of repeated runs
//! (wall time) of the step's parts and of its elementary operations at the step's shapes.

use burn::module::Module as _;
use burn::nn::LinearConfig;
use burn::optim::GradientsParams;
use burn::prelude::*;
use burn::tensor::IndexingUpdateOp;
use burn::tensor::activation::relu;
use egnn::optim::clip_global_norm;
use egnn::train::{TrainingConfig, device, egnn_loss};
use egnn::{EgnnConfig, GraphBatch, Scaling};

/// Median wall time in ms of `reps` runs of `f` after one warm-up run.
fn median(mut f: impl FnMut(), reps: usize) -> f64 {
    f();
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let t0 = std::time::Instant::now();
            f();
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

/// User + system CPU time of this process in seconds (`/proc/self/stat`, Linux; 100 Hz
/// ticks), NaN elsewhere.
fn process_cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = after.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    // Fields after the command: state(skipped as non-numeric), ppid, ..., utime = 14th, stime = 15th.
    if f.len() > 12 { (f[10] + f[11]) / 100.0 } else { f64::NAN }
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
    if let Some(k) = std::env::args().nth(2).and_then(|a| a.parse::<usize>().ok()) {
        // `profile N K`: K training steps only (for `perf record` and
        // `benches/reference/alternate.py`), printing each step's wall time in ms and at
        // the end the mean wall and process CPU time (all threads) per step.
        let (w0, c0) = (std::time::Instant::now(), process_cpu_s());
        for _ in 0..k {
            let t0 = std::time::Instant::now();
            let loss = egnn_loss(&model, &batch, &config, false);
            let mut grads = GradientsParams::from_grads(loss.backward(), &model);
            clip_global_norm(&model, &mut grads, 1.0);
            model = optim.step(1e-3, model.clone(), grads);
            println!("step_ms {:.3}", t0.elapsed().as_secs_f64() * 1e3);
        }
        let per = |x: f64| x / k as f64 * 1e3;
        println!(
            "per step: wall {:.1} ms, process cpu {:.1} ms",
            per(w0.elapsed().as_secs_f64()),
            per(process_cpu_s() - c0)
        );
        return;
    }
    println!("N = {n}, E = {e} directed edges, width 64, {reps} repetitions (median ms)");
    let mut optim_ms = Vec::new();
    let step = median(
        || {
            let loss = egnn_loss(&model, &batch, &config, false);
            let mut grads = GradientsParams::from_grads(loss.backward(), &model);
            clip_global_norm(&model, &mut grads, 1.0);
            let t0 = std::time::Instant::now();
            model = optim.step(1e-3, model.clone(), grads);
            optim_ms.push(t0.elapsed().as_secs_f64() * 1e3);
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
    // The same step with burn's own AdamW (ModuleOptimizer), for comparison.
    let mut burn_optim = burn::optim::AdamWConfig::new().with_weight_decay(1e-4).with_epsilon(1e-8).init();
    let mut burn_optim_ms = Vec::new();
    let burn_step = median(
        || {
            let loss = egnn_loss(&model, &batch, &config, false);
            let mut grads = GradientsParams::from_grads(loss.backward(), &model);
            clip_global_norm(&model, &mut grads, 1.0);
            let t0 = std::time::Instant::now();
            model = burn_optim.step(1e-3, model.clone(), grads);
            burn_optim_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        },
        reps,
    );
    let mid = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "optimizer call alone: egnn::adamw::AdamW {:.2}, burn's AdamW {:.2}; train step with burn's AdamW {burn_step:.2}",
        mid(optim_ms),
        mid(burn_optim_ms)
    );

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
