//! The `prior` and `match` forms of the topological loss (model.md §6; `topology.loss`).
//!
//! Both see the weights on a fixed scale instead of the study's per-snapshot min-max:
//!
//! ```text
//! w̃_ij = min(‖f̂_ij‖ / s, 1),   s = 99th percentile of the true ‖f_ij‖ on the training split
//! ```
//!
//! s is a constant of the run (saved in `topology.json`), so no gradient flows through it
//! and shrinking the largest force lowers no other bar; the few true weights above s (1 %)
//! enter with the vertices at p = 1.
//!
//! * `prior`: per dimension the mean over bars of the study's term,
//!   `L_k = (1/n_k) [Σ_{r ≤ βk*} (1 − l²) + Σ_{r > βk*} l²]` with n_k = max(bars, βk*) (0
//!   without bars), L = L_0 + L_1. βk* is estimated from the truth: the integer that
//!   minimises the mean of L_k over the training split's true diagrams. It is a prior, not
//!   a distance: each bar is pulled towards length 0 or 1, so the truth is near the floor
//!   of the term (its value is reported) but not stationary.
//! * `match`: the squared 2-Wasserstein distance between the predicted and the true
//!   diagram of the snapshot ([`topology::match_loss`]: H0 by sorted deaths, H1 by an
//!   optimal matching with the diagonal). It is zero, with zero gradient, at the truth.
//!
//! Each bar's birth and death are gathered from w̃ at its edges (1 for an H0 birth, 0 for
//! an essential death), so with the pairing and matching held fixed autodiff gives the
//! exact gradient, as for the `paper` form in [`crate::loss`]. Every term has the shape
//! `α (b − d)² + β ((b − b*)² + (d − d*)²)`, plus a constant per snapshot.

use burn::prelude::*;
use egnn::Snapshot;
use serde::{Deserialize, Serialize};
use shared::scene::LossForm;
use topology::{Diagram, GraphRef, LossConfig, PersistenceOptions};

use crate::error::{Error, Result};
use crate::loss::TopoStats;

/// The fixed scale, the estimated β* and ε of a run's `prior` / `match` loss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopoPrior {
    /// The form.
    pub form: LossForm,
    /// s, the training split's 99th percentile of true ‖f_ij‖.
    #[serde(with = "crate::exact::scalar")]
    pub scale: f64,
    /// (β0*, β1*) of the `prior` form, estimated on the training split.
    pub beta: [usize; 2],
    /// Lengths below ε count as zero (`prior`).
    pub epsilon: f64,
    /// The truth's mean L_topo on the training split under this form.
    pub truth_train: f64,
}

/// The quantile that sets the scale s.
pub const SCALE_QUANTILE: f64 = 0.99;

