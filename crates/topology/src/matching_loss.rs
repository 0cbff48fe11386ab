//! The "match" topological loss: the squared 2-Wasserstein distance (Euclidean ground
//! metric) between a predicted diagram and a true one, per dimension, summed, and its
//! gradient with respect to the predicted graph's edge weights.
//!
//! With predicted bars (b, d) and true bars (b*, d*),
//!
//! ```text
//! L = Σ_matched (b − b*)² + (d − d*)²  +  Σ_{pred to Δ} (b − d)²/2  +  Σ_{true to Δ} (b* − d*)²/2
//! ```
//!
//! summed over both dimensions (`h0 + h1 = value`). Essential bars take part with death 0.
//!
//! * **H0**: every H0 bar is born at 1, so the predicted and true bars are both sorted by
//!   death, decreasing, and the k-th is matched to the k-th; the surplus bars of the longer
//!   list go to the diagonal. (This is the order-preserving matching of the deaths, not
//!   necessarily the cost-minimising one when the counts differ.) Pass diagrams computed
//!   with zero-length H0 bars kept: then every connected network has N − 1 finite H0 bars,
//!   and a bar that shrinks to length 0 does not shift the pairing of all those after it.
//! * **H1**: the optimal matching of [`crate::distance::optimal_matching`] with order 2 and
//!   [`Ground::L2`], so `h1` is W2² of the two H1 diagrams (GUDHI's `wasserstein_distance`
//!   with `order=2, internal_p=2`, squared).
//!
//! The gradient ([`match_gradient`]) holds the matching fixed: each birth and death is the
//! weight of one edge (`birth_edge`, `death_edge`; `None` is a constant: H0 births at 1,
//! essential deaths at 0), with ∂L/∂b = 2(b − b*) and ∂L/∂d = 2(d − d*) for a matched bar,
//! ∂L/∂b = (b − d) and ∂L/∂d = −(b − d) for a bar sent to the diagonal. The loss and
//! gradient are exactly zero when the predicted diagram equals the true one. The true
//! diagram is a constant. Ties in the weights or in the matching make L only piecewise
//! smooth; the fixed tie-breaking (stable sorts, the Hungarian algorithm's order) picks one
//! consistent subgradient.
//!
//! References: D. Cohen-Steiner, H. Edelsbrunner, J. Harer, *Stability of persistence
//! diagrams*, Discrete Comput. Geom. 37 (2007); M. Kerber, D. Morozov, A. Nigmetov,
//! *Geometry helps to compare persistence diagrams*, ACM J. Exp. Algorithmics 22 (2017).

use crate::distance::{Ground, optimal_matching};
use crate::persistence::{Bar, Diagram};

/// One predicted bar's part in the loss.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchTerm {
    /// Homology dimension, 0 or 1.
    pub dim: u32,
    /// The edge whose weight is `birth` (`None`: a constant).
    pub birth_edge: Option<u32>,
    /// The edge whose weight is `death` (`None`: a constant).
    pub death_edge: Option<u32>,
    /// Birth b of the predicted bar.
    pub birth: f64,
    /// Death d of the predicted bar.
    pub death: f64,
    /// The true (b*, d*) it is matched to; `None`: matched to the diagonal.
    pub target: Option<(f64, f64)>,
}

impl MatchTerm {
    /// (∂L/∂b, ∂L/∂d) with the matching held fixed.
    pub fn gradient(&self) -> (f64, f64) {
        match self.target {
            Some((tb, td)) => (2.0 * (self.birth - tb), 2.0 * (self.death - td)),
            None => {
                let l = self.birth - self.death;
                (l, -l)
            }
        }
    }
}

/// The loss of one predicted diagram against a true one.
#[derive(Debug, Clone, PartialEq)]
pub struct MatchLoss {
    /// `h0 + h1`.
    pub value: f64,
    /// The H0 part (matching by sorted deaths).
    pub h0: f64,
    /// The H1 part (W2² with the Euclidean ground metric).
    pub h1: f64,
    /// One term per predicted bar, in the order of `pred.bars`.
    pub terms: Vec<MatchTerm>,
}

