//! Transfer: a model trained on one run applied to another run's snapshots, whatever
//! their particle count (train small, run large, as with learned interatomic potentials).
//!
//! The EGNN is local: its inputs are the invariants of each neighbour pair within the
//! cutoff and its messages are normalised by the training mean degree k̄, so a model
//! trained at one number density serves any box at that density. A checkpoint
//! (`<run>/pinn/<label>`) records the scene it was trained on (`scene.toml` beside it, or
//! its run directory's); [`check`] refuses, with one line, a run that cannot provide the
//! model's inputs: another `force.cutoff`, a refinement that reads the fluid stress on a
//! scene without a fluid, or one that reads absolute positions in another box. A mean
//! degree far from k̄ (another density) is reported, not refused.
//!
//! [`Predictor`] runs the EGNN alone through [`egnn::infer::Inference`] (no burn tensors;
//! memory O(N·W + E)); models with a refinement, edge gates or communities go through
//! burn's forward pass ([`crate::predict::predict`]).

use std::path::{Path, PathBuf};

use egnn::Snapshot;
use egnn::infer::Inference;
use egnn::predict::SnapshotPrediction;
use shared::Scene;

use crate::error::{Error, Result};
use crate::train::Trained;

/// The file a checkpoint directory keeps its training scene in.
pub const SCENE_FILE: &str = "scene.toml";

/// A loaded checkpoint and where it came from.
#[derive(Debug, Clone)]
pub struct Model {
    /// The checkpoint directory.
    pub dir: PathBuf,
    /// The scene it was trained on.
    pub scene: Scene,
    /// The trained model.
    pub trained: Trained,
}

impl Model {
    /// Loads the checkpoint in `dir` and its training scene.
    pub fn load(dir: &Path) -> Result<Self> {
        let trained = crate::train::load(dir)?;
        let own = dir.join(SCENE_FILE);
        let run = dir.parent().and_then(Path::parent).map(|r| r.join(SCENE_FILE));
        let path = match (own.exists(), run) {
            (true, _) => own,
            (false, Some(r)) if r.exists() => r,
            _ => {
                return Err(Error::Transfer(format!(
                    "{}: no {SCENE_FILE} beside the checkpoint or in its run directory, so the model's cutoff \
                     and inputs are unknown",
                    dir.display()
                )));
            }
        };
        Ok(Self { dir: dir.to_path_buf(), scene: Scene::load(&path)?, trained })
    }

    /// The run label of its predictions: `<checkpoint folder>@<training scene>`.
    pub fn label(&self) -> String {
        let folder = self.dir.file_name().map_or("model".into(), |f| f.to_string_lossy().into_owned());
        format!("{folder}@{}", self.scene.name)
    }

    /// Whether the EGNN alone predicts (no refinement, gates or communities).
    pub fn egnn_only(&self) -> bool {
        self.trained.model.egnn_only()
    }
}

/// Refuses a target scene that cannot provide the model's inputs (module docs).
pub fn check(model: &Model, target: &Scene) -> Result<()> {
    let dir = model.dir.display();
    let (trained_on, run) = (&model.scene, &target.name);
    let (a, b) = (trained_on.force.cutoff, target.force.cutoff);
    if (a - b).abs() > 1e-12 * a.abs().max(b.abs()) {
        return Err(Error::Transfer(format!(
            "{dir} was trained with force.cutoff = {a} (scene `{}`) but scene `{run}` has force.cutoff = {b}; \
             the model's neighbourhoods would differ: train at the cutoff of the run",
            trained_on.name
        )));
    }
    if let Some(f) = &model.trained.fourier {
        if f.stress && target.fluid.is_none() {
            return Err(Error::Transfer(format!(
                "{dir}: its refinement reads the fluid stress (trained on scene `{}`, which has a [fluid]) but scene \
                 `{run}` has no fluid; use the EGNN alone (the run's pinn/egnn checkpoint)",
                trained_on.name
            )));
        }
        let (l0, l1) = (f.side, target.domain.side);
        if f.inputs == shared::scene::RefineInputs::Paper && (l0 - l1).abs() > 1e-12 * l0.max(l1) {
            return Err(Error::Transfer(format!(
                "{dir}: its refinement reads absolute positions in a box of side {l0}; scene `{run}` has side {l1} \
                 (learning.refine_inputs = \"local\" models transfer)"
            )));
        }
    }
    Ok(())
}

/// Predicts snapshots with a trained model, through the burn-free pass when the EGNN
/// alone predicts.
#[derive(Debug)]
pub struct Predictor {
    trained: Trained,
    native: Option<Inference>,
}

impl Predictor {
    /// Chooses the pass for `trained`.
    pub fn new(trained: Trained) -> Self {
        let m = &trained.model;
        let native = m.egnn_only().then(|| Inference::new(&m.egnn, &trained.scaling));
        Self { trained, native }
    }

    /// The model.
    pub fn trained(&self) -> &Trained {
        &self.trained
    }

    /// The burn-free pass, when the model uses it.
    pub fn native(&mut self) -> Option<&mut Inference> {
        self.native.as_mut()
    }

    /// Predictions of one snapshot.
    pub fn predict(&mut self, snapshot: &Snapshot) -> SnapshotPrediction {
        match &mut self.native {
            Some(inference) => inference.predict(snapshot),
            None => crate::predict::predict(&self.trained, &[snapshot]).pop().expect("one prediction per snapshot"),
        }
    }
}

