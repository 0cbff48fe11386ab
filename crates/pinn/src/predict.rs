//! Inference, prediction tables and the metrics of DESIGN §8 for a trained joint model.
//!
//! Regression metrics are [`egnn::metrics::RegressionMetrics`] on the refined per-particle
//! forces F̃ (MAPE leaves out components below 1% of the RMS target; see that module).
//! Topology-aware metrics describe the *predicted* force network of each evaluated
//! snapshot, w_ij = ‖f̂_ij‖ min-max normalised, averaged over the snapshots of the split:
//!
//! | column | definition |
//! |---|---|
//! | h0_dominant_lifetime | longest finite H0 bar ([`topology::summarise`]) |
//! | h1_mean_lifetime, h1_median_lifetime | over all H1 bars (essential ones: their birth); 0 when there are none |
//! | h1_bars_above_eps | H1 bars with length ≥ ε |
//! | spectral_gap | second-smallest eigenvalue of the normalised Laplacian weighted by w (analysis crate) |
//! | triangles | triangles of the predicted network (edges with w > 0) |
//! | bottleneck_h0/h1 | bottleneck distance to the true network's diagram (true ‖f_ij‖, min-max normalised), per dimension |
//! | wasserstein_h0/h1 | 1-Wasserstein distance to it (L∞ ground metric, GUDHI's convention) |
//!
//! The distances compare every bar, essential ones included (death 0), and are those of
//! [`topology::distance`]; they are absent (NaN) for snapshots without true pair forces.

use burn::prelude::*;
use egnn::metrics::RegressionMetrics;
use egnn::predict::{SnapshotPrediction, append_metrics_row, append_tables};
use egnn::{GraphBatch, Snapshot};
use shared::tables::{MetricsTable, PairPredictionsTable, ParticlePredictionsTable};
use topology::{GraphRef, PersistenceOptions};

use crate::batch::PinnBatch;
use crate::error::Result;
use crate::train::{Trained, device};

fn rows(t: Tensor<2>) -> Vec<[f64; 2]> {
    let v: Vec<f32> = t.into_data().convert::<f32>().try_to_vec::<f32>().expect("f32 data");
    v.chunks_exact(2).map(|c| [c[0] as f64, c[1] as f64]).collect()
}

/// Runs the model on `snapshots`, `batch_size` at a time. The predictions are the egnn
/// crate's type, with `force` the refined F̃ and `interaction` Σ_j f̂_ij, so its table and
/// metric helpers apply unchanged.
pub fn predict(trained: &Trained, snapshots: &[&Snapshot]) -> Vec<SnapshotPrediction> {
    let device = device();
    let mut out = Vec::with_capacity(snapshots.len());
    for chunk in snapshots.chunks(trained.config.batch_size.max(1)) {
        let batch = PinnBatch::new(chunk, &trained.scaling, trained.fourier.as_ref(), &device);
        let o = trained.model.forward(&batch.graph, batch.features.as_ref());
        let pair = rows(o.egnn.pair_force);
        let force = rows(o.refined);
        let interaction = rows(o.egnn.interaction);
        let g: &GraphBatch = &batch.graph;
        for (s, snap) in chunk.iter().enumerate() {
            let (n0, n1) = (g.node_offsets[s], g.node_offsets[s + 1]);
            let (p0, p1) = (g.pair_offsets[s], g.pair_offsets[s + 1]);
            out.push(SnapshotPrediction {
                step: snap.step,
                pair_force: pair[p0..p1].to_vec(),
                force: force[n0..n1].to_vec(),
                interaction: interaction[n0..n1].to_vec(),
            });
        }
    }
    out
}

/// The topology-aware metrics of a set of predicted networks (module docs), as means over
/// snapshots.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TopologyMetrics {
    /// Mean dominant H0 lifetime.
    pub h0_dominant_lifetime: f64,
    /// Mean of the per-snapshot mean H1 lifetime.
    pub h1_mean_lifetime: f64,
    /// Mean of the per-snapshot median H1 lifetime.
    pub h1_median_lifetime: f64,
    /// Mean number of H1 bars above ε.
    pub h1_bars_above_eps: f64,
    /// Mean spectral gap of the weighted normalised Laplacian.
    pub spectral_gap: f64,
    /// Mean triangle count.
    pub triangles: f64,
    /// Mean bottleneck distance to the true diagram, (H0, H1).
    pub bottleneck: [f64; 2],
    /// Mean 1-Wasserstein distance to the true diagram, (H0, H1).
    pub wasserstein: [f64; 2],
}

