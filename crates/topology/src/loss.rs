//! The topological loss of model.md §6 and its gradient.
//!
//! Per snapshot the raw weights (‖f̂_ij‖ ≥ 0) are min-max normalised,
//! w̃_e = (w_e − a)/(b − a) with a = min w, b = max w, and the persistence diagram of w̃ is
//! computed. With target Betti numbers β0* = 1, β1* = 0 and the lengths l = birth − death
//! of each dimension sorted in decreasing order,
//!
//! ```text
//! L_k = Σ_{r ≤ βk*} (1 − l_{k,r}²) + Σ_{r > βk*} l_{k,r}²,      L_topo = L_0 + L_1
//! ```
//!
//! Lengths below ε (default 1e-4) count as zero (no gradient); the essential H0 bar has
//! length 1 (birth 1, death 0; constant); an essential H1 bar has length equal to its
//! birth weight; no other clipping. Where a dimension has fewer than βk* bars the missing
//! ones have length 0 and add 1 each.
//!
//! # Gradient
//!
//! Each birth and death value is one edge's weight, so with the pairing held fixed
//! ∂l/∂w̃_birth_edge = 1 and ∂l/∂w̃_death_edge = −1, and dL/dl = −2l for the top βk* bars,
//! +2l for the others. Ties in the weights make L only piecewise smooth: the fixed,
//! deterministic tie-breaking of [`crate::persistence()`] selects one consistent
//! subgradient. Through the normalisation, with g = dL/dw̃ and R = b − a,
//!
//! ```text
//! dL/dw_k = g_k / R  +  [k = argmin] Σ_e g_e (w̃_e − 1)/R  −  [k = argmax] Σ_e g_e w̃_e / R
//! ```
//!
//! (argmin / argmax: the lowest edge id attaining the minimum / maximum). If every weight
//! is equal (R = 0, e.g. a single edge) all normalised weights are set to 1 and the
//! gradient with respect to the raw weights is zero: a documented normalisation, not an
//! error.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::persistence::{Diagram, GraphRef, PersistenceOptions, Workspace};

/// Settings of the loss.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LossConfig {
    /// Bars shorter than ε count as zero. Default 1e-4 (model.md §6).
    pub epsilon: f64,
    /// Target β0*. Default 1 (one connected network).
    pub beta0: usize,
    /// Target β1*. Default 0 (no loops).
    pub beta1: usize,
}

impl Default for LossConfig {
    fn default() -> Self {
        Self { epsilon: 1e-4, beta0: 1, beta1: 0 }
    }
}

impl LossConfig {
    /// Checks `0 <= epsilon < 1`.
    pub fn validate(&self) -> Result<()> {
        if !(self.epsilon.is_finite() && (0.0..1.0).contains(&self.epsilon)) {
            return Err(Error::Config {
                key: "epsilon".into(),
                value: self.epsilon.to_string(),
                limit: "must be in [0, 1)".into(),
            });
        }
        Ok(())
    }
}

/// The min-max normalisation of one snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalisation {
    /// Smallest raw weight a (0 for an edgeless graph).
    pub min: f64,
    /// Largest raw weight b.
    pub max: f64,
    /// Lowest edge id with weight a (`None` without edges).
    pub argmin: Option<u32>,
    /// Lowest edge id with weight b.
    pub argmax: Option<u32>,
}

impl Normalisation {
    /// b − a.
    pub fn range(&self) -> f64 {
        self.max - self.min
    }
}

