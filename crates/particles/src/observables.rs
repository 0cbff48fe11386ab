//! Observables of a trajectory and the comparison of two rollouts from the same start.
//!
//! * [`msd`]: MSD(t_k) = ⟨|r̃_i(t_k) − r̃_i(t_0)|²⟩_i on unwrapped positions (time origin =
//!   the first frame, averaged over particles).
//! * [`orientation_autocorrelation`]: C(t_k) = ⟨e_i(t_k)·e_i(t_0)⟩_i = ⟨cos(θ_i(t_k) − θ_i(t_0))⟩_i.
//! * [`pair_correlation`]: g(r) in a periodic box of side L, from the minimum-image pair
//!   distances of the given frames, normalised so that an ideal gas gives 1 in every bin:
//!   g(r_b) = count_b / (frames · N(N−1)/2 · π(r_{b+1}² − r_b²)/L²). Bins cover [0, r_max),
//!   r_max < L/2 (so each pair is counted once by its minimum image).
//! * [`compare`]: reference (ground truth) against a model rollout from the same start: per
//!   kept frame the two MSDs, their relative difference, the two orientation correlations,
//!   the RMS difference of g(r) over a sliding window of frames, and the RMS distance
//!   between the unwrapped positions; plus how long the model rollout stayed stable.
//!
//! Both rollouts of [`compare`] use the same scene, so the same seed: the same initial
//! state and the same noise ξ, η (counter-based), and their differences come from the
//! forces alone. Early on the position RMS distance then measures the model's force error
//! directly; once chaos decorrelates the trajectories it saturates, and the statistical
//! observables (MSD, C(t), g(r)) are what remain comparable.

use graph::{NeighbourSearch, Periodic};
use shared::scene::NeighbourMethod;

use crate::error::Result;
use crate::rollout::{Frame, Instability, Rollout, Trajectory};

/// MSD at every frame relative to the first (length²).
pub fn msd(t: &Trajectory) -> Vec<f64> {
    let Some(first) = t.frames.first() else { return Vec::new() };
    let n = first.xu.len().max(1) as f64;
    t.frames
        .iter()
        .map(|f| {
            let s: f64 =
                (0..f.xu.len()).map(|i| (f.xu[i] - first.xu[i]).powi(2) + (f.yu[i] - first.yu[i]).powi(2)).sum();
            s / n
        })
        .collect()
}

/// ⟨e_i(t)·e_i(0)⟩ at every frame relative to the first.
pub fn orientation_autocorrelation(t: &Trajectory) -> Vec<f64> {
    let Some(first) = t.frames.first() else { return Vec::new() };
    let n = first.theta.len().max(1) as f64;
    t.frames.iter().map(|f| (0..f.theta.len()).map(|i| (f.theta[i] - first.theta[i]).cos()).sum::<f64>() / n).collect()
}

/// g(r) on bins of width r_max / bins.
#[derive(Debug, Clone, PartialEq)]
pub struct PairCorrelation {
    /// Bin centres.
    pub r: Vec<f64>,
    /// g at each bin.
    pub g: Vec<f64>,
    /// Pair counts per bin (all frames).
    pub counts: Vec<u64>,
    /// The ideal-gas expectation of each count.
    pub expected: Vec<f64>,
}

impl PairCorrelation {
    /// RMS difference of g over the bins: sqrt(mean_b (g_b − h_b)²). Both must have the
    /// same bins.
    pub fn rms_difference(&self, other: &PairCorrelation) -> f64 {
        let m = self.g.len().min(other.g.len()).max(1) as f64;
        (self.g.iter().zip(&other.g).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / m).sqrt()
    }
}

/// g(r) of `frames` (wrapped positions) in a periodic box of side `side`, `bins` bins on
/// [0, r_max). Errors when r_max is not below L/2, `bins` is 0, or a position is not finite.
pub fn pair_correlation(frames: &[&Frame], side: f64, r_max: f64, bins: usize) -> Result<PairCorrelation> {
    let space = Periodic::new(side)?;
    if bins == 0 {
        return Err(crate::Error::Shared(shared::Error::invalid("g(r) bins", bins, "must be at least 1")));
    }
    let width = r_max / bins as f64;
    let n = frames.first().map_or(0, |f| f.x.len());
    let mut search = NeighbourSearch::new(space, r_max, n, NeighbourMethod::Auto)?;
    let mut counts = vec![0u64; bins];
    for f in frames {
        for p in search.rebuild(&f.x, &f.y)?.iter() {
            let b = ((p.r2.sqrt() / width) as usize).min(bins - 1);
            counts[b] += 1;
        }
    }
    let pairs_per_frame = 0.5 * n as f64 * (n as f64 - 1.0);
    let area = side * side;
    let mut out = PairCorrelation { r: Vec::new(), g: Vec::new(), counts: counts.clone(), expected: Vec::new() };
    for (b, &c) in counts.iter().enumerate() {
        let (lo, hi) = (b as f64 * width, (b + 1) as f64 * width);
        let expected = frames.len() as f64 * pairs_per_frame * std::f64::consts::PI * (hi * hi - lo * lo) / area;
        out.r.push(0.5 * (lo + hi));
        out.g.push(if expected > 0.0 { c as f64 / expected } else { 0.0 });
        out.expected.push(expected);
    }
    Ok(out)
}

/// Settings of [`compare`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompareOptions {
    /// g(r) range (< L/2).
    pub r_max: f64,
    /// g(r) bins.
    pub bins: usize,
    /// Frames per g(r) window (the window ends at the row's frame).
    pub window: usize,
}

