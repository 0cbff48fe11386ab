//! Laplacian and adjacency eigenvalues: faer's dense self-adjoint decomposition for
//! small graphs, and for large ones a Lanczos iteration written here on the graph's
//! compressed rows (matrix-free), with full reorthogonalisation and explicit restarts.
//!
//! The iteration finds the largest eigenvalue, so each problem is shifted to put the
//! wanted eigenvalue on top, and the known eigenvector of the trivial eigenvalue is
//! projected out of the operator:
//!
//! * algebraic connectivity λ₂(L), L = D − A: largest of P(cI − L)P with c = 2·d_max
//!   (Gershgorin: spec L ⊂ [0, 2d_max]) and P the projector orthogonal to 𝟙;
//! * normalised gap λ₂(ℒ), ℒ = I − D^-½AD^-½: largest of P(2I − ℒ)P = P(I + D^-½AD^-½)P
//!   (spec ℒ ⊂ [0, 2]) with P orthogonal to D^½𝟙;
//! * λ_max(A) (for Katz's α): largest of A + d_max·I (spec ⊂ [0, 2d_max], so a
//!   bipartite graph's −λ_max cannot tie in magnitude).
//!
//! Lanczos stops when the Ritz residual ‖Op u − θu‖ = β_k|s_k| is below 10⁻¹¹ of the
//! spectrum's width; some eigenvalue then lies within that distance of θ (Kahan), and
//! the Ritz value approaches the top one from below. The projected matrix (at most
//! 96 vectors square) is decomposed by faer's dense self-adjoint solver. When the
//! basis is full the iteration restarts thick: it keeps the third of the Ritz vectors
//! with the largest values (and the residual direction), so the wanted eigenvalue's
//! close neighbours, which slow Lanczos down on these graphs (λ₂ of a random geometric
//! graph's Laplacian sits in a cluster of small eigenvalues), are not rebuilt from
//! scratch. faer 0.24's Krylov–Schur solver gave the same values but took 50–150 ms
//! per problem at N = 1,000 (mean degree 28), ten times this iteration.
//!
//! Both paths are called only on connected graphs with n ≥ 2 (the callers return 0 for
//! a disconnected graph, as NetworkX's `algebraic_connectivity` does).

use faer::{Mat, Side};
use shared::rng::{GOLDEN_GAMMA, SplitMix64};

use crate::error::{Error, Result};
use crate::graph::Graph;

/// Largest n for which [`Solver::Auto`] uses the dense decomposition.
pub const DENSE_MAX: usize = 200;

/// Restart limit of the Lanczos iteration.
const MAX_RESTARTS: usize = 200;

/// Largest Krylov basis before a thick restart (memory: this many vectors).
const MAX_BASIS: usize = 96;

/// Lanczos steps between convergence checks (each decomposes the projected matrix).
const CHECK_EVERY: usize = 16;

/// Which eigen-solver to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Solver {
    /// Dense for n ≤ [`DENSE_MAX`], sparse above.
    #[default]
    Auto,
    /// Dense self-adjoint decomposition (O(n³)).
    Dense,
    /// Matrix-free Krylov–Schur.
    Sparse,
}

/// Which matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Laplacian,
    Normalized { weighted: bool },
    Adjacency,
}

/// y = op(x) for one of the shifted operators above.
#[derive(Debug)]
struct GraphOp<'a> {
    g: &'a Graph,
    kind: Kind,
    shift: f64,
    /// D^-½ (normalised) per node.
    dinv: Vec<f64>,
    /// Unit vector projected out, if any.
    deflate: Option<Vec<f64>>,
}