impl TopoPrior {
    /// Fits s and β* on the training snapshots' true pair forces.
    pub fn fit(form: LossForm, train: &[&Snapshot], epsilon: f64) -> Result<Self> {
        let mut mags: Vec<f64> =
            train.iter().flat_map(|s| s.pair_force.iter().flatten().map(|f| f[0].hypot(f[1]))).collect();
        if mags.is_empty() {
            return Err(Error::MissingInput(
                "the topological loss needs true pair forces on the training split".into(),
            ));
        }
        mags.sort_by(f64::total_cmp);
        let k = ((mags.len() - 1) as f64 * SCALE_QUANTILE).round() as usize;
        let scale = mags[k];
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::config("topology scale", scale, "the true pair forces must not all be zero"));
        }
        let mut prior = Self { form, scale, beta: [0, 0], epsilon, truth_train: 0.0 };
        let diagrams: Vec<Diagram> = train.iter().map(|s| prior.truth_diagram(s)).collect::<Result<Vec<_>>>()?;
        if form == LossForm::Prior {
            for dim in 0..2u32 {
                let lengths: Vec<Vec<f64>> = diagrams.iter().map(|d| sorted_lengths(d, dim, epsilon)).collect();
                let most = lengths.iter().map(Vec::len).max().unwrap_or(0);
                let mean = |beta: usize| lengths.iter().map(|l| prior_part(l, beta)).sum::<f64>();
                // The smallest β of least mean (ties to the smaller β).
                let mut best = (0, mean(0));
                for b in 1..=most + 1 {
                    let v = mean(b);
                    if v < best.1 - 1e-12 * best.1.abs().max(1.0) {
                        best = (b, v);
                    }
                }
                prior.beta[dim as usize] = best.0;
            }
        }
        prior.truth_train = diagrams.iter().map(|d| prior.truth_value(d)).sum::<f64>() / diagrams.len() as f64;
        Ok(prior)
    }

    /// w̃ = min(w / s, 1) of raw magnitudes, into `out`.
    pub fn weights(&self, raw: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend(raw.iter().map(|&w| (w / self.scale).min(1.0)));
    }

    /// The diagram of the weights `raw` on `s`'s pairs. For `match` it keeps the H0 bars
    /// of zero length, so that every connected network has N − 1 finite H0 bars and the
    /// pairing by sorted deaths compares like with like (a bar that shrinks to zero would
    /// otherwise shift every pair after it); zero-length H1 bars (on the diagonal, cost 0)
    /// are left out.
    pub fn diagram(&self, s: &Snapshot, raw: &[f64]) -> Result<Diagram> {
        let mut w = Vec::with_capacity(raw.len());
        self.weights(raw, &mut w);
        let i: Vec<u32> = s.pairs.iter().map(|p| p[0]).collect();
        let j: Vec<u32> = s.pairs.iter().map(|p| p[1]).collect();
        let keep = self.form == LossForm::Match;
        let mut d = topology::persistence(
            GraphRef::new(s.num_particles(), &i, &j, &w),
            &PersistenceOptions { keep_zero_length: keep },
        )?;
        if keep {
            d.bars.retain(|b| b.dim == 0 || b.birth != b.death);
        }
        Ok(d)
    }

    /// The diagram of `s`'s true pair forces.
    pub fn truth_diagram(&self, s: &Snapshot) -> Result<Diagram> {
        let f = s.pair_force.as_ref().ok_or_else(|| {
            Error::MissingInput(format!("step {}: the topological loss needs true pair forces", s.step))
        })?;
        let raw: Vec<f64> = f.iter().map(|f| f[0].hypot(f[1])).collect();
        self.diagram(s, &raw)
    }

    /// The loss of the true diagram itself (0 for `match`).
    pub fn truth_value(&self, truth: &Diagram) -> f64 {
        match self.form {
            LossForm::Match => topology::match_loss(truth, truth).value,
            _ => (0..2u32).map(|k| prior_part(&sorted_lengths(truth, k, self.epsilon), self.beta[k as usize])).sum(),
        }
    }

    /// The truth's mean loss over `snapshots`.
    pub fn truth_mean(&self, snapshots: &[&Snapshot]) -> Result<f64> {
        let mut sum = 0.0;
        for s in snapshots {
            sum += self.truth_value(&self.truth_diagram(s)?);
        }
        Ok(if snapshots.is_empty() { f64::NAN } else { sum / snapshots.len() as f64 })
    }
}

/// Lengths of dimension `dim`, those below ε as 0, decreasing.
fn sorted_lengths(d: &Diagram, dim: u32, epsilon: f64) -> Vec<f64> {
    let mut l: Vec<f64> = d.dim(dim).map(|b| b.length()).map(|l| if l < epsilon { 0.0 } else { l }).collect();
    l.sort_by(|a, b| b.total_cmp(a));
    l
}

/// The `prior` L_k of sorted lengths with target β.
fn prior_part(lengths: &[f64], beta: usize) -> f64 {
    let n = lengths.len().max(beta);
    if n == 0 {
        return 0.0;
    }
    let mut sum: f64 = lengths.iter().enumerate().map(|(r, &l)| if r < beta { 1.0 - l * l } else { l * l }).sum();
    sum += beta.saturating_sub(lengths.len()) as f64;
    sum / n as f64
}

/// One bar's term `α (b − d)² + β ((b − b*)² + (d − d*)²)`, with b and d read at the
/// extended weight indices `birth` and `death`.
#[derive(Debug, Clone, Copy)]
struct Term {
    birth: i64,
    death: i64,
    alpha: f32,
    beta: f32,
    target: [f32; 2],
}

