//! Inference on snapshots, prediction tables and the regression metrics of model.md §8.

use burn::prelude::*;
use shared::tables::{MetricsTable, PairPredictionsTable, ParticlePredictionsTable, Table};

use crate::data::{GraphBatch, Snapshot, SplitData};
use crate::metrics::{RegressionMetrics, r2};
use crate::model::Egnn;
use crate::train::TrainedModel;

/// Predictions for one snapshot, in force units.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotPrediction {
    /// Recorded step.
    pub step: u64,
    /// f̂_ij per pair of the snapshot, in its pair order.
    pub pair_force: Vec<[f64; 2]>,
    /// F̂_i per particle.
    pub force: Vec<[f64; 2]>,
    /// Σ_j f̂_ij per particle.
    pub interaction: Vec<[f64; 2]>,
}

/// The rows of a `[rows, 2]` tensor as `[f64; 2]`.
fn rows(t: Tensor<2>) -> Vec<[f64; 2]> {
    let v: Vec<f32> = t.into_data().convert::<f32>().try_to_vec::<f32>().expect("f32 data");
    v.chunks_exact(2).map(|c| [c[0] as f64, c[1] as f64]).collect()
}

/// Batches of more directed edges than this are predicted snapshot by snapshot with the
/// burn-free pass ([`crate::infer`], memory O(N·W + E)); smaller ones with burn's forward
/// pass, the one training uses.
pub const BURN_FREE_ABOVE_EDGES: usize = 500_000;

/// Directed edges of a batch of snapshots.
pub fn directed_edges(snapshots: &[&Snapshot]) -> usize {
    snapshots.iter().map(|s| 2 * s.pairs.len()).sum()
}

/// Runs `model` on `snapshots` in batches of `batch_size` snapshots.
pub fn predict(
    model: &Egnn,
    snapshots: &[&Snapshot],
    scaling: &crate::Scaling,
    batch_size: usize,
) -> Vec<SnapshotPrediction> {
    let device = crate::train::device();
    let mut out = Vec::with_capacity(snapshots.len());
    let mut native: Option<crate::infer::Inference> = None;
    for chunk in snapshots.chunks(batch_size.max(1)) {
        if directed_edges(chunk) > BURN_FREE_ABOVE_EDGES {
            let inference = native.get_or_insert_with(|| crate::infer::Inference::new(model, scaling));
            out.extend(chunk.iter().map(|s| inference.predict(s)));
            continue;
        }
        let batch = GraphBatch::new(chunk, scaling, &device);
        let o = model.forward(&batch);
        push_predictions(&batch, chunk, [o.pair_force, o.force, o.interaction], &mut out);
    }
    out
}

/// Cuts the stacked outputs of one batch of `chunk` — pair forces `[P, 2]`, per-particle
/// forces `[N, 2]` and interactions `[N, 2]`, in force units — into one prediction per
/// snapshot (rows `pair_offsets[s]..pair_offsets[s + 1]` and
/// `node_offsets[s]..node_offsets[s + 1]` of snapshot s), appended to `out`.
pub fn push_predictions(
    batch: &GraphBatch,
    chunk: &[&Snapshot],
    [pair_force, force, interaction]: [Tensor<2>; 3],
    out: &mut Vec<SnapshotPrediction>,
) {
    let pair = rows(pair_force);
    let force = rows(force);
    let inter = rows(interaction);
    for (s, snap) in chunk.iter().enumerate() {
        let (n0, n1) = (batch.node_offsets[s], batch.node_offsets[s + 1]);
        let (p0, p1) = (batch.pair_offsets[s], batch.pair_offsets[s + 1]);
        out.push(SnapshotPrediction {
            step: snap.step,
            pair_force: pair[p0..p1].to_vec(),
            force: force[n0..n1].to_vec(),
            interaction: inter[n0..n1].to_vec(),
        });
    }
}

/// Per-particle and pair metrics of `predictions` against the labels of `snapshots`
/// (same order). `None` where labels are missing or there is nothing to compare.
pub fn evaluate(
    snapshots: &[&Snapshot],
    predictions: &[SnapshotPrediction],
) -> (Option<RegressionMetrics>, Option<f64>) {
    let (mut pf, mut tf, mut pp, mut tp) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut all_force, mut all_pairs) = (true, true);
    for (s, p) in snapshots.iter().zip(predictions) {
        match &s.force {
            Some(f) => {
                tf.extend_from_slice(f);
                pf.extend_from_slice(&p.force);
            }
            None => all_force = false,
        }
        match &s.pair_force {
            Some(f) => {
                tp.extend_from_slice(f);
                pp.extend_from_slice(&p.pair_force);
            }
            None => all_pairs = false,
        }
    }
    let force = if all_force { RegressionMetrics::compute(&pf, &tf) } else { None };
    let pair = if all_pairs { r2(&pp, &tp) } else { None };
    (force, pair)
}

/// Appends predictions to the two prediction tables under label `run`.
pub fn append_tables(
    run: &str,
    snapshots: &[&Snapshot],
    predictions: &[SnapshotPrediction],
    pairs: &mut PairPredictionsTable,
    particles: &mut ParticlePredictionsTable,
) {
    for (s, p) in snapshots.iter().zip(predictions) {
        for (&[i, j], f) in s.pairs.iter().zip(&p.pair_force) {
            pairs.run.push(run.to_string());
            pairs.step.push(s.step);
            pairs.i.push(i);
            pairs.j.push(j);
            pairs.fx.push(f[0]);
            pairs.fy.push(f[1]);
        }
        for (id, f) in p.force.iter().enumerate() {
            particles.run.push(run.to_string());
            particles.step.push(s.step);
            particles.id.push(id as u32);
            particles.fx.push(f[0]);
            particles.fy.push(f[1]);
        }
    }
}

