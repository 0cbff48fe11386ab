//! The points of the speed–accuracy charts ([`ParetoPoint`]), their (family, error)
//! groups, and the Pareto front of each group on each cost axis.

use serde::Serialize;

/// One point of a speed–accuracy chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParetoPoint {
    /// Knob family (one chart per family and error).
    pub family: String,
    /// The knob(s) varied, e.g. "nodes x precision".
    pub knob: String,
    /// The knob's value, e.g. "64 f32".
    pub value: String,
    /// Wall time on this machine (seconds).
    pub cost_seconds: f64,
    /// Machine-independent cost.
    pub cost_ops: f64,
    /// What `cost_ops` counts.
    pub cost_ops_name: String,
    /// The error (non-finite when the run failed).
    pub error: f64,
    /// What `error` measures.
    pub error_name: String,
    /// On the Pareto front of (cost_seconds, error) within its family and error.
    pub front_seconds: bool,
    /// On the Pareto front of (cost_ops, error).
    pub front_ops: bool,
    /// Anything a reader needs (e.g. why a run failed).
    pub note: String,
}

impl ParetoPoint {
    /// A point with the fronts not yet marked and no note.
    pub fn new(
        family: &str,
        knob: &str,
        value: impl Into<String>,
        cost: (f64, f64, &str),
        error: f64,
        error_name: &str,
    ) -> Self {
        Self {
            family: family.into(),
            knob: knob.into(),
            value: value.into(),
            cost_seconds: cost.0,
            cost_ops: cost.1,
            cost_ops_name: cost.2.into(),
            error,
            error_name: error_name.into(),
            front_seconds: false,
            front_ops: false,
            note: String::new(),
        }
    }

    /// The same point with `note`.
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.note = note.into();
        self
    }
}

/// Errors within this relative difference count as equal when marking the front, so
/// that a point as accurate as another to 1 % at a lower cost dominates it (f32 against
/// f64 at the same resolution, whose errors agree to 3–4 digits on Taylor–Green).
pub const ERROR_TOLERANCE: f64 = 0.01;

/// Indices on the Pareto front of `(cost, error)`: points with finite cost and error that
/// no other point dominates. b dominates a when b costs no more and its error is no larger
/// (within [`ERROR_TOLERANCE`]), and b is cheaper or clearly (beyond the tolerance) more
/// accurate; among exact duplicates the first is kept.
pub fn front(points: &[(f64, f64)]) -> Vec<usize> {
    let ok = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let dominates = |b: (f64, f64), a: (f64, f64)| {
        let no_worse = b.1 <= a.1 * (1.0 + ERROR_TOLERANCE);
        let better = b.1 < a.1 * (1.0 - ERROR_TOLERANCE);
        b.0 <= a.0 && no_worse && (b.0 < a.0 || better)
    };
    (0..points.len())
        .filter(|&k| {
            let a = points[k];
            ok(&a)
                && !points.iter().enumerate().any(|(m, &b)| ok(&b) && m != k && (dominates(b, a) || (m < k && b == a)))
        })
        .collect()
}

/// Marks both fronts within every (family, error_name) group.
pub fn mark_fronts(points: &mut [ParetoPoint]) {
    for (family, error) in groups(points) {
        let idx: Vec<usize> =
            (0..points.len()).filter(|&k| points[k].family == family && points[k].error_name == error).collect();
        let secs: Vec<(f64, f64)> = idx.iter().map(|&k| (points[k].cost_seconds, points[k].error)).collect();
        let ops: Vec<(f64, f64)> = idx.iter().map(|&k| (points[k].cost_ops, points[k].error)).collect();
        for &k in &idx {
            points[k].front_seconds = false;
            points[k].front_ops = false;
        }
        for f in front(&secs) {
            points[idx[f]].front_seconds = true;
        }
        for f in front(&ops) {
            points[idx[f]].front_ops = true;
        }
    }
}

/// The (family, error_name) groups in first-seen order.
pub fn groups(points: &[ParetoPoint]) -> Vec<(String, String)> {
    let mut g: Vec<(String, String)> = Vec::new();
    for p in points {
        let key = (p.family.clone(), p.error_name.clone());
        if !g.contains(&key) {
            g.push(key);
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_keeps_only_undominated_finite_points() {
        let pts = [(1.0, 5.0), (2.0, 3.0), (3.0, 3.0), (4.0, 1.0), (2.5, f64::NAN), (0.5, 9.0), (5.0, 1.0)];
        assert_eq!(front(&pts), vec![0, 1, 3, 5]);
        // Within 1 %: the cheaper point dominates the slightly more accurate one.
        assert_eq!(front(&[(1.0, 1.0), (2.0, 0.995), (3.0, 0.9)]), vec![0, 2]);
        assert_eq!(front(&[(1.0, 1.0), (1.0, 1.0)]), vec![0]);
        assert!(front(&[]).is_empty());
        assert_eq!(crate::pareto::slug("lattice (Taylor-Green)"), "lattice_taylor_green");
    }

    #[test]
    fn fronts_are_marked_per_family_and_error() {
        let mut p = vec![
            ParetoPoint::new("a", "k", "1", (1.0, 10.0, "ops"), 1.0, "e"),
            ParetoPoint::new("a", "k", "2", (2.0, 5.0, "ops"), 2.0, "e"),
            ParetoPoint::new("b", "k", "1", (9.0, 9.0, "ops"), 9.0, "e"),
        ];
        mark_fronts(&mut p);
        assert!(p[0].front_seconds && !p[1].front_seconds && p[2].front_seconds);
        assert!(p[0].front_ops && p[1].front_ops, "{p:?}");
        assert_eq!(crate::pareto::points_csv(&p).lines().count(), 4);
    }
}