/// Min-max normalises non-negative finite raw weights into `out` (cleared first).
/// Errors name the first NaN, infinite or negative weight.
pub fn normalise(raw: &[f64], out: &mut Vec<f64>) -> Result<Normalisation> {
    out.clear();
    let mut norm = Normalisation { min: 0.0, max: 0.0, argmin: None, argmax: None };
    for (k, &w) in raw.iter().enumerate() {
        if !w.is_finite() {
            return Err(Error::BadWeight { edge: k, value: w, limit: "is not finite" });
        }
        if w < 0.0 {
            return Err(Error::BadWeight { edge: k, value: w, limit: "is negative (raw weights are magnitudes)" });
        }
        if norm.argmin.is_none() || w < norm.min {
            norm.min = w;
            norm.argmin = Some(k as u32);
        }
        if norm.argmax.is_none() || w > norm.max {
            norm.max = w;
            norm.argmax = Some(k as u32);
        }
    }
    let range = norm.range();
    if range > 0.0 {
        // x/x == 1 exactly and (w − a) ≤ (b − a), so the result lies in [0, 1].
        out.extend(raw.iter().map(|&w| (w - norm.min) / range));
    } else {
        out.resize(raw.len(), 1.0);
    }
    Ok(norm)
}

/// One bar's part in the loss.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LossTerm {
    /// Homology dimension.
    pub dim: u32,
    /// Effective length (0 below ε, 1 for essential H0).
    pub length: f64,
    /// True if the bar is among the top βk* of its dimension (term 1 − l²).
    pub target: bool,
    /// dL/dl for this bar (−2l if `target`, else 2l; 0 below ε or for constant bars).
    pub dl: f64,
    /// Edge whose normalised weight is the birth (dl/dw̃ = +1), if any.
    pub birth_edge: Option<u32>,
    /// Edge whose normalised weight is the death (dl/dw̃ = −1), if any.
    pub death_edge: Option<u32>,
}

/// The loss of one snapshot with everything a learning crate needs to back-propagate it.
#[derive(Debug, Clone, PartialEq)]
pub struct TopoLoss {
    /// L_topo = L_0 + L_1.
    pub value: f64,
    /// L_0.
    pub l0: f64,
    /// L_1.
    pub l1: f64,
    /// Every bar of the diagram with its effective length and dL/dl (the paired edges).
    pub terms: Vec<LossTerm>,
    /// dL/dw̃ per edge id (normalised weights).
    pub grad_normalised: Vec<f64>,
    /// dL/dw per edge id (raw weights, through the normalisation).
    pub grad_raw: Vec<f64>,
    /// The normalised weights w̃ per edge id.
    pub weights: Vec<f64>,
    /// The normalisation used.
    pub normalisation: Normalisation,
    /// The diagram of the normalised weights (zero-length bars dropped).
    pub diagram: Diagram,
}

/// The loss of a diagram: (L_0, L_1, terms). Bars are those of `diagram`; zero-length
/// bars, whether present or not, contribute nothing except as missing target bars.
pub fn loss_of_diagram(diagram: &Diagram, config: &LossConfig) -> (f64, f64, Vec<LossTerm>) {
    let mut terms = Vec::with_capacity(diagram.bars.len());
    let mut parts = [0.0; 2];
    for (dim, target) in [(0u32, config.beta0), (1, config.beta1)] {
        let mut bars: Vec<(f64, usize)> = diagram
            .bars
            .iter()
            .enumerate()
            .filter(|(_, b)| b.dim == dim)
            .map(|(k, b)| {
                let l = b.length();
                (if l < config.epsilon { 0.0 } else { l }, k)
            })
            .collect();
        // Decreasing length; equal lengths keep diagram order (deterministic).
        bars.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut sum = 0.0;
        for (r, &(l, k)) in bars.iter().enumerate() {
            let bar = &diagram.bars[k];
            let is_target = r < target;
            sum += if is_target { 1.0 - l * l } else { l * l };
            // The essential H0 bar (birth 1, death 0) is constant: no edge carries it.
            let dl = if bar.birth_edge.is_none() && bar.death_edge.is_none() {
                0.0
            } else if is_target {
                -2.0 * l
            } else {
                2.0 * l
            };
            terms.push(LossTerm {
                dim,
                length: l,
                target: is_target,
                dl,
                birth_edge: bar.birth_edge,
                death_edge: bar.death_edge,
            });
        }
        sum += target.saturating_sub(bars.len()) as f64;
        parts[dim as usize] = sum;
    }
    (parts[0], parts[1], terms)
}

