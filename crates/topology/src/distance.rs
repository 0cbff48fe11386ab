//! Distances between persistence diagrams: the bottleneck distance and the p-Wasserstein
//! distance, both with the diagonal, and the optimal matching behind the latter.
//!
//! A diagram is a list of `(birth, death)` points with finite coordinates, in either order
//! (this crate's bars have birth ≥ death, GUDHI's birth ≤ death). Every point may be
//! matched to a point of the other diagram or to its orthogonal projection on the diagonal.
//! With ground metric ‖·‖ (L∞ or L2), the distance of a point to the diagonal is |b − d|/2
//! under L∞ and |b − d|/√2 under L2.
//!
//! * [`bottleneck`]: min over matchings of the largest matched distance (L∞ ground), exact:
//!   a binary search over the candidate values (all point–point and point–diagonal
//!   distances), each tested by a maximum bipartite matching (Hopcroft–Karp).
//! * [`wasserstein`] / [`optimal_matching`]: W_p = (min over matchings of
//!   Σ matched ‖x − y‖^p + Σ unmatched dist(x, Δ)^p)^(1/p), exact: the Hungarian algorithm
//!   (Kuhn–Munkres with potentials, O(n³)) on the (|a| + |b|)² matrix in which a point
//!   faces its own diagonal copy, a diagonal copy faces any other at cost 0, and all other
//!   point–diagonal entries are forbidden.
//!
//! The conventions are GUDHI's (`gudhi.bottleneck_distance(a, b, e=0)` and
//! `gudhi.wasserstein.wasserstein_distance(a, b, order=p, internal_p=inf|2)`); the test
//! `tests/distance.rs` checks agreement to 1e-9 on the fixture written by
//! `tests/reference/distances.py`. Both distances are metrics on diagrams and
//! bottleneck ≤ W_p under the same ground metric. References: D. Cohen-Steiner,
//! H. Edelsbrunner, J. Harer, *Stability of persistence diagrams*, Discrete Comput. Geom.
//! 37 (2007); M. Kerber, D. Morozov, A. Nigmetov, *Geometry helps to compare persistence
//! diagrams*, ACM J. Exp. Algorithmics 22 (2017).
//!
//! Ties: the Hungarian algorithm takes rows in order (a's points, then b's diagonal
//! copies) and, among equally cheap columns, the first (b's points, then a's diagonal
//! copies), so the matching is a deterministic function of the input order.

/// The ground metric on the plane of (birth, death) points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Ground {
    /// max(|Δb|, |Δd|); distance to the diagonal |b − d|/2 (GUDHI `internal_p = inf`).
    LInf,
    /// √(Δb² + Δd²); distance to the diagonal |b − d|/√2 (GUDHI `internal_p = 2`).
    L2,
}

impl Ground {
    /// The distance between two points.
    pub fn dist(self, p: (f64, f64), q: (f64, f64)) -> f64 {
        let (db, dd) = ((p.0 - q.0).abs(), (p.1 - q.1).abs());
        match self {
            Ground::LInf => db.max(dd),
            Ground::L2 => db.hypot(dd),
        }
    }

    /// The distance from a point to the diagonal (to its orthogonal projection on it).
    pub fn to_diagonal(self, p: (f64, f64)) -> f64 {
        let l = (p.0 - p.1).abs();
        match self {
            Ground::LInf => l / 2.0,
            Ground::L2 => l / std::f64::consts::SQRT_2,
        }
    }

    /// `dist(p, q)^order`, squared directly (no square root) for L2 with order 2.
    fn dist_pow(self, p: (f64, f64), q: (f64, f64), order: f64) -> f64 {
        if self == Ground::L2 && order == 2.0 {
            let (db, dd) = (p.0 - q.0, p.1 - q.1);
            db * db + dd * dd
        } else {
            pow(self.dist(p, q), order)
        }
    }

    /// `to_diagonal(p)^order`, as (b − d)²/2 for L2 with order 2.
    fn diagonal_pow(self, p: (f64, f64), order: f64) -> f64 {
        if self == Ground::L2 && order == 2.0 {
            let l = p.0 - p.1;
            l * l / 2.0
        } else {
            pow(self.to_diagonal(p), order)
        }
    }
}

fn pow(x: f64, order: f64) -> f64 {
    if order == 1.0 { x } else { x.powf(order) }
}