/// The points (birth, death) of dimension `dim`.
fn points(d: &topology::Diagram, dim: u32) -> Vec<(f64, f64)> {
    d.dim(dim).map(|b| (b.birth, b.death)).collect()
}

/// Topology-aware metrics of the predicted networks of `snapshots`.
pub fn topology_metrics(
    snapshots: &[&Snapshot],
    predictions: &[SnapshotPrediction],
    epsilon: f64,
) -> Result<Option<TopologyMetrics>> {
    if snapshots.is_empty() {
        return Ok(None);
    }
    let mut m = TopologyMetrics::default();
    let mut weights = Vec::new();
    let mut true_weights = Vec::new();
    let mut compared = 0usize;
    for (s, p) in snapshots.iter().zip(predictions) {
        let raw: Vec<f64> = p.pair_force.iter().map(|f| f[0].hypot(f[1])).collect();
        topology::normalise(&raw, &mut weights)?;
        let i: Vec<u32> = s.pairs.iter().map(|p| p[0]).collect();
        let j: Vec<u32> = s.pairs.iter().map(|p| p[1]).collect();
        let options = PersistenceOptions { keep_zero_length: false };
        let diagram = topology::persistence(GraphRef::new(s.num_particles(), &i, &j, &weights), &options)?;
        if let Some(f) = &s.pair_force {
            let raw: Vec<f64> = f.iter().map(|f| f[0].hypot(f[1])).collect();
            topology::normalise(&raw, &mut true_weights)?;
            let truth = topology::persistence(GraphRef::new(s.num_particles(), &i, &j, &true_weights), &options)?;
            for dim in 0..2u32 {
                let (a, b) = (points(&diagram, dim), points(&truth, dim));
                m.bottleneck[dim as usize] += topology::distance::bottleneck(&a, &b);
                m.wasserstein[dim as usize] +=
                    topology::distance::wasserstein(&a, &b, 1.0, topology::distance::Ground::LInf);
            }
            compared += 1;
        }
        let summary = topology::summarise(&diagram, epsilon, 1);
        m.h0_dominant_lifetime += summary.dominant_h0.unwrap_or(0.0);
        m.h1_mean_lifetime += summary.h1_mean.unwrap_or(0.0);
        m.h1_median_lifetime += summary.h1_median.unwrap_or(0.0);
        m.h1_bars_above_eps += summary.h1_above_epsilon as f64;
        let kept: Vec<usize> = (0..raw.len()).filter(|&k| raw[k] > 0.0).collect();
        let edges: Vec<(u32, u32)> = kept.iter().map(|&k| (s.pairs[k][0], s.pairs[k][1])).collect();
        let w: Vec<f64> = kept.iter().map(|&k| weights[k].max(f64::MIN_POSITIVE)).collect();
        let g = analysis::graph::Graph::new(s.num_particles(), &edges, Some(&w))?;
        m.spectral_gap += analysis::spectral::normalized_gap(&g, true, analysis::spectral::Solver::Auto)?;
        m.triangles += analysis::clustering::clustering(&g).total_triangles() as f64;
    }
    let k = snapshots.len() as f64;
    for v in [
        &mut m.h0_dominant_lifetime,
        &mut m.h1_mean_lifetime,
        &mut m.h1_median_lifetime,
        &mut m.h1_bars_above_eps,
        &mut m.spectral_gap,
        &mut m.triangles,
    ] {
        *v /= k;
    }
    for v in m.bottleneck.iter_mut().chain(m.wasserstein.iter_mut()) {
        *v = if compared == snapshots.len() { *v / k } else { f64::NAN };
    }
    Ok(Some(m))
}

/// Metrics of one split.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitMetrics {
    /// Per-particle regression metrics on F̃.
    pub force: Option<RegressionMetrics>,
    /// Pair-force R².
    pub pair_r2: Option<f64>,
    /// Topology-aware metrics of the predicted networks.
    pub topology: Option<TopologyMetrics>,
}

/// Evaluates predictions of `snapshots` (same order): the egnn crate's regression metrics
/// and the topology-aware ones.
pub fn evaluate(snapshots: &[&Snapshot], predictions: &[SnapshotPrediction], epsilon: f64) -> Result<SplitMetrics> {
    let (force, pair_r2) = egnn::predict::evaluate(snapshots, predictions);
    Ok(SplitMetrics { force, pair_r2, topology: topology_metrics(snapshots, predictions, epsilon)? })
}