/// dL/dw̃ per edge from the loss terms (`edges` entries).
pub fn gradient_normalised(terms: &[LossTerm], edges: usize) -> Vec<f64> {
    let mut g = vec![0.0; edges];
    for t in terms {
        if t.dl == 0.0 {
            continue;
        }
        if let Some(e) = t.birth_edge {
            g[e as usize] += t.dl;
        }
        if let Some(e) = t.death_edge {
            g[e as usize] -= t.dl;
        }
    }
    g
}

/// dL/dw (raw) from dL/dw̃ through the min-max normalisation (module docs).
pub fn chain_normalisation(norm: &Normalisation, weights: &[f64], grad_normalised: &[f64]) -> Vec<f64> {
    let range = norm.range();
    // `range` is never NaN (normalise rejects non-finite weights); 0 means all equal.
    if range <= 0.0 {
        return vec![0.0; grad_normalised.len()];
    }
    let mut g: Vec<f64> = grad_normalised.iter().map(|&x| x / range).collect();
    let (mut da, mut db) = (0.0, 0.0);
    for (&ge, &we) in grad_normalised.iter().zip(weights) {
        da += ge * (we - 1.0);
        db -= ge * we;
    }
    if let Some(k) = norm.argmin {
        g[k as usize] += da / range;
    }
    if let Some(k) = norm.argmax {
        g[k as usize] += db / range;
    }
    g
}

/// The loss of one snapshot with raw weights `graph.w` (non-negative), and its gradient.
///
/// ```
/// use topology::{GraphRef, LossConfig, topo_loss};
/// // A triangle is filled, so H1 is empty; H0 has the essential bar and two bars that
/// // die at the two strongest edges' normalised weights (1 and 0.5).
/// let (i, j, w) = ([0, 1, 2], [1, 2, 0], [3.0, 2.0, 1.0]);
/// let loss = topo_loss(GraphRef::new(3, &i, &j, &w), &LossConfig::default()).unwrap();
/// assert!((loss.value - 0.25).abs() < 1e-15);  // one H0 bar of length 1 − 0.5
/// ```
pub fn topo_loss(graph: GraphRef<'_>, config: &LossConfig) -> Result<TopoLoss> {
    LossWorkspace::default().loss(graph, config)
}

/// Losses of many snapshots in parallel (rayon); the result does not depend on the thread
/// count. An error names the position of the first failing graph.
pub fn topo_loss_batch(graphs: &[GraphRef<'_>], config: &LossConfig) -> Result<Vec<TopoLoss>> {
    let results: Vec<Result<TopoLoss>> =
        graphs.par_iter().map_init(LossWorkspace::default, |ws, g| ws.loss(*g, config)).collect();
    results
        .into_iter()
        .enumerate()
        .map(|(index, r)| r.map_err(|e| Error::InBatch { index, error: Box::new(e) }))
        .collect()
}

/// Buffers reused across snapshots by the loss (one per thread in a batch).
#[derive(Debug, Default)]
pub struct LossWorkspace {
    persistence: Workspace,
}

impl LossWorkspace {
    /// The loss of one snapshot, reusing this workspace.
    pub fn loss(&mut self, graph: GraphRef<'_>, config: &LossConfig) -> Result<TopoLoss> {
        config.validate()?;
        if graph.i.len() != graph.w.len() || graph.j.len() != graph.w.len() {
            return Err(Error::LengthMismatch { i: graph.i.len(), j: graph.j.len(), w: graph.w.len() });
        }
        let mut weights = Vec::with_capacity(graph.w.len());
        let normalisation = normalise(graph.w, &mut weights)?;
        let g = GraphRef { w: &weights, ..graph };
        let diagram = self.persistence.compute(g, &PersistenceOptions { keep_zero_length: false })?;
        let (l0, l1, terms) = loss_of_diagram(&diagram, config);
        let grad_normalised = gradient_normalised(&terms, weights.len());
        let grad_raw = chain_normalisation(&normalisation, &weights, &grad_normalised);
        Ok(TopoLoss { value: l0 + l1, l0, l1, terms, grad_normalised, grad_raw, weights, normalisation, diagram })
    }
}
