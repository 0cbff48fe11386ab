//! One training run in progress, driven epoch by epoch: setup (scalings, the seeded or
//! warm-started model, the optimizer and schedule), the optimizer steps with divergence
//! checks, validation, model selection and early stopping. A batch over
//! `learning.max_edges_per_batch` directed edges takes its step in spatial tiles
//! ([`data_gradients`]), and validates in tiles.

use std::cell::Cell;
use std::time::Instant;

use burn::lr_scheduler::LrScheduler;
use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use egnn::optim::{CosineWarmRestarts, clip_global_norm};
use egnn::tile::{batch_sizes, plan};
use egnn::train::shuffled;
use egnn::{Scaling, Snapshot, Split};
use shared::scene::LossForm;
use topology::Diagram;

use super::checkpoint::{self, save_best, write_json};
use super::config::{PinnConfig, Structure};
use super::objective::{batch_loss, data_gradients, evaluate, scalar};
use super::{Domain, EpochReport, StepTrace, Timings, TrainOptions, Trained, TrainingState, device};
use crate::batch::{PhysicsScaling, PinnBatch};
use crate::error::{Error, Result};
use crate::fourier::FourierMap;
use crate::model::Joint;
use crate::topo::TopoPrior;

/// One training run in progress: scaling, model, optimizer, schedule and history. The
/// offline [`train`] and the online [`crate::online::train_online`] drive it epoch by
/// epoch.
pub(crate) struct Trainer<'o> {
    config: PinnConfig,
    options: &'o TrainOptions,
    base: Device,
    ad: Device,
    pub(crate) scaling: Scaling,
    scales: PhysicsScaling,
    fourier: Option<FourierMap>,
    /// Always `Some` between steps (taken for the optimizer's by-value update).
    model: Option<Joint>,
    optim: ModuleOptimizer,
    scheduler: CosineWarmRestarts,
    pub(crate) state: TrainingState,
    best: Joint,
    best_saved: bool,
    trace: Vec<StepTrace>,
    /// True diagrams of the training snapshots (`match` form), by snapshot index.
    truths: std::collections::HashMap<usize, Diagram>,
    /// An error of [`Self::batches`], returned by the next epoch.
    pending: Cell<Option<Error>>,
}

impl<'o> Trainer<'o> {
    /// Fits the scalings on `train_refs`, initialises the model from the seed and writes
    /// the checkpoint's fixed files. `steps_per_epoch` sets the schedule's cycle length.
    pub(crate) fn start(
        train_refs: &[&Snapshot],
        split: &Split,
        domain: Domain,
        config: &PinnConfig,
        options: &'o TrainOptions,
        steps_per_epoch: usize,
    ) -> Result<Self> {
        config.validate()?;
        if let Some(t) = &config.tiling
            && t.side != domain.side
        {
            return Err(Error::config(
                "box.side",
                domain.side,
                format!("the tiling's box side is {}: it must be the scene's", t.side),
            ));
        }
        if train_refs.is_empty() {
            return Err(Error::MissingInput("the training split is empty".into()));
        }
        if train_refs.iter().any(|s| s.force.is_none() || s.pair_force.is_none()) {
            return Err(Error::MissingInput("training snapshots need pair and per-particle force labels".into()));
        }
        let base = device();
        let ad = base.clone().autodiff();
        let scaling = match &options.warm_start {
            Some(w) => w.scaling.clone(),
            None => Scaling::fit(train_refs.iter().copied()),
        };
        let scales = PhysicsScaling::fit(train_refs.iter().copied());
        let fourier = config.model.refinement.as_ref().map(|r| {
            FourierMap::fit_inputs(
                train_refs.iter().copied(),
                domain.side,
                domain.fluid,
                r.inputs,
                r.fourier_features,
                r.fourier_scale,
                config.seed,
            )
        });
        let features = fourier.as_ref().map_or(0, FourierMap::outputs);
        let mut model = egnn::train::seeded_init(&ad, config.seed, || config.model.init(features, &ad));
        if let Some(w) = &options.warm_start {
            if w.sizes != (config.model.width, config.model.layers) {
                return Err(Error::config(
                    "model.width, model.layers",
                    format!("{}, {}", config.model.width, config.model.layers),
                    format!("must match the warm-start EGNN's {}, {}", w.sizes.0, w.sizes.1),
                ));
            }
            model.egnn = w.egnn.clone().fork(&ad).train();
        }
        let topo_prior = if config.lambda_topo > 0.0 && config.topo_form != LossForm::Paper {
            Some(TopoPrior::fit(config.topo_form, train_refs, config.topo_epsilon)?)
        } else {
            None
        };
        let state = TrainingState {
            epochs_done: 0,
            steps: 0,
            best_validation_loss: f64::INFINITY,
            best_epoch: 0,
            stopped_early: false,
            timings: Timings::default(),
            label_dissipation: crate::loss::ground_truth_dissipation(train_refs, scaling.force_scale, &scales),
            start_validation_loss: None,
            best_is_start: false,
            topo_prior,
            history: Vec::new(),
        };
        if let Some(dir) = &options.checkpoint_dir {
            checkpoint::start(dir, config, &scaling, &scales, &fourier, split)?;
        }
        Ok(Self {
            config: config.clone(),
            options,
            optim: config.optimizer(),
            scheduler: config.scheduler(steps_per_epoch)?,
            best: model.valid(),
            model: Some(model),
            base,
            ad,
            scaling,
            scales,
            fourier,
            state,
            best_saved: false,
            trace: Vec::new(),
            truths: std::collections::HashMap::new(),
            pending: Cell::new(None),
        })
    }