fn check_points(name: &str, points: &[(f64, f64)]) {
    for (k, p) in points.iter().enumerate() {
        assert!(p.0.is_finite() && p.1.is_finite(), "diagram {name}: point {k} = {p:?} is not finite");
    }
}

fn check_order(order: f64) {
    assert!(order.is_finite() && order >= 1.0, "Wasserstein order must be finite and >= 1, got {order}");
}

/// The exact bottleneck distance between diagrams `a` and `b` with the L∞ ground metric and
/// the diagonal (GUDHI's `bottleneck_distance(a, b, e=0)`); 0 for two empty diagrams.
///
/// # Panics
/// If a coordinate is not finite.
pub fn bottleneck(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    check_points("a", a);
    check_points("b", b);
    let g = Ground::LInf;
    // Points on the diagonal go to the diagonal at no cost: only the others need a match.
    let a: Vec<(f64, f64)> = a.iter().copied().filter(|p| p.0 != p.1).collect();
    let b: Vec<(f64, f64)> = b.iter().copied().filter(|p| p.0 != p.1).collect();
    if a.is_empty() && b.is_empty() {
        return 0.0;
    }
    let da: Vec<f64> = a.iter().map(|&p| g.to_diagonal(p)).collect();
    let db: Vec<f64> = b.iter().map(|&p| g.to_diagonal(p)).collect();
    let (na, nb) = (a.len(), b.len());
    let cross: Vec<f64> = a.iter().flat_map(|&p| b.iter().map(move |&q| g.dist(p, q))).collect();
    // Every point to the diagonal is a valid matching: the answer is at most the largest
    // distance to the diagonal, so larger candidates are never needed.
    let upper = da.iter().chain(&db).copied().fold(0.0, f64::max);
    let mut cands: Vec<f64> = cross.iter().copied().filter(|&c| c <= upper).collect();
    cands.extend_from_slice(&da);
    cands.extend_from_slice(&db);
    cands.sort_by(f64::total_cmp);
    cands.dedup();
    let mut hk = HopcroftKarp::default();
    // Left: a's points (0..na), then b's diagonal copies (na..na+nb). Right: b's points
    // (0..nb), then a's diagonal copies (nb..nb+na).
    let feasible = |d: f64, hk: &mut HopcroftKarp| {
        hk.adj.clear();
        hk.start.clear();
        hk.start.push(0);
        for i in 0..na {
            for j in 0..nb {
                if cross[i * nb + j] <= d {
                    hk.adj.push(j as u32);
                }
            }
            if da[i] <= d {
                hk.adj.push((nb + i) as u32);
            }
            hk.start.push(hk.adj.len() as u32);
        }
        for j in 0..nb {
            if db[j] <= d {
                hk.adj.push(j as u32);
            }
            hk.adj.extend((nb..nb + na).map(|r| r as u32));
            hk.start.push(hk.adj.len() as u32);
        }
        hk.max_matching(na + nb) == na + nb
    };
    let (mut lo, mut hi) = (0, cands.len() - 1);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if feasible(cands[mid], &mut hk) { hi = mid } else { lo = mid + 1 }
    }
    cands[lo]
}

/// Hopcroft–Karp maximum matching on a bipartite graph with `n` left and `n` right
/// vertices, adjacency in compressed rows.
#[derive(Default)]
struct HopcroftKarp {
    start: Vec<u32>,
    adj: Vec<u32>,
    match_l: Vec<u32>,
    match_r: Vec<u32>,
    dist: Vec<u32>,
    queue: Vec<u32>,
    next: Vec<u32>,
}

const FREE: u32 = u32::MAX;

impl HopcroftKarp {
    fn max_matching(&mut self, n: usize) -> usize {
        self.match_l.clear();
        self.match_l.resize(n, FREE);
        self.match_r.clear();
        self.match_r.resize(n, FREE);
        self.dist.resize(n, 0);
        self.next.resize(n, 0);
        let mut size = 0;
        while self.bfs(n) {
            for l in 0..n {
                self.next[l] = self.start[l];
            }
            for l in 0..n {
                if self.match_l[l] == FREE && self.dfs(l) {
                    size += 1;
                }
            }
        }
        size
    }

