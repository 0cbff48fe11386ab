//! Trains on a run directory (or synthetic tiny data with `--synthetic`) and prints the
//! validation curve and test metrics: `cargo run -p egnn --example fit -- DIR SCENE [EPOCHS] [BATCH]`.

use egnn::data::{Dataset, Split};
use egnn::predict::predict_all;
use egnn::train::{TrainOptions, TrainingConfig, train};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let scene = shared::Scene::load(&args[2])?;
    let data = if args[1] == "--synthetic" {
        let (n, side) = (scene.particles.count, scene.domain.side);
        let snaps =
            (0..11).map(|k| egnn::synthetic::snapshot(&scene, 200 + 20 * k, n, side, 0.5, scene.seed)).collect();
        Dataset { snapshots: snaps, unmatched_pairs: (0, 0.0) }
    } else {
        Dataset::load(std::path::Path::new(&args[1]))?
    };
    let split = Split::from_scene(&scene, data.snapshots.len())?;
    let mut config = TrainingConfig::from_scene(&scene);
    if let Some(e) = args.get(3) {
        config.epochs = e.parse()?;
    }
    if let Some(b) = args.get(4) {
        config.batch_size = b.parse()?;
    }
    let t0 = std::time::Instant::now();
    let every = (config.epochs / 20).max(1);
    let trained = train(&data.snapshots, &split, &config, &TrainOptions::default(), &mut |r| {
        if r.epoch % every == 0 {
            eprintln!(
                "epoch {:4} train {:.4e} val {:.4e} lr {:.2e} |g| {:.2e}",
                r.epoch, r.train_loss, r.validation_loss, r.learning_rate, r.grad_norm
            );
        }
    })?;
    let out = predict_all(&trained, &data.snapshots, "egnn");
    println!(
        "{:.1} s; best epoch {} val {:.4e}",
        t0.elapsed().as_secs_f64(),
        trained.state.best_epoch,
        trained.state.best_validation_loss
    );
    println!("test: {:?}\npair R² {:?}", out.test, out.test_pair_r2);
    Ok(())
}