/// Largest g(r) range of [`CompareOptions::for_side`] (length units): the structure of
/// g(r) lies within a few diameters, beyond it g ≈ 1, and the pairs counted grow like
/// N r_max², so a range of 0.45 L would count O(N²) pairs in a large box.
pub const G_R_MAX: f64 = 10.0;

impl CompareOptions {
    /// r_max = min(0.45 L, [`G_R_MAX`]), 30 bins, 5-frame windows.
    pub fn for_side(side: f64) -> Self {
        Self { r_max: (0.45 * side).min(G_R_MAX), bins: 30, window: 5 }
    }
}

/// One kept frame of both rollouts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComparisonRow {
    /// Step.
    pub step: u64,
    /// Time since the start.
    pub time: f64,
    /// MSD of the reference.
    pub msd_reference: f64,
    /// MSD of the model rollout.
    pub msd_model: f64,
    /// (MSD_model − MSD_ref) / MSD_ref (0 at t = 0).
    pub msd_relative_error: f64,
    /// ⟨e(t)·e(0)⟩ of the reference.
    pub orientation_reference: f64,
    /// ⟨e(t)·e(0)⟩ of the model rollout.
    pub orientation_model: f64,
    /// RMS difference of the two g(r) over the window ending here.
    pub g_rms_difference: f64,
    /// RMS over particles of |r̃_model − r̃_ref| (unwrapped).
    pub position_rms: f64,
}

/// The comparison of a model rollout with a reference rollout.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The model's name.
    pub model: String,
    /// One row per frame both rollouts kept (the model's may end early).
    pub rows: Vec<ComparisonRow>,
    /// g(r) of the reference over all its frames.
    pub g_reference: PairCorrelation,
    /// g(r) of the model rollout over the same frames.
    pub g_model: PairCorrelation,
    /// Steps the model rollout ran before it stopped (all requested steps if stable).
    pub stable_steps: u64,
    /// Why it stopped, if it did.
    pub instability: Option<Instability>,
}

impl Comparison {
    /// The last row (the drift at the end of the common time span).
    pub fn last(&self) -> Option<&ComparisonRow> {
        self.rows.last()
    }

    /// CSV of the rows (header line first).
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "step,time,msd_reference,msd_model,msd_relative_error,orientation_reference,orientation_model,\
             g_rms_difference,position_rms\n",
        );
        for r in &self.rows {
            s += &format!(
                "{},{},{},{},{},{},{},{},{}\n",
                r.step,
                r.time,
                r.msd_reference,
                r.msd_model,
                r.msd_relative_error,
                r.orientation_reference,
                r.orientation_model,
                r.g_rms_difference,
                r.position_rms
            );
        }
        s
    }
}

/// Compares `model` with `reference` (two rollouts of the same scene and start, frames at
/// the same steps). Errors when the first frames differ in step or particle count, or the
/// g(r) settings are invalid.
pub fn compare(reference: &Rollout, model: &Rollout, options: &CompareOptions) -> Result<Comparison> {
    let (a, b) = (&reference.trajectory, &model.trajectory);
    let bad = |what: &str| crate::Error::Shared(shared::Error::invalid("rollout comparison", what, "must match"));
    match (a.frames.first(), b.frames.first()) {
        (Some(fa), Some(fb)) if fa.step == fb.step && fa.x.len() == fb.x.len() => {}
        _ => return Err(bad("first frame (step and particle count)")),
    }
    let common = a.frames.iter().zip(&b.frames).take_while(|(fa, fb)| fa.step == fb.step).count();
    let (msd_a, msd_b) = (msd(a), msd(b));
    let (c_a, c_b) = (orientation_autocorrelation(a), orientation_autocorrelation(b));
    let window = options.window.max(1);
    let mut rows = Vec::with_capacity(common);
    for k in 0..common {
        let lo = (k + 1).saturating_sub(window);
        let fa: Vec<&Frame> = a.frames[lo..=k].iter().collect();
        let fb: Vec<&Frame> = b.frames[lo..=k].iter().collect();
        let ga = pair_correlation(&fa, a.side, options.r_max, options.bins)?;
        let gb = pair_correlation(&fb, b.side, options.r_max, options.bins)?;
        let (pa, pb) = (&a.frames[k], &b.frames[k]);
        let n = pa.xu.len().max(1) as f64;
        let pos: f64 = (0..pa.xu.len()).map(|i| (pa.xu[i] - pb.xu[i]).powi(2) + (pa.yu[i] - pb.yu[i]).powi(2)).sum();
        rows.push(ComparisonRow {
            step: pa.step,
            time: a.time(k),
            msd_reference: msd_a[k],
            msd_model: msd_b[k],
            msd_relative_error: if msd_a[k] > 0.0 { (msd_b[k] - msd_a[k]) / msd_a[k] } else { 0.0 },
            orientation_reference: c_a[k],
            orientation_model: c_b[k],
            g_rms_difference: ga.rms_difference(&gb),
            position_rms: (pos / n).sqrt(),
        });
    }
    let fa: Vec<&Frame> = a.frames[..common].iter().collect();
    let fb: Vec<&Frame> = b.frames[..common].iter().collect();
    Ok(Comparison {
        model: model.model.clone(),
        rows,
        g_reference: pair_correlation(&fa, a.side, options.r_max, options.bins)?,
        g_model: pair_correlation(&fb, b.side, options.r_max, options.bins)?,
        stable_steps: model.steps_run,
        instability: model.instability.clone(),
    })
}