    /// Layers from the free left vertices; true if a free right vertex is reachable.
    fn bfs(&mut self, n: usize) -> bool {
        self.queue.clear();
        for l in 0..n {
            if self.match_l[l] == FREE {
                self.dist[l] = 0;
                self.queue.push(l as u32);
            } else {
                self.dist[l] = FREE;
            }
        }
        let mut found = false;
        let mut head = 0;
        while head < self.queue.len() {
            let l = self.queue[head] as usize;
            head += 1;
            for k in self.start[l]..self.start[l + 1] {
                let r = self.adj[k as usize] as usize;
                let m = self.match_r[r];
                if m == FREE {
                    found = true;
                } else if self.dist[m as usize] == FREE {
                    self.dist[m as usize] = self.dist[l] + 1;
                    self.queue.push(m);
                }
            }
        }
        found
    }

    /// An augmenting path along the layers from left vertex `l` (iterative DFS).
    fn dfs(&mut self, root: usize) -> bool {
        let mut stack: Vec<usize> = vec![root];
        while let Some(&l) = stack.last() {
            let mut advanced = false;
            while self.next[l] < self.start[l + 1] {
                let r = self.adj[self.next[l] as usize] as usize;
                let m = self.match_r[r];
                if m == FREE {
                    // Augment along the stack: each left vertex takes the right vertex its
                    // cursor points at.
                    for &u in stack.iter().rev() {
                        let r = self.adj[self.next[u] as usize] as usize;
                        self.match_r[r] = u as u32;
                        self.match_l[u] = r as u32;
                    }
                    return true;
                }
                if self.dist[m as usize] == self.dist[l] + 1 {
                    stack.push(m as usize);
                    advanced = true;
                    break;
                }
                self.next[l] += 1;
            }
            if !advanced {
                self.dist[l] = FREE;
                stack.pop();
                if let Some(&p) = stack.last() {
                    self.next[p] += 1;
                }
            }
        }
        false
    }
}

/// An optimal matching between two diagrams.
#[derive(Debug, Clone, PartialEq)]
pub struct Matching {
    /// Σ matched ground^order + Σ unmatched dist-to-diagonal^order, i.e. W_order^order.
    pub cost: f64,
    /// Every point of `a` and of `b` exactly once: `(Some(i), Some(j))` matched,
    /// `(Some(i), None)` a's point i to the diagonal, `(None, Some(j))` b's point j to the
    /// diagonal. a's points come first, in index order, then b's unmatched points in index
    /// order.
    pub pairs: Vec<(Option<usize>, Option<usize>)>,
}

/// An optimal matching for the p-Wasserstein distance (`order` = p ≥ 1) with the given
/// ground metric, by the Hungarian algorithm on the augmented (|a| + |b|)² cost matrix.
///
/// # Panics
/// If a coordinate is not finite or `order` is not a finite number ≥ 1.
pub fn optimal_matching(a: &[(f64, f64)], b: &[(f64, f64)], order: f64, ground: Ground) -> Matching {
    check_points("a", a);
    check_points("b", b);
    check_order(order);
    let (na, nb) = (a.len(), b.len());
    let n = na + nb;
    // Rows: a's points, then b's diagonal copies. Columns: b's points, then a's diagonal
    // copies.
    let mut cost = vec![f64::INFINITY; n * n];
    for i in 0..na {
        for j in 0..nb {
            cost[i * n + j] = ground.dist_pow(a[i], b[j], order);
        }
        cost[i * n + nb + i] = ground.diagonal_pow(a[i], order);
    }
    for j in 0..nb {
        let row = (na + j) * n;
        cost[row + j] = ground.diagonal_pow(b[j], order);
        cost[row + nb..row + n].fill(0.0);
    }
    let col_of_row = hungarian(&cost, n);
    let mut pairs = Vec::with_capacity(n);
    let mut total = 0.0;
    for i in 0..na {
        let c = col_of_row[i];
        total += cost[i * n + c];
        pairs.push((Some(i), (c < nb).then_some(c)));
    }
    for j in 0..nb {
        let c = col_of_row[na + j];
        if c < nb {
            debug_assert_eq!(c, j, "a diagonal copy can only take its own point");
            total += cost[(na + j) * n + c];
            pairs.push((None, Some(j)));
        }
    }
    Matching { cost: total, pairs }
}