impl GraphOp<'_> {
    fn project(&self, x: &mut [f64]) {
        if let Some(u) = &self.deflate {
            let d: f64 = u.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
            x.iter_mut().zip(u).for_each(|(xi, ui)| *xi -= d * ui);
        }
    }

    fn apply_vec(&self, x: &[f64], y: &mut [f64]) {
        let g = self.g;
        let w = g.weights();
        for v in 0..g.node_count() {
            let nb = g.neighbours(v);
            y[v] = match self.kind {
                Kind::Laplacian => {
                    let s: f64 = nb.iter().map(|&u| x[u as usize]).sum();
                    (self.shift - nb.len() as f64) * x[v] + s
                }
                Kind::Adjacency => self.shift * x[v] + nb.iter().map(|&u| x[u as usize]).sum::<f64>(),
                Kind::Normalized { weighted } => {
                    let s: f64 = if weighted {
                        nb.iter()
                            .zip(g.neighbour_edges(v))
                            .map(|(&u, &e)| w[e as usize] * self.dinv[u as usize] * x[u as usize])
                            .sum()
                    } else {
                        nb.iter().map(|&u| self.dinv[u as usize] * x[u as usize]).sum()
                    };
                    x[v] + self.dinv[v] * s
                }
            };
        }
    }
}

/// Weighted (or unit) degree and D^-½ with the NetworkX convention 0 for degree 0.
fn inv_sqrt_degrees(g: &Graph, weighted: bool) -> (Vec<f64>, Vec<f64>) {
    let d: Vec<f64> =
        (0..g.node_count()).map(|v| if weighted { g.neighbour_weights(v).sum() } else { g.degree(v) as f64 }).collect();
    let dinv = d.iter().map(|&x| if x > 0.0 { 1.0 / x.sqrt() } else { 0.0 }).collect();
    (d, dinv)
}

