//! Inference, prediction tables and the metrics of model.md §8 for a trained joint model.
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
//! [`topology::distance`]; they are absent (NaN) for snapshots without true pair forces
//! and for networks of more than [`DISTANCE_MAX_NODES`] nodes (the exact 1-Wasserstein
//! matching is O(n³) in the bars), where the spectral gap (a Lanczos solve whose
//! convergence slows as the gap closes, like 1/N in a 2D network) is left out too.

use egnn::Snapshot;
use egnn::metrics::RegressionMetrics;
use egnn::predict::{RowLabel, SnapshotPrediction, append_metrics_row, append_tables, push_predictions};
use shared::tables::{MetricsTable, PairPredictionsTable, ParticlePredictionsTable};
use topology::{GraphRef, PersistenceOptions};

use crate::batch::PinnBatch;
use crate::error::Result;
use crate::train::{Trained, device};

/// Largest network whose diagrams are compared with the truth's (about as many bars as
/// nodes; the Hungarian matching on 2 × 5,000 points takes seconds) and whose spectral
/// gap is computed.
pub const DISTANCE_MAX_NODES: usize = 5_000;

/// Runs the model on `snapshots`, `batch_size` at a time. The predictions are the egnn
/// crate's type, with `force` the refined F̃ and `interaction` Σ_j f̂_ij, so its table and
/// metric helpers apply unchanged. The EGNN alone predicts batches of more than
/// [`egnn::predict::BURN_FREE_ABOVE_EDGES`] directed edges with the burn-free pass.
pub fn predict(trained: &Trained, snapshots: &[&Snapshot]) -> Vec<SnapshotPrediction> {
    let device = device();
    let mut out = Vec::with_capacity(snapshots.len());
    let m = &trained.model;
    let egnn_only = m.egnn_only();
    let mut native: Option<egnn::infer::Inference> = None;
    for chunk in snapshots.chunks(trained.config.batch_size.max(1)) {
        if egnn_only && egnn::predict::directed_edges(chunk) > egnn::predict::BURN_FREE_ABOVE_EDGES {
            let inference = native.get_or_insert_with(|| egnn::infer::Inference::new(&m.egnn, &trained.scaling));
            out.extend(chunk.iter().map(|s| inference.predict(s)));
            continue;
        }
        let batch = PinnBatch::new(chunk, &trained.scaling, trained.fourier.as_ref(), &device);
        let o = trained.model.forward(&batch.graph, batch.features.as_ref());
        push_predictions(&batch.graph, chunk, [o.egnn.pair_force, o.refined, o.egnn.interaction], &mut out);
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
        if let Some(f) = &s.pair_force
            && s.num_particles() <= DISTANCE_MAX_NODES
        {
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
        m.spectral_gap += if s.num_particles() <= DISTANCE_MAX_NODES {
            analysis::spectral::normalized_gap(&g, true, analysis::spectral::Solver::Auto)?
        } else {
            f64::NAN
        };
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
pub fn append_row(table: &mut MetricsTable, label: RowLabel<'_>, m: &SplitMetrics) {
    append_metrics_row(table, label, m.force.as_ref(), m.pair_r2);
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
        append_row(&mut out.metrics, RowLabel { run, condition, seed: trained.config.seed, lambda, split: name }, &m);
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
    let t = table;
    let rows: Vec<usize> = (0..t.run.len()).filter(|&r| t.split[r] == "test").collect();
    let regression = markdown(
        &[
            "run",
            "condition",
            "λ_topo",
            "MSE",
            "RMSE",
            "MAE",
            "median AE",
            "MAPE %",
            "max err",
            "max err x",
            "max err y",
            "R²",
            "pair R²",
        ],
        rows.iter().map(|&r| {
            let mut cells = vec![t.run[r].clone(), t.condition[r].clone(), t.lambda[r].to_string(), g(t.mse[r])];
            for v in
                [t.rmse[r], t.mae[r], t.median_ae[r], t.mape[r], t.max_error[r], t.max_error_x[r], t.max_error_y[r]]
            {
                cells.push(f(v));
            }
            cells.extend([g(t.r2[r]), g(t.pair_r2[r])]);
            cells
        }),
    );
    let topology = markdown(
        &[
            "run",
            "dominant H0 lifetime",
            "mean H1 lifetime",
            "median H1 lifetime",
            "H1 bars > ε",
            "spectral gap",
            "triangles",
            "bottleneck H0",
            "bottleneck H1",
            "W1 H0",
            "W1 H1",
        ],
        rows.iter().map(|&r| {
            let values = [
                t.h0_dominant_lifetime[r],
                t.h1_mean_lifetime[r],
                t.h1_median_lifetime[r],
                t.h1_bars_above_eps[r],
                t.spectral_gap[r],
                t.triangles[r],
                t.bottleneck_h0[r],
                t.bottleneck_h1[r],
                t.wasserstein_h0[r],
                t.wasserstein_h1[r],
            ];
            std::iter::once(t.run[r].clone()).chain(values.map(f)).collect()
        }),
    );
    regression + "\n" + &topology
}

/// A Markdown table: the header row, the separator and one row per item of `rows`.
fn markdown(header: &[&str], rows: impl Iterator<Item = Vec<String>>) -> String {
    let mut s = format!("| {} |\n|{}\n", header.join(" | "), "---|".repeat(header.len()));
    for cells in rows {
        s += &format!("| {} |\n", cells.join(" | "));
    }
    s
}
