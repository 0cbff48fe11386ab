//! Regression metrics of model.md §8 for 2-D vector targets (forces), burn-free so any crate
//! (the refinement network in `pinn`, the analysis stage) can reuse them on plain slices.
//!
//! For predictions ŷ and targets y, each a list of 2-D vectors (one per particle or pair),
//! with the *components* k = 1..2M pooled:
//!
//! | metric | definition |
//! |---|---|
//! | MSE | (1/2M) Σ_k (ŷ_k − y_k)² |
//! | RMSE | √MSE |
//! | MAE | (1/2M) Σ_k \|ŷ_k − y_k\| |
//! | median AE | median over k of \|ŷ_k − y_k\| (mean of the two middle values for an even count) |
//! | MAPE | 100 · mean over k ∈ K of \|ŷ_k − y_k\| / \|y_k\|, K = {k : \|y_k\| ≥ [`MAPE_FLOOR`] · RMS(y)} |
//! | max error | max over vectors of ‖ŷ_m − y_m‖₂ |
//! | max error x, y | max over vectors of \|ŷ_mx − y_mx\|, \|ŷ_my − y_my\| |
//! | R² | 1 − Σ_k (ŷ_k − y_k)² / Σ_k (y_k − ȳ_c(k))², ȳ_c the mean of component c |
//!
//! The near-zero rule of MAPE: a percentage error is meaningless where the target is near
//! zero, so components whose magnitude is below 1% of the RMS target magnitude are left
//! out ([`RegressionMetrics::mape_excluded`] counts them); MAPE is `None` when every
//! component is excluded. R² pools both components with per-component means, which is the
//! variance-weighted average of the per-component R² (scikit-learn's
//! `multioutput="variance_weighted"`); it is `None` when the targets have zero variance.
//! Sums run in f64 in input order, so results are deterministic.

use serde::{Deserialize, Serialize};

/// Components with |y_k| below `MAPE_FLOOR · RMS(y)` are left out of MAPE.
pub const MAPE_FLOOR: f64 = 0.01;

/// Regression metrics of predicted against true 2-D vectors (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegressionMetrics {
    /// Number of vectors compared.
    pub count: usize,
    /// Mean squared error over components.
    pub mse: f64,
    /// √MSE.
    pub rmse: f64,
    /// Mean absolute error over components.
    pub mae: f64,
    /// Median absolute error over components.
    pub median_ae: f64,
    /// Mean absolute percentage error (percent) over components above the near-zero floor.
    pub mape: Option<f64>,
    /// Number of components left out of MAPE by the near-zero rule.
    pub mape_excluded: usize,
    /// Largest error norm ‖ŷ − y‖ over vectors.
    pub max_error: f64,
    /// Largest |error| in x.
    pub max_error_x: f64,
    /// Largest |error| in y.
    pub max_error_y: f64,
    /// Coefficient of determination, both components pooled (None for constant targets).
    pub r2: Option<f64>,
}

