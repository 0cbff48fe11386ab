//! The burn-free forward pass ([`egnn::infer::Inference`]) against burn's
//! [`egnn::Egnn::forward`], and its independence of the thread count.

use egnn::data::{GraphBatch, Scaling, Snapshot};
use egnn::infer::Inference;
use egnn::train::{device, seeded_init};
use egnn::{Egnn, EgnnConfig};

fn rows(t: burn::Tensor<2>) -> Vec<[f64; 2]> {
    let v = t.into_data().convert::<f32>().try_to_vec::<f32>().unwrap();
    v.chunks_exact(2).map(|c| [c[0] as f64, c[1] as f64]).collect()
}

fn model(width: usize, layers: usize, seed: u64) -> Egnn {
    let d = device();
    seeded_init(&d, seed, || EgnnConfig::new().with_width(width).with_layers(layers).init(&d))
}

fn snapshot(count: usize, side: f64, seed: u64) -> Snapshot {
    let scene = shared::Scene::default();
    egnn::synthetic::snapshot(&scene, 7, count, side, 0.6, seed)
}

/// max |a − b| over max |b|: the error relative to the output's scale.
fn relative(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().flat_map(|x| x.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = a.iter().zip(b).flat_map(|(x, y)| [(x[0] - y[0]).abs(), (x[1] - y[1]).abs()]).fold(0.0, f64::max);
    assert!(scale > 0.0, "outputs are all zero");
    diff / scale
}

#[test]
fn the_burn_free_pass_equals_burns_forward() {
    for (width, layers, count, side, seed) in [(16, 3, 150, 12.0, 1), (64, 3, 400, 20.0, 2), (8, 1, 60, 8.0, 3)] {
        let snap = snapshot(count, side, seed);
        let scaling = Scaling::fit([&snap]);
        let net = model(width, layers, seed);
        let batch = GraphBatch::new(&[&snap], &scaling, &device());
        let o = net.forward(&batch);
        let mut inference = Inference::new(&net, &scaling);
        let p = inference.predict(&snap);
        assert!(snap.pairs.len() > count, "{} pairs: too sparse to test", snap.pairs.len());
        for (name, ours, theirs) in [
            ("pair_force", &p.pair_force, rows(o.pair_force)),
            ("interaction", &p.interaction, rows(o.interaction)),
            ("force", &p.force, rows(o.force)),
            ("propulsion", &inference.propulsion_force, rows(o.propulsion)),
        ] {
            let e = relative(ours, &theirs);
            assert!(e < 1e-4, "width {width}, layers {layers}: {name} differs by {e:.2e} of its scale");
        }
        // Newton's third law holds to the bit, as in burn: the interactions sum to zero up
        // to f32 rounding of the sums.
        let total = p.interaction.iter().fold([0.0, 0.0], |s, f| [s[0] + f[0], s[1] + f[1]]);
        assert!(total[0].abs() + total[1].abs() < 1e-3, "Σ interactions = {total:?}");
    }
}

#[test]
fn the_burn_free_pass_is_the_same_for_any_thread_count_and_reuses_its_buffers() {
    let snap = snapshot(500, 22.0, 4);
    let scaling = Scaling::fit([&snap]);
    let net = model(32, 3, 4);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut inference = Inference::new(&net, &scaling);
            let small = snapshot(50, 8.0, 5);
            inference.run(&small);
            inference.predict(&snap)
        })
    };
    let one = run(1);
    let three = run(3);
    assert_eq!(one, three);
    // A second snapshot through the same buffers gives what a fresh pass gives.
    let mut inference = Inference::new(&net, &scaling);
    inference.run(&snap);
    assert_eq!(inference.predict(&snapshot(50, 8.0, 5)), Inference::new(&net, &scaling).predict(&snapshot(50, 8.0, 5)));
}
