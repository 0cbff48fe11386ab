//! Drift of a perturbed force law against the ground truth, from the same start and noise:
//! the reference a learned model's rollout is judged against (a model whose forces are off
//! by a few per cent should drift no faster than the ground truth scaled by that much).
//!
//! `cargo run -p particles --example rollout_drift -- [SCENE] [FACTOR...]` (default: the
//! paper scene, factors 1.01 and 1.05). Prints, for each factor, the comparison every
//! tenth kept frame and how long the rollout stayed stable.

use particles::GroundTruth;
use particles::model::Scaled;
use particles::observables::{CompareOptions, compare};
use particles::rollout::{RolloutOptions, rollout};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let scene = match args.next() {
        Some(p) => shared::Scene::load(p)?,
        None => shared::Scene::embedded_default(),
    };
    let mut factors: Vec<f64> = args.map(|a| a.parse()).collect::<Result<_, _>>()?;
    if factors.is_empty() {
        factors = vec![1.01, 1.05];
    }
    let options = RolloutOptions { every: 50, ..Default::default() };
    let truth = rollout(&scene, None, &options)?;
    println!("scene {}: {} steps, ground truth {:.1} s", scene.name, truth.steps_run, truth.wall_seconds);
    let cmp = CompareOptions::for_side(scene.domain.side);
    for f in factors {
        let mut model = Scaled { inner: GroundTruth::new(&scene), factor: f };
        let r = rollout(&scene, Some(&mut model), &options)?;
        let c = compare(&truth, &r, &cmp)?;
        println!(
            "\nforces x {f}: stable for {} steps{}",
            c.stable_steps,
            match &c.instability {
                Some(i) => format!(" (stopped: {} at step {})", i.kind.name(), i.step),
                None => String::new(),
            }
        );
        println!("  time   MSD ref   MSD model  rel.err   C ref    C model  g rms    pos rms");
        let last = c.rows.len().saturating_sub(1);
        for row in c.rows.iter().enumerate().filter(|(k, _)| k % 10 == 0 || *k == last).map(|(_, r)| r) {
            println!(
                "  {:5.2}  {:8.4}  {:9.4}  {:+8.4}  {:7.4}  {:7.4}  {:7.4}  {:7.4}",
                row.time,
                row.msd_reference,
                row.msd_model,
                row.msd_relative_error,
                row.orientation_reference,
                row.orientation_model,
                row.g_rms_difference,
                row.position_rms
            );
        }
        println!("  g(r) over the whole run: rms difference {:.4}", c.g_reference.rms_difference(&c.g_model));
    }
    Ok(())
}