impl RegressionMetrics {
    /// Computes the metrics; `None` when the slices are empty or differ in length.
    ///
    /// ```
    /// use egnn::metrics::RegressionMetrics;
    /// let truth = [[1.0, 0.0], [0.0, 2.0], [-1.0, -2.0]];
    /// let m = RegressionMetrics::compute(&truth, &truth).unwrap();
    /// assert_eq!(m.mse, 0.0);
    /// assert_eq!(m.r2, Some(1.0));
    /// ```
    pub fn compute(predicted: &[[f64; 2]], truth: &[[f64; 2]]) -> Option<Self> {
        if predicted.is_empty() || predicted.len() != truth.len() {
            return None;
        }
        let m = truth.len();
        let k = (2 * m) as f64;
        let mut sq = 0.0;
        let mut abs = 0.0;
        let mut abs_errors = Vec::with_capacity(2 * m);
        let (mut max_error, mut max_x, mut max_y) = (0.0f64, 0.0f64, 0.0f64);
        let mut mean = [0.0; 2];
        let mut sum_y2 = 0.0;
        for (p, y) in predicted.iter().zip(truth) {
            let ex = p[0] - y[0];
            let ey = p[1] - y[1];
            sq += ex * ex + ey * ey;
            abs += ex.abs() + ey.abs();
            abs_errors.push(ex.abs());
            abs_errors.push(ey.abs());
            max_error = max_error.max(ex.hypot(ey));
            max_x = max_x.max(ex.abs());
            max_y = max_y.max(ey.abs());
            mean[0] += y[0];
            mean[1] += y[1];
            sum_y2 += y[0] * y[0] + y[1] * y[1];
        }
        mean[0] /= m as f64;
        mean[1] /= m as f64;
        let mse = sq / k;
        let mut ss_tot = 0.0;
        for y in truth {
            ss_tot += (y[0] - mean[0]).powi(2) + (y[1] - mean[1]).powi(2);
        }
        let floor = MAPE_FLOOR * (sum_y2 / k).sqrt();
        let (mut ape, mut used, mut excluded) = (0.0, 0usize, 0usize);
        for (p, y) in predicted.iter().zip(truth) {
            for c in 0..2 {
                if y[c].abs() >= floor && y[c] != 0.0 {
                    ape += (p[c] - y[c]).abs() / y[c].abs();
                    used += 1;
                } else {
                    excluded += 1;
                }
            }
        }
        Some(Self {
            count: m,
            mse,
            rmse: mse.sqrt(),
            mae: abs / k,
            median_ae: median(&mut abs_errors),
            mape: (used > 0).then(|| 100.0 * ape / used as f64),
            mape_excluded: excluded,
            max_error,
            max_error_x: max_x,
            max_error_y: max_y,
            r2: (ss_tot > 0.0).then(|| 1.0 - sq / ss_tot),
        })
    }
}

/// R² alone (see the module docs); `None` for empty, mismatched or constant targets.
pub fn r2(predicted: &[[f64; 2]], truth: &[[f64; 2]]) -> Option<f64> {
    RegressionMetrics::compute(predicted, truth).and_then(|m| m.r2)
}

/// Median of `values` (sorted in place; NaN sorts last); 0 for an empty slice.
fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_values() {
        let truth = [[1.0, 0.0], [0.0, 2.0], [-1.0, -2.0], [4.0, 0.0]];
        let pred = [[1.5, 0.0], [0.0, 1.0], [-1.0, -2.0], [4.0, 3.0]];
        let m = RegressionMetrics::compute(&pred, &truth).unwrap();
        // errors: 0.5, 0, 0, -1, 0, 0, 0, 3
        assert_eq!(m.count, 4);
        assert!((m.mse - (0.25 + 1.0 + 9.0) / 8.0).abs() < 1e-15);
        assert!((m.mae - 4.5 / 8.0).abs() < 1e-15);
        assert_eq!(m.median_ae, 0.0);
        assert_eq!(m.max_error, 3.0);
        assert_eq!(m.max_error_x, 0.5);
        assert_eq!(m.max_error_y, 3.0);
        // RMS(y) = sqrt(26/8) ≈ 1.80, floor 0.018: the three zero targets are excluded.
        assert_eq!(m.mape_excluded, 3);
        let mape = 100.0 * (0.5 / 1.0 + 1.0 / 2.0 + 0.0 + 0.0 + 0.0) / 5.0;
        assert!((m.mape.unwrap() - mape).abs() < 1e-12);
        // ȳ = (1, 0); SS_tot = (0+1+4+9) + (0+4+4+0) = 22.
        assert!((m.r2.unwrap() - (1.0 - 10.25 / 22.0)).abs() < 1e-15);
    }

    #[test]
    fn degenerate_inputs() {
        assert!(RegressionMetrics::compute(&[], &[]).is_none());
        assert!(RegressionMetrics::compute(&[[0.0, 0.0]], &[]).is_none());
        let m = RegressionMetrics::compute(&[[1.0, 1.0]], &[[0.0, 0.0]]).unwrap();
        assert_eq!(m.r2, None);
        assert_eq!(m.mape, None);
        assert_eq!(m.mape_excluded, 2);
    }
}