/// The exact p-Wasserstein distance (`order` = p ≥ 1) between diagrams `a` and `b` with
/// the diagonal: `optimal_matching(a, b, order, ground).cost^(1/order)` (GUDHI's
/// `wasserstein_distance(a, b, order=p, internal_p=inf|2)`).
///
/// # Panics
/// As [`optimal_matching`].
pub fn wasserstein(a: &[(f64, f64)], b: &[(f64, f64)], order: f64, ground: Ground) -> f64 {
    let c = optimal_matching(a, b, order, ground).cost;
    if order == 1.0 { c } else { c.powf(1.0 / order) }
}

/// Minimum-cost perfect assignment of an n × n matrix (row-major, entries ≥ 0 or +∞, some
/// finite perfect assignment existing): the column of each row. Kuhn–Munkres with row and
/// column potentials, one shortest augmenting path per row (O(n³)).
fn hungarian(cost: &[f64], n: usize) -> Vec<usize> {
    const NIL: usize = usize::MAX;
    // Index 0 of the columns is a virtual column; columns 1..=n are the matrix's.
    let mut u = vec![0.0f64; n + 1];
    let mut v = vec![0.0f64; n + 1];
    let mut row_of_col = vec![NIL; n + 1];
    let mut way = vec![0usize; n + 1];
    let mut minv = vec![f64::INFINITY; n + 1];
    let mut used = vec![false; n + 1];
    for i in 0..n {
        row_of_col[0] = i;
        let mut j0 = 0;
        minv.fill(f64::INFINITY);
        used.fill(false);
        loop {
            used[j0] = true;
            let i0 = row_of_col[j0];
            let row = &cost[i0 * n..(i0 + 1) * n];
            let mut delta = f64::INFINITY;
            let mut j1 = NIL;
            for j in 1..=n {
                if !used[j] {
                    let cur = row[j - 1] - u[i0 + 1] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            debug_assert!(j1 != NIL, "no finite assignment");
            for j in 0..=n {
                if used[j] {
                    u[row_of_col[j] + 1] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if row_of_col[j0] == NIL {
                break;
            }
        }
        // Augment along the path back to the virtual column.
        loop {
            let j1 = way[j0];
            row_of_col[j0] = row_of_col[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut col_of_row = vec![NIL; n];
    for j in 1..=n {
        col_of_row[row_of_col[j]] = j - 1;
    }
    col_of_row
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_cases() {
        assert_eq!(bottleneck(&[], &[]), 0.0);
        assert_eq!(bottleneck(&[(1.0, 0.6)], &[]), 0.2);
        assert_eq!(bottleneck(&[(0.6, 1.0)], &[]), 0.2);
        assert_eq!(bottleneck(&[(1.0, 0.0)], &[(0.9, 0.0)]), 1.0 - 0.9);
        assert_eq!(bottleneck(&[(1.0, 0.0), (0.5, 0.4)], &[(1.0, 0.3)]), 0.3);
        assert_eq!(bottleneck(&[(0.5, 0.5)], &[(0.2, 0.2)]), 0.0);
        let w = wasserstein(&[(1.0, 0.0), (0.5, 0.4)], &[(1.0, 0.3)], 1.0, Ground::LInf);
        assert!((w - (0.3 + 0.05)).abs() < 1e-15, "{w}");
        let m = optimal_matching(&[(1.0, 0.0), (0.5, 0.4)], &[(1.0, 0.3)], 2.0, Ground::L2);
        assert_eq!(m.pairs, vec![(Some(0), Some(0)), (Some(1), None)]);
        assert!((m.cost - (0.09 + 0.005)).abs() < 1e-15, "{}", m.cost);
        // (1, 0) against (0, 1): both to the diagonal (0.5 each) beats the direct match (1).
        let m = optimal_matching(&[(1.0, 0.0)], &[(0.0, 1.0)], 1.0, Ground::LInf);
        assert_eq!(m.pairs, vec![(Some(0), None), (None, Some(0))]);
        assert_eq!(m.cost, 1.0);
        assert_eq!(bottleneck(&[(1.0, 0.0)], &[(0.0, 1.0)]), 0.5);
        let m = optimal_matching(&[], &[], 1.0, Ground::L2);
        assert_eq!((m.cost, m.pairs.len()), (0.0, 0));
    }
}