    /// For a fine-tuning run: the warm start is the first candidate of the selection (its
    /// validation loss is recorded and its weights saved as `best.bpk`).
    pub(crate) fn select_start(&mut self, validation: &[(PinnBatch, Vec<usize>)]) -> Result<()> {
        if let Some(e) = self.pending.take() {
            return Err(e);
        }
        if !self.config.finetune {
            return Ok(());
        }
        let valid = self.model().valid();
        let loss = evaluate(&valid, validation, &self.config);
        if !loss.is_finite() {
            return Err(self.diverged("validation", loss));
        }
        self.state.start_validation_loss = Some(loss);
        self.keep_best(valid, loss, 0, true)
    }

    /// Makes `valid` the selected weights (validation loss `loss`, from `epoch`, or the
    /// warm start) and saves them as `best.bpk`.
    fn keep_best(&mut self, valid: Joint, loss: f64, epoch: usize, is_start: bool) -> Result<()> {
        self.state.best_validation_loss = loss;
        self.state.best_epoch = epoch;
        self.state.best_is_start = is_start;
        self.best = valid;
        if let Some(dir) = &self.options.checkpoint_dir {
            save_best(dir, &self.best)?;
            self.best_saved = true;
        }
        Ok(())
    }

    fn model(&self) -> &Joint {
        self.model.as_ref().expect("the model is present between steps")
    }

    /// Forgets the best validation loss (the validation set changed, so old losses do not
    /// compare): the next epoch's model becomes the best, and patience restarts.
    pub(crate) fn reset_selection(&mut self) {
        self.state.best_validation_loss = f64::INFINITY;
        self.state.best_epoch = self.state.epochs_done;
    }

    /// True while epochs remain and early stopping has not fired.
    pub(crate) fn running(&self) -> bool {
        self.state.epochs_done < self.config.epochs && !self.state.stopped_early
    }

    /// Validation batches of `idx` (no autodiff), each with its snapshot indices; a chunk
    /// over the edge limit becomes its tiles. An error (a refused tile layout) is kept and
    /// returned by the next [`Self::epoch`] or [`Self::select_start`]; see
    /// [`Self::try_batches`].
    pub(crate) fn batches(&self, snapshots: &[Snapshot], idx: &[usize]) -> Vec<(PinnBatch, Vec<usize>)> {
        self.try_batches(snapshots, idx).unwrap_or_else(|e| {
            self.pending.set(Some(e));
            Vec::new()
        })
    }

    /// [`Self::batches`], returning its error.
    pub(crate) fn try_batches(&self, snapshots: &[Snapshot], idx: &[usize]) -> Result<Vec<(PinnBatch, Vec<usize>)>> {
        let mut out = Vec::new();
        for c in idx.chunks(self.config.batch_size) {
            let refs: Vec<&Snapshot> = c.iter().map(|&i| &snapshots[i]).collect();
            let fourier = self.fourier.as_ref();
            match plan(&refs, self.config.tiling.as_ref(), self.config.model.layers)? {
                None => out.push((PinnBatch::new(&refs, &self.scaling, fourier, &self.base), c.to_vec())),
                Some(layout) => {
                    let whole = batch_sizes(&refs);
                    for tiles in layout.batch_tiles(&refs) {
                        out.push((PinnBatch::tile(&tiles, whole, &self.scaling, fourier, &self.base), c.to_vec()));
                    }
                }
            }
        }
        Ok(out)
    }

