//! Fine-tunes one ablation condition from the seed's converged EGNN on a run directory's
//! tables and prints its test metrics:
//! `cargo run --release -p pinn --example condition -- DIR SCENE CONDITION LAMBDA [FINETUNE_EPOCHS] [SEED]`
//! (CONDITION: full, paper, prior, match, egnn, refine, l1, l0, modularity). The base EGNN
//! and the run go under `$WORK` (default a temporary folder), so a second call with the
//! same `$WORK` and seed reuses the base.

use std::path::PathBuf;

use shared::scene::{Condition, RunSpec};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() >= 5, "usage: condition DIR SCENE CONDITION LAMBDA [EPOCHS] [SEED]");
    let dir = PathBuf::from(&args[1]);
    let mut scene = shared::Scene::load(&args[2])?;
    let condition = Condition::ALL
        .into_iter()
        .find(|c| c.name() == args[3])
        .ok_or_else(|| anyhow::anyhow!("unknown condition `{}`", args[3]))?;
    let lambda: f64 = args[4].parse()?;
    if let Some(e) = args.get(5) {
        scene.learning.finetune_epochs = e.parse()?;
    }
    let seed = args.get(6).map(|s| s.parse()).transpose()?.unwrap_or(scene.seed);
    let data = egnn::Dataset::load(&dir)?;
    let run = RunSpec { row: 0, condition, lambda, seed };
    let work = std::env::var_os("WORK").map(PathBuf::from);
    let out = match &work {
        Some(w) => w.join(run.dir()),
        None => tempfile_dir()?.join(run.dir()),
    };
    let started = std::time::Instant::now();
    let trained = pinn::ablation::train_one(&scene, &data, &run, &out)?;
    let wall = started.elapsed().as_secs_f64();
    let mut o = pinn::predict::Outputs::default();
    pinn::predict::predict_all(&trained, &data.snapshots, "fit", condition.name(), lambda, &mut o)?;
    let t = &trained.state.timings;
    let epochs = trained.state.epochs_done as f64;
    println!(
        "{} λ={lambda} seed={seed}: {} epochs (best {}), wall {wall:.1} s; per epoch: egnn {:.3} s, refinement {:.3} s, \
         persistence {:.3} s ({} diagrams), backward {:.3} s, optimizer {:.3} s, validation {:.3} s",
        condition.name(),
        trained.state.epochs_done,
        trained.state.best_epoch,
        t.egnn / epochs,
        t.refinement / epochs,
        t.persistence / epochs,
        t.diagrams,
        t.backward / epochs,
        t.optimizer / epochs,
        t.validation / epochs,
    );
    print!("{}", pinn::predict::markdown_table(&o.metrics));
    if work.is_none() {
        std::fs::remove_dir_all(out.ancestors().nth(3).expect("a run folder")).ok();
    }
    Ok(())
}

fn tempfile_dir() -> anyhow::Result<PathBuf> {
    let d = std::env::temp_dir().join(format!("pinn-fit-{}", std::process::id()));
    std::fs::create_dir_all(&d)?;
    Ok(d)
}