/// Appends a `metrics` row with the regression and topology columns.
pub fn append_row(
    table: &mut MetricsTable,
    run: &str,
    condition: &str,
    seed: u64,
    lambda: f64,
    split: &str,
    m: &SplitMetrics,
) {
    append_metrics_row(table, run, condition, seed, lambda, split, m.force.as_ref(), m.pair_r2);
    if let Some(t) = &m.topology {
        let last = table.run.len() - 1;
        table.h0_dominant_lifetime[last] = t.h0_dominant_lifetime;
        table.h1_mean_lifetime[last] = t.h1_mean_lifetime;
        table.h1_median_lifetime[last] = t.h1_median_lifetime;
        table.h1_bars_above_eps[last] = t.h1_bars_above_eps;
        table.spectral_gap[last] = t.spectral_gap;
        table.triangles[last] = t.triangles;
        table.bottleneck_h0[last] = t.bottleneck[0];
        table.bottleneck_h1[last] = t.bottleneck[1];
        table.wasserstein_h0[last] = t.wasserstein[0];
        table.wasserstein_h1[last] = t.wasserstein[1];
    }
}

/// Everything a trained run writes: predictions of every snapshot and metrics rows for the
/// validation and test splits.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    /// `pair_predictions` rows.
    pub pairs: PairPredictionsTable,
    /// `particle_predictions` rows (F̃).
    pub particles: ParticlePredictionsTable,
    /// `metrics` rows.
    pub metrics: MetricsTable,
    /// Test-split metrics.
    pub test: Option<SplitMetrics>,
}

/// Predicts every snapshot with `trained` under label `run` and evaluates the validation
/// and test splits; `condition` and `lambda` fill the metrics rows.
pub fn predict_all(
    trained: &Trained,
    snapshots: &[Snapshot],
    run: &str,
    condition: &str,
    lambda: f64,
    out: &mut Outputs,
) -> Result<()> {
    let refs: Vec<&Snapshot> = snapshots.iter().collect();
    let preds = predict(trained, &refs);
    append_tables(run, &refs, &preds, &mut out.pairs, &mut out.particles);
    for (name, idx) in [("validation", &trained.split.validation), ("test", &trained.split.test)] {
        if idx.is_empty() {
            continue;
        }
        let s: Vec<&Snapshot> = idx.iter().map(|&i| &snapshots[i]).collect();
        let p: Vec<SnapshotPrediction> = idx.iter().map(|&i| preds[i].clone()).collect();
        let m = evaluate(&s, &p, trained.config.topo_epsilon)?;
        append_row(&mut out.metrics, run, condition, trained.config.seed, lambda, name, &m);
        let last = out.metrics.run.len() - 1;
        out.metrics.validation_loss[last] = trained.state.best_validation_loss;
        if name == "test" {
            out.test = Some(m);
        }
    }
    Ok(())
}

/// Table 1 as Markdown: one row per test-split metrics row of `table` (regression set,
/// then the topology-aware set). MAPE leaves out target components below 1% of the RMS
/// target (the near-zero rule of [`egnn::metrics`]).
pub fn markdown_table(table: &MetricsTable) -> String {
    let f = |v: f64| if v.is_finite() { format!("{v:.4}") } else { "—".to_string() };
    let g = |v: f64| if v.is_finite() { format!("{v:.6}") } else { "—".to_string() };
    let mut s = String::from(
        "| run | condition | λ_topo | MSE | RMSE | MAE | median AE | MAPE % | max err | max err x | max err y | R² | pair R² |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let rows: Vec<usize> = (0..table.run.len()).filter(|&r| table.split[r] == "test").collect();
    for &r in &rows {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            table.run[r],
            table.condition[r],
            table.lambda[r],
            g(table.mse[r]),
            f(table.rmse[r]),
            f(table.mae[r]),
            f(table.median_ae[r]),
            f(table.mape[r]),
            f(table.max_error[r]),
            f(table.max_error_x[r]),
            f(table.max_error_y[r]),
            g(table.r2[r]),
            g(table.pair_r2[r]),
        );
    }
    s += "\n| run | dominant H0 lifetime | mean H1 lifetime | median H1 lifetime | H1 bars > ε | spectral gap | triangles | bottleneck H0 | bottleneck H1 | W1 H0 | W1 H1 |\n\
          |---|---|---|---|---|---|---|---|---|---|---|\n";
    for &r in &rows {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            table.run[r],
            f(table.h0_dominant_lifetime[r]),
            f(table.h1_mean_lifetime[r]),
            f(table.h1_median_lifetime[r]),
            f(table.h1_bars_above_eps[r]),
            f(table.spectral_gap[r]),
            f(table.triangles[r]),
            f(table.bottleneck_h0[r]),
            f(table.bottleneck_h1[r]),
            f(table.wasserstein_h0[r]),
            f(table.wasserstein_h1[r]),
        );
    }
    s
}
