//! Laplacian and adjacency eigenvalues: faer's dense self-adjoint decomposition for
//! small graphs, and for large ones a Lanczos iteration written here, with full
//! reorthogonalisation and thick restarts, on one of two operators:
//!
//! * λ_max(A) (for Katz's α): the largest eigenvalue of A + d_max·I on the graph's
//!   compressed rows (matrix-free; spec ⊂ [0, 2d_max], so a bipartite graph's −λ_max
//!   cannot tie in magnitude);
//! * λ₂ of M = L = D − A (algebraic connectivity) or M = ℒ = I − D^-½WD^-½ (normalised
//!   gap, unit or force weights): shift-and-invert, the largest eigenvalue
//!   θ = 1/(λ₂ + σ) of P(M + σI)⁻¹P, with P the projector orthogonal to M's known null
//!   vector (𝟙, or D^½𝟙) and σ = 10⁻¹⁰ times the bound on M's spectrum (2d_max, or 2),
//!   so that λ₂ = 1/θ − σ. (M + σI)⁻¹ is applied by faer's sparse supernodal Cholesky
//!   factorisation (AMD ordering, sequential). The small end of a Laplacian's spectrum
//!   is crowded: λ₂ of a random geometric graph of N nodes in a box of side √N falls as
//!   1/N and sits in a near-degenerate cluster (four nearly equal modes on a periodic
//!   square), so Lanczos on M itself needs of order √(λ_max/λ₂) steps: about 800, each
//!   reorthogonalised against up to 96 vectors of 10⁵ entries, 50–115 s per problem at
//!   N = 10⁵ (mean degree 28, dev build). Inverted, the cluster is on top and the rest
//!   of the spectrum is squeezed below 1/(2λ₂): a few dozen steps, with one
//!   factorisation (about 1.4 s at N = 10⁵) and one pair of triangular solves (0.1 s)
//!   per step, 4–5 s per problem in all.
//!
//! Lanczos stops when the Ritz residual ‖Op u − θu‖ = β_k|s_k| is below 10⁻¹¹ of the
//! spectrum's width for A, and below 10⁻¹¹·θ for the inverted operator (whose top is
//! θ); some eigenvalue then lies within that distance of θ (Kahan), so λ₂ = 1/θ − σ is
//! within about 10⁻¹¹(λ₂ + σ) of an eigenvalue, and the Ritz value approaches the top one from
//! below. The projected matrix (at most 96 vectors square) is decomposed by faer's dense
//! self-adjoint solver. When the basis is full the iteration restarts thick: it keeps
//! the third of the Ritz vectors with the largest values (and the residual direction).
//! faer 0.24's Krylov–Schur solver gave the same values but took 50–150 ms per problem
//! at N = 1,000 (mean degree 28), ten times this iteration.
//!
//! The sparse path calls faer sequentially (`Par::Seq`; faer's default, the rayon pool,
//! makes the eigenvalues of the projected matrix, and so λ₂ at N = 2·10⁴, differ in the
//! last bits between one and two threads), so its values do not depend on the thread
//! count. The dense path (n ≤ [`DENSE_MAX`]) uses faer's defaults.
//!
//! Both paths are called only on connected graphs with n ≥ 2 (the callers return 0 for
//! a disconnected graph, as NetworkX's `algebraic_connectivity` does).

use std::cell::RefCell;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::sparse::linalg::cholesky::{self, LltRef, SymbolicCholesky};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, MatMut, Par, Side};
use shared::rng::{GOLDEN_GAMMA, SplitMix64};

use crate::error::{Error, Result};
use crate::graph::Graph;

/// Largest n for which [`Solver::Auto`] uses the dense decomposition.
pub const DENSE_MAX: usize = 200;

/// Restart limit of the Lanczos iteration.
const MAX_RESTARTS: usize = 200;

/// Largest Krylov basis before a thick restart (memory: this many vectors).
const MAX_BASIS: usize = 96;

/// Relative shift σ of the inverted operators (times the bound on M's spectrum).
const SHIFT: f64 = 1e-10;

/// Which eigen-solver to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Solver {
    /// Dense for n ≤ [`DENSE_MAX`], sparse above.
    #[default]
    Auto,
    /// Dense self-adjoint decomposition (O(n³)).
    Dense,
    /// Lanczos: matrix-free for λ_max(A), shift-and-invert (sparse Cholesky) for λ₂.
    Sparse,
}