/// A deterministic start vector with no special structure: SplitMix64 seeded with its
/// own increment, each output z mapped to (z >> 11) / 2⁵² − 1 ∈ [−1, 1).
fn start_vector(n: usize) -> Vec<f64> {
    let mut rng = SplitMix64::new(GOLDEN_GAMMA);
    (0..n).map(|_| (rng.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0).collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Largest eigenvalue of `op`, whose spectrum lies in [0, `scale`], by Lanczos with
/// full reorthogonalisation (classical Gram–Schmidt, twice) and thick restarts: when the
/// basis reaches [`MAX_BASIS`] vectors, the third of the Ritz vectors with the largest
/// Ritz values and the residual direction become the start of the next basis.
fn largest_sparse(op: &GraphOp<'_>, scale: f64, what: &'static str) -> Result<f64> {
    largest_sparse_with(op, scale, what, MAX_BASIS)
}

/// Eigen-decomposition of the leading `size` × `size` block of the `m` × `m` row-major
/// symmetric matrix `h`: eigenvalues ascending, eigenvectors as columns.
fn small_eigen(h: &[f64], m: usize, size: usize, what: &'static str) -> Result<(Vec<f64>, Mat<f64>)> {
    let block = Mat::<f64>::from_fn(size, size, |i, j| h[i * m + j]);
    let eig = block.self_adjoint_eigen(Side::Lower).map_err(|_| Error::DenseEigen { what, nodes: size })?;
    let values = (0..size).map(|i| eig.S().column_vector()[i]).collect();
    Ok((values, eig.U().to_owned()))
}

fn largest_sparse_with(op: &GraphOp<'_>, scale: f64, what: &'static str, max_basis: usize) -> Result<f64> {
    let n = op.g.node_count();
    let m = n.min(max_basis).max(2);
    let keep = (m / 3).max(1);
    let tol = scale * 1e-11;
    // Basis vectors (rows of n) and the projected matrix H = VᵀOpV (m × m, symmetric).
    let mut v = vec![0.0; m * n];
    let mut h = vec![0.0; m * m];
    let mut start = start_vector(n);
    op.project(&mut start);
    let norm = dot(&start, &start).sqrt();
    v[..n].iter_mut().zip(&start).for_each(|(q, s)| *q = s / norm);
    let (mut w, mut x) = (vec![0.0; n], vec![0.0; n]);
    // Vectors 0..first hold Ritz vectors of the last cycle (0 at the start).
    let mut first = 0;
    for _ in 0..MAX_RESTARTS {
        let mut restart = None;
        for j in first..m {
            x.copy_from_slice(&v[j * n..(j + 1) * n]);
            op.project(&mut x);
            op.apply_vec(&x, &mut w);
            op.project(&mut w);
            // Column j of H from the Gram–Schmidt coefficients (both passes).
            (0..=j).for_each(|i| h[i * m + j] = 0.0);
            for _pass in 0..2 {
                for i in 0..=j {
                    let q = &v[i * n..(i + 1) * n];
                    let c = dot(q, &w);
                    h[i * m + j] += c;
                    w.iter_mut().zip(q).for_each(|(wv, qv)| *wv -= c * qv);
                }
            }
            (0..j).for_each(|i| h[j * m + i] = h[i * m + j]);
            let b = dot(&w, &w).sqrt();
            let size = j + 1;
            let last = size == m || b <= 1e-3 * tol;
            if last || (size - first) % CHECK_EVERY == 0 {
                let (values, vectors) = small_eigen(&h, m, size, what)?;
                // Residual of the top Ritz pair: ‖Op u − θu‖ = β |y_last|.
                if b * vectors[(size - 1, size - 1)].abs() <= tol || b <= 1e-3 * tol {
                    return Ok(values[size - 1]);
                }
                if last {
                    restart = Some((values, vectors, b));
                    break;
                }
            }
            h[(j + 1) * m + j] = b;
            h[j * m + j + 1] = b;
            v[(j + 1) * n..(j + 2) * n].iter_mut().zip(&w).for_each(|(q, wv)| *q = wv / b);
        }
        let Some((values, vectors, b)) = restart else { break };
        // Thick restart: the `keep` top Ritz vectors (largest first), then w / β; H becomes
        // diag(θ) bordered by the couplings β·y_last of each kept pair to w / β.
        let mut next = vec![0.0; (keep + 1) * n];
        for (c, col) in (m - keep..m).rev().enumerate() {
            let out = &mut next[c * n..(c + 1) * n];
            for i in 0..m {
                let y = vectors[(i, col)];
                out.iter_mut().zip(&v[i * n..(i + 1) * n]).for_each(|(o, q)| *o += y * q);
            }
        }
        next[keep * n..].iter_mut().zip(&w).for_each(|(q, wv)| *q = wv / b);
        v[..(keep + 1) * n].copy_from_slice(&next);
        h.fill(0.0);
        for (c, col) in (m - keep..m).rev().enumerate() {
            h[c * m + c] = values[col];
            let coupling = b * vectors[(m - 1, col)];
            h[c * m + keep] = coupling;
            h[keep * m + c] = coupling;
        }
        first = keep;
    }
    Err(Error::EigenNotConverged { what, nodes: n, restarts: MAX_RESTARTS })
}

fn dense_eigenvalues(m: Mat<f64>, what: &'static str) -> Result<Vec<f64>> {
    let n = m.nrows();
    let mut ev = m.self_adjoint_eigenvalues(Side::Lower).map_err(|_| Error::DenseEigen { what, nodes: n })?;
    ev.sort_by(f64::total_cmp);
    Ok(ev)
}

fn use_dense(solver: Solver, n: usize) -> bool {
    match solver {
        Solver::Auto => n <= DENSE_MAX,
        Solver::Dense => true,
        Solver::Sparse => false,
    }
}

/// λ₂ of L = D − A (unweighted) for a connected graph with n ≥ 2.
pub fn fiedler_value(g: &Graph, solver: Solver) -> Result<f64> {
    let n = g.node_count();
    if use_dense(solver, n) {
        let mut m = Mat::<f64>::zeros(n, n);
        for v in 0..n {
            m[(v, v)] = g.degree(v) as f64;
            for &u in g.neighbours(v) {
                m[(v, u as usize)] = -1.0;
            }
        }
        return Ok(dense_eigenvalues(m, "algebraic connectivity")?[1]);
    }
    let c = 2.0 * (0..n).map(|v| g.degree(v)).max().unwrap_or(0) as f64;
    let u = vec![1.0 / (n as f64).sqrt(); n];
    let op = GraphOp { g, kind: Kind::Laplacian, shift: c, dinv: vec![], deflate: Some(u) };
    Ok((c - largest_sparse(&op, c, "algebraic connectivity")?).max(0.0))
}

/// λ₂ of the normalised Laplacian D^-½(D − A)D^-½ (NetworkX
/// `normalized_laplacian_matrix`, 0 on the diagonal of a degree-0 node), with unit or
/// edge weights, for a graph connected through edges of positive weight, n ≥ 2.
pub fn normalized_gap(g: &Graph, weighted: bool, solver: Solver) -> Result<f64> {
    let n = g.node_count();
    let (d, dinv) = inv_sqrt_degrees(g, weighted);
    let w = g.weights();
    if use_dense(solver, n) {
        let mut m = Mat::<f64>::zeros(n, n);
        for v in 0..n {
            m[(v, v)] = if d[v] > 0.0 { 1.0 } else { 0.0 };
            for (&u, &e) in g.neighbours(v).iter().zip(g.neighbour_edges(v)) {
                let wij = if weighted { w[e as usize] } else { 1.0 };
                m[(v, u as usize)] = -wij * dinv[v] * dinv[u as usize];
            }
        }
        return Ok(dense_eigenvalues(m, "spectral gap")?[1]);
    }
    let norm = d.iter().sum::<f64>().sqrt();
    let u: Vec<f64> = d.iter().map(|&x| x.sqrt() / norm).collect();
    let op = GraphOp { g, kind: Kind::Normalized { weighted }, shift: 0.0, dinv, deflate: Some(u) };
    Ok((2.0 - largest_sparse(&op, 2.0, "spectral gap")?).max(0.0))
}

/// λ_max of the (unweighted) adjacency matrix, any graph; 0 without edges.
pub fn adjacency_max(g: &Graph, solver: Solver) -> Result<f64> {
    let n = g.node_count();
    if g.edge_count() == 0 {
        return Ok(0.0);
    }
    if use_dense(solver, n) {
        let mut m = Mat::<f64>::zeros(n, n);
        for v in 0..n {
            for &u in g.neighbours(v) {
                m[(v, u as usize)] = 1.0;
            }
        }
        let ev = dense_eigenvalues(m, "adjacency spectral radius")?;
        return Ok(ev[n - 1]);
    }
    let dmax = (0..n).map(|v| g.degree(v)).max().unwrap_or(0) as f64;
    let op = GraphOp { g, kind: Kind::Adjacency, shift: dmax, dinv: vec![], deflate: None };
    Ok(largest_sparse(&op, 2.0 * dmax, "adjacency spectral radius")? - dmax)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ring of `n` nodes plus chords (i, i·7 + 3 mod n): connected, irregular.
    fn ring_with_chords(n: u32) -> Graph {
        let mut edges: Vec<(u32, u32)> = (0..n).map(|i| (i, (i + 1) % n)).collect();
        for i in 0..n {
            let j = (i * 7 + 3) % n;
            let (a, b) = (i.min(j), i.max(j));
            if a != b && b != a + 1 && !(a == 0 && b == n - 1) && !edges.contains(&(a, b)) && !edges.contains(&(b, a)) {
                edges.push((a, b));
            }
        }
        Graph::new(n as usize, &edges, None).unwrap()
    }

    /// A basis far smaller than needed forces many explicit restarts; the value found
    /// still equals the dense one.
    #[test]
    fn restarted_lanczos_matches_the_dense_spectrum() {
        let g = ring_with_chords(90);
        let dense = adjacency_max(&g, Solver::Dense).unwrap();
        let dmax = (0..g.node_count()).map(|v| g.degree(v)).max().unwrap() as f64;
        let op = GraphOp { g: &g, kind: Kind::Adjacency, shift: dmax, dinv: vec![], deflate: None };
        for basis in [6, 12, 40, 90] {
            let sparse = largest_sparse_with(&op, 2.0 * dmax, "test", basis).unwrap() - dmax;
            assert!((sparse - dense).abs() < 1e-8 * dense, "basis {basis}: {sparse} vs dense {dense}");
        }
        let c = 2.0 * dmax;
        let u = vec![1.0 / (g.node_count() as f64).sqrt(); g.node_count()];
        let op = GraphOp { g: &g, kind: Kind::Laplacian, shift: c, dinv: vec![], deflate: Some(u) };
        let dense = fiedler_value(&g, Solver::Dense).unwrap();
        for basis in [6, 12, 40] {
            let sparse = c - largest_sparse_with(&op, c, "test", basis).unwrap();
            assert!((sparse - dense).abs() < 1e-8 * (1.0 + dense), "basis {basis}: {sparse} vs dense {dense}");
        }
    }
}