fn term(bar: &Bar, target: Option<(f64, f64)>) -> MatchTerm {
    MatchTerm {
        dim: bar.dim,
        birth_edge: bar.birth_edge,
        death_edge: bar.death_edge,
        birth: bar.birth,
        death: bar.death,
        target,
    }
}

fn to_diagonal(b: f64, d: f64) -> f64 {
    let l = b - d;
    l * l / 2.0
}

fn matched(b: f64, d: f64, tb: f64, td: f64) -> f64 {
    let (x, y) = (b - tb, d - td);
    x * x + y * y
}

/// The match loss of `pred` against `truth` (see the module documentation).
///
/// # Panics
/// If a bar's birth or death is not finite.
pub fn match_loss(pred: &Diagram, truth: &Diagram) -> MatchLoss {
    let mut targets: Vec<Option<(f64, f64)>> = vec![None; pred.bars.len()];

    // H0: both lists by death, decreasing (stable: ties keep the diagram's order).
    let by_death = |d: &Diagram| {
        let mut idx: Vec<usize> = (0..d.bars.len()).filter(|&k| d.bars[k].dim == 0).collect();
        idx.sort_by(|&x, &y| d.bars[y].death.total_cmp(&d.bars[x].death));
        idx
    };
    let (p0, t0) = (by_death(pred), by_death(truth));
    let mut h0 = 0.0;
    for k in 0..p0.len().max(t0.len()) {
        match (p0.get(k), t0.get(k)) {
            (Some(&p), Some(&t)) => {
                let (pb, tb) = (&pred.bars[p], &truth.bars[t]);
                h0 += matched(pb.birth, pb.death, tb.birth, tb.death);
                targets[p] = Some((tb.birth, tb.death));
            }
            (Some(&p), None) => h0 += to_diagonal(pred.bars[p].birth, pred.bars[p].death),
            (None, Some(&t)) => h0 += to_diagonal(truth.bars[t].birth, truth.bars[t].death),
            (None, None) => unreachable!(),
        }
    }

    // H1: the optimal W2 matching, Euclidean ground metric.
    let idx1 = |d: &Diagram| (0..d.bars.len()).filter(|&k| d.bars[k].dim == 1).collect::<Vec<_>>();
    let (p1, t1) = (idx1(pred), idx1(truth));
    let points =
        |d: &Diagram, idx: &[usize]| idx.iter().map(|&k| (d.bars[k].birth, d.bars[k].death)).collect::<Vec<_>>();
    let (pp, tp) = (points(pred, &p1), points(truth, &t1));
    let m = optimal_matching(&pp, &tp, 2.0, Ground::L2);
    for &(i, j) in &m.pairs {
        if let (Some(i), Some(j)) = (i, j) {
            targets[p1[i]] = Some(tp[j]);
        }
    }
    let h1 = m.cost;

    let terms = pred.bars.iter().zip(targets).map(|(b, t)| term(b, t)).collect();
    MatchLoss { value: h0 + h1, h0, h1, terms }
}

/// dL/dw per edge id (`edges` entries) with the matching held fixed: each term's ∂L/∂b
/// added at its birth edge and ∂L/∂d at its death edge (`None` edges skipped).
///
/// # Panics
/// If a term names an edge id ≥ `edges`.
pub fn match_gradient(terms: &[MatchTerm], edges: usize) -> Vec<f64> {
    let mut g = vec![0.0; edges];
    for t in terms {
        let (gb, gd) = t.gradient();
        for (edge, v) in [(t.birth_edge, gb), (t.death_edge, gd)] {
            if let Some(e) = edge {
                let e = e as usize;
                assert!(e < edges, "term names edge {e}, but the graph has {edges} edges");
                g[e] += v;
            }
        }
    }
    g
}