/// When Lanczos stops (see the module docs).
#[derive(Debug, Clone, Copy)]
enum Tolerance {
    /// Ritz residual ≤ this.
    Absolute(f64),
    /// Ritz residual ≤ this · θ.
    Relative(f64),
}

/// A symmetric operator for [`largest_sparse`].
trait Operator {
    /// Dimension.
    fn len(&self) -> usize;
    /// y = Op x.
    fn apply(&self, x: &[f64], y: &mut [f64]);
    /// Removes the deflated direction, if any.
    fn project(&self, x: &mut [f64]);
    /// Lanczos steps between convergence checks (each decomposes the projected matrix,
    /// negligible next to a step of the inverted operator).
    fn check_every(&self) -> usize;
}

/// A + shift·I on the compressed rows (unweighted).
#[derive(Debug)]
struct Adjacency<'a> {
    g: &'a Graph,
    shift: f64,
}

impl Operator for Adjacency<'_> {
    fn len(&self) -> usize {
        self.g.node_count()
    }

    fn apply(&self, x: &[f64], y: &mut [f64]) {
        for (v, yv) in y.iter_mut().enumerate() {
            *yv = self.shift * x[v] + gather_sum(self.g.neighbours(v), x);
        }
    }

    fn project(&self, _x: &mut [f64]) {}

    fn check_every(&self) -> usize {
        16
    }
}

/// P(M + σI)⁻¹P from the sparse Cholesky factor of M + σI; `deflate` is M's unit null
/// vector.
struct ShiftInvert {
    symbolic: SymbolicCholesky<u32>,
    values: Vec<f64>,
    deflate: Vec<f64>,
    scratch: RefCell<MemBuffer>,
}

impl std::fmt::Debug for ShiftInvert {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShiftInvert").field("n", &self.deflate.len()).field("factor", &self.values.len()).finish()
    }
}

impl ShiftInvert {
    /// Factorises `lower` (the lower triangle of M + σI, column by column) sequentially.
    fn new(lower: &[Triplet<u32, u32, f64>], deflate: Vec<f64>, what: &'static str) -> Result<Self> {
        let n = deflate.len();
        let fail = || Error::Factorization { what, nodes: n };
        let a = SparseColMat::<u32, f64>::try_new_from_triplets(n, n, lower).map_err(|_| fail())?;
        let symbolic = cholesky::factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            cholesky::SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|_| fail())?;
        let mut values = vec![0.0; symbolic.len_val()];
        let par = Par::Seq;
        let mut work = MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
        symbolic
            .factorize_numeric_llt(
                &mut values,
                a.as_ref(),
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut work),
                Default::default(),
            )
            .map_err(|_| fail())?;
        let scratch = RefCell::new(MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par)));
        Ok(Self { symbolic, values, deflate, scratch })
    }
}

impl Operator for ShiftInvert {
    fn len(&self) -> usize {
        self.deflate.len()
    }

    fn apply(&self, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x);
        let n = y.len();
        let mut scratch = self.scratch.borrow_mut();
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(y, n, 1),
            Par::Seq,
            MemStack::new(&mut scratch),
        );
    }

    fn project(&self, x: &mut [f64]) {
        let d = dot(&self.deflate, x);
        sub_scaled(x, d, &self.deflate);
    }

    fn check_every(&self) -> usize {
        4
    }
}