    /// The refusal of a batch of `refs` that needs tiles while `key` (= `value`) configures
    /// a term that needs whole snapshots.
    fn refuse_tiles(&self, key: &'static str, value: String, refs: &[&Snapshot]) -> Error {
        let edges: usize = refs.iter().map(|s| 2 * s.pairs.len()).sum();
        let limit = self.config.tiling.map_or(0, |t| t.max_edges_per_batch);
        let off = if key == "model.gates" { "train without gates".to_string() } else { format!("set {key} to 0") };
        Error::config(
            key,
            value,
            format!(
                "this term needs whole snapshots, but a batch of {edges} directed edges exceeds \
                 learning.max_edges_per_batch = {limit} and would train in spatial tiles; raise \
                 learning.max_edges_per_batch to at least {edges} or {off}"
            ),
        )
    }

    fn diverged(&self, term: &'static str, value: f64) -> Error {
        Error::Diverged {
            epoch: self.state.epochs_done,
            step: self.state.steps,
            term,
            value,
            best_epoch: self.state.best_epoch,
            kept: if self.best_saved { self.options.checkpoint_dir.clone() } else { None },
        }
    }

    /// One epoch over `train` (indices into `snapshots`), then validation on
    /// `validation`, model selection, early stopping and `state.json`.
    pub(crate) fn epoch(
        &mut self,
        snapshots: &[Snapshot],
        train: &[usize],
        validation: &[(PinnBatch, Vec<usize>)],
    ) -> Result<EpochReport> {
        if let Some(e) = self.pending.take() {
            return Err(e);
        }
        let config = self.config.clone();
        let epoch = self.state.epochs_done;
        let huber = epoch < config.huber_epochs;
        let mut t = Timings::default();
        let order = shuffled(train, config.seed, epoch);
        let steps = order.len().div_ceil(config.batch_size).max(1);
        let mut sums = [0.0f64; 7];
        let mut topo_steps = 0usize;
        let (mut norm_sum, mut lr, mut reset) = (0.0, 0.0, false);
        for chunk in order.chunks(config.batch_size) {
            let refs: Vec<&Snapshot> = chunk.iter().map(|&i| &snapshots[i]).collect();
            let layout = plan(&refs, config.tiling.as_ref(), config.model.layers)?;
            let (mut grads, value, data, phys, topo, penalty) = if let Some(layout) = &layout {
                if let Some((key, v)) = config.whole_snapshot_term() {
                    return Err(self.refuse_tiles(key, v, &refs));
                }
                let (model, fourier) = (self.model(), self.fourier.as_ref());
                let (value, grads) = data_gradients(
                    model,
                    &refs,
                    Some(layout),
                    &self.scaling,
                    fourier,
                    &config,
                    huber,
                    &self.ad,
                    &mut t,
                );
                if !value.is_finite() {
                    return Err(self.diverged("data", value));
                }
                (grads, value, value, None, None, None)
            } else {
                let t0 = Instant::now();
                let batch = PinnBatch::new(&refs, &self.scaling, self.fourier.as_ref(), &self.ad);
                t.batches += t0.elapsed().as_secs_f64();
                let prior = self.state.topo_prior.clone();
                if let Some(p) = prior.as_ref().filter(|p| p.form == LossForm::Match) {
                    for &i in chunk {
                        if let std::collections::hash_map::Entry::Vacant(e) = self.truths.entry(i) {
                            e.insert(p.truth_diagram(&snapshots[i])?);
                        }
                    }
                }
                let truths: Vec<&Diagram> = chunk.iter().filter_map(|i| self.truths.get(i)).collect();
                let loss = batch_loss(
                    self.model(),
                    &batch,
                    &refs,
                    &config,
                    &self.scales,
                    (prior.as_ref(), &truths),
                    huber,
                    self.state.steps,
                    &mut t,
                )?;
                let t0 = Instant::now();
                let value = scalar(&loss.total);
                let data = scalar(&loss.data);
                let phys = loss.physics.as_ref().map(|p| [scalar(&p[0]), scalar(&p[1]), scalar(&p[2])]);
                let topo = loss.topology.as_ref().map(|(v, _)| scalar(v));
                let penalty = loss.structure.as_ref().map(scalar);
                for (term, v) in
                    [("data", Some(data)), ("topology", topo), ("structure", penalty), ("loss", Some(value))]
                {
                    if let Some(v) = v
                        && !v.is_finite()
                    {
                        return Err(self.diverged(term, v));
                    }
                }
                if let Some(p) = phys
                    && !(p[0].is_finite() && p[1].is_finite())
                {
                    return Err(self.diverged("physics", p[0] + p[1]));
                }
                let grads = loss.total.backward();
                let grads = GradientsParams::from_grads(grads, self.model());
                t.backward += t0.elapsed().as_secs_f64();
                (grads, value, data, phys, topo, penalty)
            };
            let t0 = Instant::now();
            let norm = clip_global_norm(self.model(), &mut grads, config.grad_clip);
            if !norm.is_finite() {
                return Err(self.diverged("grad_norm", norm));
            }
            lr = self.scheduler.step();
            let restarted = self.scheduler.restarted();
            if restarted && config.reset_optimizer_at_restart {
                self.optim = config.optimizer();
                reset = true;
            }
            if self.options.trace_steps {
                self.trace.push(StepTrace {
                    epoch,
                    step: self.state.steps,
                    learning_rate: lr,
                    restarted,
                    optimizer_states: self.optim.to_record().len(),
                });
            }
            let model = self.model.take().expect("the model is present between steps");
            self.model = Some(self.optim.step(lr, model, grads));
            t.optimizer += t0.elapsed().as_secs_f64();
            sums[0] += value;
            sums[1] += data;
            if let Some(p) = phys {
                sums[2] += p[0];
                sums[3] += p[1];
                sums[4] += p[2];
            }
            if let Some(v) = topo {
                sums[5] += v;
                topo_steps += 1;
            }
            if let Some(v) = penalty {
                sums[6] += v;
            }
            norm_sum += norm;
            self.state.steps += 1;
        }
        let t0 = Instant::now();
        let valid = self.model().valid();
        let validation_loss = evaluate(&valid, validation, &config);
        t.validation += t0.elapsed().as_secs_f64();
        if !validation_loss.is_finite() {
            return Err(self.diverged("validation", validation_loss));
        }
        if validation_loss < self.state.best_validation_loss {
            self.keep_best(valid, validation_loss, epoch, false)?;
        } else if config.patience > 0 && epoch - self.state.best_epoch >= config.patience {
            self.state.stopped_early = true;
        }
        let k = steps as f64;
        let report = EpochReport {
            epoch,
            loss_form: if huber { "huber" } else { "mse" }.into(),
            train_loss: sums[0] / k,
            data: sums[1] / k,
            momentum: (config.lambda_phys > 0.0).then_some(sums[2] / k),
            antisymmetry: (config.lambda_phys > 0.0).then_some(sums[3] / k),
            dissipation: (config.lambda_phys > 0.0 && sums[4].is_finite()).then_some(sums[4] / k),
            topology: (topo_steps > 0).then(|| sums[5] / topo_steps as f64),
            structure: (config.structure != Structure::None).then_some(sums[6] / k),
            validation_loss,
            learning_rate: lr,
            grad_norm: norm_sum / k,
            optimizer_reset: reset,
            best_validation_loss: self.state.best_validation_loss,
            best_epoch: self.state.best_epoch,
            timings: t,
        };
        self.state.timings.add(&t);
        self.state.history.push(report.clone());
        self.state.epochs_done += 1;
        if let Some(dir) = &self.options.checkpoint_dir {
            write_json(&dir.join("state.json"), &self.state)?;
        }
        Ok(report)
    }

    /// The trained model (best validation weights).
    pub(crate) fn finish(self, split: &Split) -> Trained {
        Trained {
            model: self.best,
            config: self.config,
            scaling: self.scaling,
            physics: self.scales,
            fourier: self.fourier,
            split: split.clone(),
            state: self.state,
            trace: self.trace,
        }
    }
}