/// The `prior` or `match` term of a batch as a `[1]` tensor (mean over snapshots), from
/// the raw weights `w` `[P]` (pair k of snapshot s at row `pair_offsets[s] + k`). `truths`
/// holds each snapshot's true diagram (used by `match`).
pub fn fixed_scale_term(
    w: Tensor<1>,
    prior: &TopoPrior,
    snapshots: &[&Snapshot],
    pair_offsets: &[usize],
    truths: &[&Diagram],
) -> Result<(Tensor<1>, TopoStats)> {
    let device = w.device();
    let total = *pair_offsets.last().unwrap_or(&0);
    let raw = crate::loss::host_values(&w);
    let started = std::time::Instant::now();
    let (one, zero) = (total as i64, total as i64 + 1);
    let mut terms: Vec<Term> = Vec::new();
    let mut constant = 0.0;
    let mut stats = TopoStats { diagrams: snapshots.len(), ..Default::default() };
    let config = LossConfig { epsilon: prior.epsilon, beta0: prior.beta[0], beta1: prior.beta[1] };
    for (s, snap) in snapshots.iter().enumerate() {
        let p0 = pair_offsets[s];
        let diagram = prior.diagram(snap, &raw[p0..pair_offsets[s + 1]])?;
        let index = |e: Option<u32>, none: i64| e.map_or(none, |e| (p0 + e as usize) as i64);
        let mut kept = 0.0;
        let (value, parts) = match prior.form {
            LossForm::Match => {
                let m = topology::match_loss(&diagram, truths[s]);
                for t in &m.terms {
                    let term = match t.target {
                        Some((b, d)) => Term {
                            birth: index(t.birth_edge, one),
                            death: index(t.death_edge, zero),
                            alpha: 0.0,
                            beta: 1.0,
                            target: [b as f32, d as f32],
                        },
                        None => Term {
                            birth: index(t.birth_edge, one),
                            death: index(t.death_edge, zero),
                            alpha: 0.5,
                            beta: 0.0,
                            target: [0.0, 0.0],
                        },
                    };
                    kept += match t.target {
                        Some((b, d)) => (t.birth - b).powi(2) + (t.death - d).powi(2),
                        None => 0.5 * (t.birth - t.death).powi(2),
                    };
                    terms.push(term);
                }
                (m.value, [m.h0, m.h1])
            }
            _ => {
                let (l0, l1, bars) = topology::loss_of_diagram(&diagram, &config);
                let mut counts = [0usize; 2];
                for b in &bars {
                    counts[b.dim as usize] += 1;
                }
                let n = [counts[0].max(config.beta0), counts[1].max(config.beta1)];
                let parts =
                    [if n[0] > 0 { l0 / n[0] as f64 } else { 0.0 }, if n[1] > 0 { l1 / n[1] as f64 } else { 0.0 }];
                for b in bars.iter().filter(|b| b.dl != 0.0) {
                    let sign = if b.target { -1.0 } else { 1.0 };
                    let alpha = sign / n[b.dim as usize] as f64;
                    kept += alpha * b.length * b.length;
                    terms.push(Term {
                        birth: index(b.birth_edge, one),
                        death: index(b.death_edge, zero),
                        alpha: alpha as f32,
                        beta: 0.0,
                        target: [0.0, 0.0],
                    });
                }
                (parts[0] + parts[1], parts)
            }
        };
        stats.value += value;
        stats.l0 += parts[0];
        stats.l1 += parts[1];
        constant += value - kept;
    }
    stats.persistence_seconds = started.elapsed().as_secs_f64();
    stats.active_bars = terms.len();
    let scale = if snapshots.is_empty() { 0.0 } else { 1.0 / snapshots.len() as f64 };
    stats.value *= scale;
    stats.l0 *= scale;
    stats.l1 *= scale;
    if terms.is_empty() {
        return Ok((Tensor::<1>::from_floats([(constant * scale) as f32], &device), stats));
    }
    let n = terms.len();
    let ints = |v: Vec<i64>| Tensor::<1, Int>::from_data(TensorData::new(v, [n]), &device);
    let floats = |v: Vec<f32>| Tensor::<1>::from_data(TensorData::new(v, [n]), &device);
    let normalised = w.div_scalar(prior.scale).clamp_max(1.0);
    let extended = Tensor::cat(vec![normalised, Tensor::<1>::from_floats([1.0, 0.0], &device)], 0);
    let b = extended.clone().select(0, ints(terms.iter().map(|t| t.birth).collect()));
    let d = extended.select(0, ints(terms.iter().map(|t| t.death).collect()));
    let alpha = floats(terms.iter().map(|t| t.alpha).collect());
    let beta = floats(terms.iter().map(|t| t.beta).collect());
    let tb = floats(terms.iter().map(|t| t.target[0]).collect());
    let td = floats(terms.iter().map(|t| t.target[1]).collect());
    let value =
        (b.clone() - d.clone()).powi_scalar(2) * alpha + ((b - tb).powi_scalar(2) + (d - td).powi_scalar(2)) * beta;
    Ok((value.sum().add_scalar(constant).mul_scalar(scale), stats))
}