/// Σ x[u] over the row `nb` in four interleaved partial sums (independent chains of
/// additions), added pairwise, then the tail.
fn gather_sum(nb: &[u32], x: &[f64]) -> f64 {
    let (chunks, tail) = nb.as_chunks::<4>();
    let mut acc = [0.0f64; 4];
    for c in chunks {
        for l in 0..4 {
            acc[l] += x[c[l] as usize];
        }
    }
    let rest: f64 = tail.iter().map(|&u| x[u as usize]).sum();
    ((acc[0] + acc[2]) + (acc[1] + acc[3])) + rest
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

/// Lanes of [`dot`] and [`sub_scaled`].
const LANES: usize = 8;

/// Σ aᵢbᵢ in [`LANES`] interleaved partial sums (element i goes to sum i mod 8) added
/// pairwise at the end, then the tail: eight independent chains of additions instead of
/// one, several times faster than a single running sum at the dev profile's opt-level;
/// the order is fixed, so the value depends only on the inputs.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let (ca, ta) = a.as_chunks::<LANES>();
    let (cb, tb) = b.as_chunks::<LANES>();
    let mut acc = [0.0f64; LANES];
    for (x, y) in ca.iter().zip(cb) {
        for l in 0..LANES {
            acc[l] += x[l] * y[l];
        }
    }
    let tail: f64 = ta.iter().zip(tb).map(|(x, y)| x * y).sum();
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// w ← w − c·q, element by element (unrolled by [`LANES`]).
fn sub_scaled(w: &mut [f64], c: f64, q: &[f64]) {
    assert_eq!(w.len(), q.len());
    let (cw, tw) = w.as_chunks_mut::<LANES>();
    let (cq, tq) = q.as_chunks::<LANES>();
    for (x, y) in cw.iter_mut().zip(cq) {
        for l in 0..LANES {
            x[l] -= c * y[l];
        }
    }
    tw.iter_mut().zip(tq).for_each(|(x, y)| *x -= c * y);
}

/// Largest eigenvalue of `op` by Lanczos with full reorthogonalisation (modified
/// Gram–Schmidt, twice) and thick restarts: when the basis reaches [`MAX_BASIS`]
/// vectors, the third of the Ritz vectors with the largest Ritz values and the residual
/// direction become the start of the next basis.
fn largest_sparse(op: &dyn Operator, tol: Tolerance, what: &'static str) -> Result<f64> {
    largest_sparse_with(op, tol, what, MAX_BASIS)
}

/// Eigen-decomposition of the leading `size` × `size` block of the `m` × `m` row-major
/// symmetric matrix `h`: eigenvalues ascending, eigenvectors as columns.
fn small_eigen(h: &[f64], m: usize, size: usize, what: &'static str) -> Result<(Vec<f64>, Mat<f64>)> {
    let block = Mat::<f64>::from_fn(size, size, |i, j| h[i * m + j]);
    let mut u = Mat::<f64>::zeros(size, size);
    let mut s = faer::diag::Diag::<f64>::zeros(size);
    let par = Par::Seq;
    let mut buf =
        MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(size, ComputeEigenvectors::Yes, par, Default::default()));
    evd::self_adjoint_evd(
        block.as_ref(),
        s.as_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|_| Error::DenseEigen { what, nodes: size })?;
    let values = (0..size).map(|i| s.column_vector()[i]).collect();
    Ok((values, u))
}