/// Splits prediction tables written by [`append_tables`] over all of `data`'s snapshots
/// (rows in snapshot order) into one pair of tables per simulation of `data.runs`, in
/// that order, so that each run directory gets the predictions of its own snapshots.
/// Panics if the tables do not have the rows of `data`'s snapshots.
pub fn split_by_run(
    data: &SplitData,
    mut pairs: PairPredictionsTable,
    mut particles: ParticlePredictionsTable,
) -> Vec<(PairPredictionsTable, ParticlePredictionsTable)> {
    let mut parts = Vec::with_capacity(data.runs.len());
    for run in &data.runs {
        let snapshots = &data.data.snapshots[run.snapshots.clone()];
        let pair_rows: usize = snapshots.iter().map(|s| s.pairs.len()).sum();
        let particle_rows: usize = snapshots.iter().map(Snapshot::num_particles).sum();
        let (rest_pairs, rest_particles) = (pairs.split_off(pair_rows), particles.split_off(particle_rows));
        parts.push((pairs, particles));
        (pairs, particles) = (rest_pairs, rest_particles);
    }
    assert!(pairs.is_empty() && particles.is_empty(), "prediction tables have rows past the last run");
    parts
}

/// What a `metrics` row is about: the run label, the condition, the seed, λ_topo and the
/// split (`validation` or `test`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowLabel<'a> {
    /// Run label.
    pub run: &'a str,
    /// Condition.
    pub condition: &'a str,
    /// Seed.
    pub seed: u64,
    /// λ_topo.
    pub lambda: f64,
    /// Split.
    pub split: &'a str,
}

/// Appends one `metrics` row (regression columns only; topology columns null).
pub fn append_metrics_row(
    table: &mut MetricsTable,
    label: RowLabel<'_>,
    force: Option<&RegressionMetrics>,
    pair_r2: Option<f64>,
) {
    let nan = f64::NAN;
    let f = |g: fn(&RegressionMetrics) -> f64| force.map_or(nan, g);
    table.run.push(label.run.into());
    table.condition.push(label.condition.into());
    table.seed.push(label.seed);
    table.lambda.push(label.lambda);
    table.split.push(label.split.into());
    table.mse.push(f(|m| m.mse));
    table.rmse.push(f(|m| m.rmse));
    table.mae.push(f(|m| m.mae));
    table.median_ae.push(f(|m| m.median_ae));
    table.mape.push(force.and_then(|m| m.mape).unwrap_or(nan));
    table.max_error.push(f(|m| m.max_error));
    table.max_error_x.push(f(|m| m.max_error_x));
    table.max_error_y.push(f(|m| m.max_error_y));
    table.r2.push(force.and_then(|m| m.r2).unwrap_or(nan));
    table.pair_r2.push(pair_r2.unwrap_or(nan));
    for col in [
        &mut table.h0_dominant_lifetime,
        &mut table.h1_mean_lifetime,
        &mut table.h1_median_lifetime,
        &mut table.h1_bars_above_eps,
        &mut table.spectral_gap,
        &mut table.triangles,
        &mut table.bottleneck_h0,
        &mut table.bottleneck_h1,
        &mut table.wasserstein_h0,
        &mut table.wasserstein_h1,
        &mut table.validation_loss,
    ] {
        col.push(nan);
    }
}

/// All outputs of a trained model on a dataset: prediction tables for every snapshot and
/// metrics rows for the validation and test splits.
#[derive(Debug, Clone, Default)]
pub struct PredictionOutputs {
    /// `pair_predictions`.
    pub pairs: PairPredictionsTable,
    /// `particle_predictions`.
    pub particles: ParticlePredictionsTable,
    /// `metrics` (one row per evaluated split).
    pub metrics: MetricsTable,
    /// Test-split per-particle metrics.
    pub test: Option<RegressionMetrics>,
    /// Test-split pair R².
    pub test_pair_r2: Option<f64>,
}

/// Predicts every snapshot with `trained` and evaluates the validation and test splits.
pub fn predict_all(trained: &TrainedModel, snapshots: &[Snapshot], run: &str) -> PredictionOutputs {
    let refs: Vec<&Snapshot> = snapshots.iter().collect();
    let preds = predict(&trained.model, &refs, &trained.scaling, trained.config.batch_size);
    let mut out = PredictionOutputs::default();
    append_tables(run, &refs, &preds, &mut out.pairs, &mut out.particles);
    for (name, idx) in [("validation", &trained.split.validation), ("test", &trained.split.test)] {
        if idx.is_empty() {
            continue;
        }
        let s: Vec<&Snapshot> = idx.iter().filter_map(|&i| snapshots.get(i)).collect();
        let p: Vec<SnapshotPrediction> = idx.iter().filter_map(|&i| preds.get(i).cloned()).collect();
        let (force, pair) = evaluate(&s, &p);
        let label = RowLabel { run, condition: "egnn", seed: trained.config.seed, lambda: 0.0, split: name };
        append_metrics_row(&mut out.metrics, label, force.as_ref(), pair);
        if name == "test" {
            out.test = force;
            out.test_pair_r2 = pair;
        }
    }
    out
}