/// Mean degree of `snapshots` (2P/N).
pub fn mean_degree(snapshots: &[Snapshot]) -> f64 {
    let (p, n) = snapshots.iter().fold((0usize, 0usize), |(p, n), s| (p + s.pairs.len(), n + s.num_particles()));
    if n == 0 { 0.0 } else { 2.0 * p as f64 / n as f64 }
}

/// `pinn predict --model DIR`: predicts every snapshot of the run in `out` with the
/// checkpoint in `model_dir`, writes `pair_predictions`, `particle_predictions` and one
/// `metrics` row (split `all`) under the run label [`Model::label`], and returns a summary.
pub fn predict_run(scene: &Scene, out: &Path, model_dir: &Path) -> Result<String> {
    let model = Model::load(model_dir)?;
    check(&model, scene)?;
    let data = egnn::Dataset::load(out)?;
    let label = model.label();
    let k_bar = model.trained.scaling.mean_degree;
    let degree = mean_degree(&data.snapshots);
    let mut predictor = Predictor::new(model.trained.clone());
    let bar = shared::cli::progress("predict", data.snapshots.len() as u64);
    let started = std::time::Instant::now();
    let mut predictions = Vec::with_capacity(data.snapshots.len());
    for s in &data.snapshots {
        predictions.push(predictor.predict(s));
        bar.inc(1);
    }
    let seconds = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let refs: Vec<&Snapshot> = data.snapshots.iter().collect();
    let mut outputs = crate::predict::Outputs::default();
    egnn::predict::append_tables(&label, &refs, &predictions, &mut outputs.pairs, &mut outputs.particles);
    let metrics = crate::predict::evaluate(&refs, &predictions, model.trained.config.topo_epsilon)?;
    let condition = format!("transfer from {}", model.dir.display());
    let row = egnn::predict::RowLabel {
        run: &label,
        condition: &condition,
        seed: model.trained.config.seed,
        lambda: model.trained.config.lambda_topo,
        split: "all",
    };
    crate::predict::append_row(&mut outputs.metrics, row, &metrics);
    let mut inputs: Vec<PathBuf> =
        crate::stage::INPUTS.iter().map(|t| shared::stage::table_path(out, t)).collect::<Vec<_>>();
    inputs.extend(["best.bpk", "scaling.json", "config.json"].iter().map(|f| model.dir.join(f)));
    let input_refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let prov = shared::stage::provenance(crate::stage::NAME, env!("CARGO_PKG_VERSION"), scene, &input_refs)?;
    let [pairs, particles, metrics_name] = [0, 1, 2].map(|k| shared::stage::table_path(out, crate::stage::OUTPUTS[k]));
    shared::io::commit_all(vec![
        shared::io::stage_table(&pairs, &outputs.pairs, &prov)?,
        shared::io::stage_table(&particles, &outputs.particles, &prov)?,
        shared::io::stage_table(&metrics_name, &outputs.metrics, &prov)?,
    ])?;
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    let particles_per: usize = data.snapshots.iter().map(Snapshot::num_particles).max().unwrap_or(0);
    Ok(format!(
        "pinn: `{label}` on {} snapshots of {particles_per} particles: pair R² {}, R² {}; mean degree {degree:.2} \
         (the model's k̄ {k_bar:.2}); {:.2} s per snapshot ({} pass)",
        data.snapshots.len(),
        f(metrics.pair_r2),
        f(metrics.force.and_then(|m| m.r2)),
        seconds / data.snapshots.len().max(1) as f64,
        if model.egnn_only() { "burn-free" } else { "burn" }
    ))
}

/// What `learning.transfer_from` names.
#[derive(Debug, Clone)]
pub enum Source {
    /// A checkpoint directory.
    Checkpoint(PathBuf),
    /// A scene whose EGNN (`<run>/pinn/egnn`) serves, trained in `run` =
    /// `<out>/../<scene name>`.
    Scene {
        /// The scene to train on.
        scene: Box<Scene>,
        /// Its run directory.
        run: PathBuf,
    },
}

impl Source {
    /// Resolves `value` for the run directory `out`: an existing directory is a
    /// checkpoint, an existing file a scene, and the embedded scene's name (`paper`) that
    /// scene.
    pub fn resolve(value: &str, out: &Path) -> Result<Self> {
        let path = Path::new(value);
        let scene = if path.is_dir() {
            return Ok(Source::Checkpoint(path.to_path_buf()));
        } else if path.is_file() {
            Scene::load(path)?
        } else {
            let default = Scene::load_or_default(None)?;
            if value != default.name {
                return Err(Error::Transfer(format!(
                    "learning.transfer_from = \"{value}\" is neither a checkpoint directory, a scene file, nor the \
                     embedded scene `{}`",
                    default.name
                )));
            }
            default
        };
        let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let run = parent.join(&scene.name);
        if run == out {
            return Err(Error::Transfer(format!(
                "learning.transfer_from = \"{value}\" names this run's own scene `{}`",
                scene.name
            )));
        }
        Ok(Source::Scene { scene: Box::new(scene), run })
    }

    /// The checkpoint directory.
    pub fn checkpoint(&self) -> PathBuf {
        match self {
            Source::Checkpoint(dir) => dir.clone(),
            Source::Scene { run, .. } => crate::stage::checkpoint_dir(run, crate::stage::BASELINE),
        }
    }
}