fn largest_sparse_with(op: &dyn Operator, tol: Tolerance, what: &'static str, max_basis: usize) -> Result<f64> {
    let n = op.len();
    let m = n.min(max_basis).max(2);
    let keep = (m / 3).max(1);
    let check_every = op.check_every();
    // Basis vectors (rows of n) and the projected matrix H = VᵀOpV (m × m, symmetric).
    let mut v = vec![0.0; m * n];
    let mut h = vec![0.0; m * m];
    let mut start = start_vector(n);
    op.project(&mut start);
    let norm = dot(&start, &start).sqrt();
    v[..n].iter_mut().zip(&start).for_each(|(q, s)| *q = s / norm);
    let (mut w, mut x) = (vec![0.0; n], vec![0.0; n]);
    // The largest Ritz value so far (a lower bound of the top eigenvalue), for the
    // relative tolerance; the first Rayleigh quotient until there is one.
    let mut top = None::<f64>;
    // Vectors 0..first hold Ritz vectors of the last cycle (0 at the start).
    let mut first = 0;
    for _ in 0..MAX_RESTARTS {
        let mut restart = None;
        for j in first..m {
            x.copy_from_slice(&v[j * n..(j + 1) * n]);
            op.project(&mut x);
            op.apply(&x, &mut w);
            op.project(&mut w);
            // Column j of H from the Gram–Schmidt coefficients (both passes).
            (0..=j).for_each(|i| h[i * m + j] = 0.0);
            for _pass in 0..2 {
                for i in 0..=j {
                    let q = &v[i * n..(i + 1) * n];
                    let c = dot(q, &w);
                    h[i * m + j] += c;
                    sub_scaled(&mut w, c, q);
                }
            }
            (0..j).for_each(|i| h[j * m + i] = h[i * m + j]);
            let theta = *top.get_or_insert(h[0].abs());
            let tol = match tol {
                Tolerance::Absolute(t) => t,
                Tolerance::Relative(r) => r * theta,
            };
            let b = dot(&w, &w).sqrt();
            let size = j + 1;
            let last = size == m || b <= 1e-3 * tol;
            if last || (size - first) % check_every == 0 {
                let (values, vectors) = small_eigen(&h, m, size, what)?;
                top = Some(theta.max(values[size - 1]));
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
                sub_scaled(out, -vectors[(i, col)], &v[i * n..(i + 1) * n]);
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

/// λ₂ of the matrix whose lower triangle (diagonal included, σ not yet added) is
/// `lower`, spectrum in [0, `bound`], null vector `deflate` (unit), by shift-and-invert
/// Lanczos (module docs).
fn smallest_nontrivial(
    mut lower: Vec<Triplet<u32, u32, f64>>,
    bound: f64,
    deflate: Vec<f64>,
    what: &'static str,
) -> Result<f64> {
    let sigma = SHIFT * bound;
    for t in lower.iter_mut().filter(|t| t.row == t.col) {
        t.val += sigma;
    }
    let op = ShiftInvert::new(&lower, deflate, what)?;
    let theta = largest_sparse(&op, Tolerance::Relative(1e-11), what)?;
    Ok((1.0 / theta - sigma).max(0.0))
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
    let mut lower = Vec::with_capacity(n + g.edge_count());
    for v in 0..n {
        lower.push(Triplet::new(v as u32, v as u32, g.degree(v) as f64));
        lower.extend(g.neighbours(v).iter().filter(|&&u| u as usize > v).map(|&u| Triplet::new(u, v as u32, -1.0)));
    }
    let bound = 2.0 * (0..n).map(|v| g.degree(v)).max().unwrap_or(0) as f64;
    smallest_nontrivial(lower, bound, vec![1.0 / (n as f64).sqrt(); n], "algebraic connectivity")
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
    let mut lower = Vec::with_capacity(n + g.edge_count());
    for v in 0..n {
        lower.push(Triplet::new(v as u32, v as u32, if d[v] > 0.0 { 1.0 } else { 0.0 }));
        for (&u, &e) in g.neighbours(v).iter().zip(g.neighbour_edges(v)) {
            if u as usize > v {
                let wij = if weighted { w[e as usize] } else { 1.0 };
                lower.push(Triplet::new(u, v as u32, -wij * dinv[v] * dinv[u as usize]));
            }
        }
    }
    let norm = d.iter().sum::<f64>().sqrt();
    let u: Vec<f64> = d.iter().map(|&x| x.sqrt() / norm).collect();
    smallest_nontrivial(lower, 2.0, u, "spectral gap")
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
    let op = Adjacency { g, shift: dmax };
    Ok(largest_sparse(&op, Tolerance::Absolute(2.0 * dmax * 1e-11), "adjacency spectral radius")? - dmax)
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
    /// still equals the dense one, for the adjacency operator and the inverted Laplacian.
    #[test]
    fn restarted_lanczos_matches_the_dense_spectrum() {
        let g = ring_with_chords(90);
        let n = g.node_count();
        let dense = adjacency_max(&g, Solver::Dense).unwrap();
        let dmax = (0..n).map(|v| g.degree(v)).max().unwrap() as f64;
        let op = Adjacency { g: &g, shift: dmax };
        for basis in [6, 12, 40, 90] {
            let sparse =
                largest_sparse_with(&op, Tolerance::Absolute(2.0 * dmax * 1e-11), "test", basis).unwrap() - dmax;
            assert!((sparse - dense).abs() < 1e-8 * dense, "basis {basis}: {sparse} vs dense {dense}");
        }
        let mut lower = Vec::new();
        for v in 0..n {
            lower.push(Triplet::new(v as u32, v as u32, g.degree(v) as f64 + 1e-9));
            lower.extend(g.neighbours(v).iter().filter(|&&u| u as usize > v).map(|&u| Triplet::new(u, v as u32, -1.0)));
        }
        let op = ShiftInvert::new(&lower, vec![1.0 / (n as f64).sqrt(); n], "test").unwrap();
        let dense = fiedler_value(&g, Solver::Dense).unwrap();
        for basis in [6, 12, 40] {
            let theta = largest_sparse_with(&op, Tolerance::Relative(1e-11), "test", basis).unwrap();
            let sparse = 1.0 / theta - 1e-9;
            assert!((sparse - dense).abs() < 1e-8 * (1.0 + dense), "basis {basis}: {sparse} vs dense {dense}");
        }
        assert!((fiedler_value(&g, Solver::Sparse).unwrap() - dense).abs() < 1e-10 * dense);
    }
}
