//! Laplacian and adjacency eigenvalues with faer: a dense self-adjoint decomposition
//! for small graphs, faer's Krylov–Schur partial eigen-solver (thick-restart Lanczos
//! with full re-orthogonalisation) on a matrix-free operator for large ones.
//!
//! The partial solver finds the eigenvalues of largest magnitude, so each problem is
//! shifted to put the wanted eigenvalue on top, and the known eigenvector of the
//! trivial eigenvalue is projected out of the operator:
//!
//! * algebraic connectivity λ₂(L), L = D − A: largest of P(cI − L)P with c = 2·d_max
//!   (Gershgorin: spec L ⊂ [0, 2d_max]) and P the projector orthogonal to 𝟙;
//! * normalised gap λ₂(ℒ), ℒ = I − D^-½AD^-½: largest of P(2I − ℒ)P = P(I + D^-½AD^-½)P
//!   (spec ℒ ⊂ [0, 2]) with P orthogonal to D^½𝟙;
//! * λ_max(A) (for Katz's α): largest of A + d_max·I (spec ⊂ [0, 2d_max], so a
//!   bipartite graph's −λ_max cannot tie in magnitude).
//!
//! Both paths are called only on connected graphs with n ≥ 2 (the callers return 0 for
//! a disconnected graph, as NetworkX's `algebraic_connectivity` does).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::matrix_free::LinOp;
use faer::matrix_free::eigen::{PartialEigenParams, partial_self_adjoint_eigen, partial_self_adjoint_eigen_scratch};
use faer::{Mat, MatMut, MatRef, Par, Side};

use crate::error::{Error, Result};
use crate::graph::Graph;

/// Largest n for which [`Solver::Auto`] uses the dense decomposition.
pub const DENSE_MAX: usize = 200;

/// Restart limit of the partial solver.
const MAX_RESTARTS: usize = 2000;

/// Which eigen-solver to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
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

impl LinOp<f64> for GraphOp<'_> {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> faer::dyn_stack::StackReq {
        faer::dyn_stack::StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        self.g.node_count()
    }
    fn ncols(&self) -> usize {
        self.g.node_count()
    }
    fn apply(&self, mut out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, _stack: &mut MemStack) {
        let n = self.g.node_count();
        let mut x = vec![0.0; n];
        let mut y = vec![0.0; n];
        for c in 0..rhs.ncols() {
            for i in 0..n {
                x[i] = rhs[(i, c)];
            }
            self.project(&mut x);
            self.apply_vec(&x, &mut y);
            self.project(&mut y);
            for i in 0..n {
                out[(i, c)] = y[i];
            }
        }
    }
    fn conj_apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, stack: &mut MemStack) {
        self.apply(out, rhs, par, stack);
    }
}

/// Weighted (or unit) degree and D^-½ with the NetworkX convention 0 for degree 0.
fn inv_sqrt_degrees(g: &Graph, weighted: bool) -> (Vec<f64>, Vec<f64>) {
    let d: Vec<f64> =
        (0..g.node_count()).map(|v| if weighted { g.neighbour_weights(v).sum() } else { g.degree(v) as f64 }).collect();
    let dinv = d.iter().map(|&x| if x > 0.0 { 1.0 / x.sqrt() } else { 0.0 }).collect();
    (d, dinv)
}

/// A deterministic start vector with no special structure (SplitMix64 → [−1, 1]).
fn start_vector(n: usize) -> Vec<f64> {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    (0..n)
        .map(|_| {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

fn largest_sparse(op: &GraphOp<'_>, scale: f64, what: &'static str) -> Result<f64> {
    let n = op.g.node_count();
    let mut v0 = start_vector(n);
    op.project(&mut v0);
    let v0 = faer::Col::<f64>::from_fn(n, |i| v0[i]);
    let params = PartialEigenParams { min_dim: 32, max_dim: 80, max_restarts: MAX_RESTARTS, ..Default::default() };
    let par = Par::Seq;
    let mut mem = MemBuffer::new(partial_self_adjoint_eigen_scratch(op, 1, par, params));
    let mut vecs = Mat::<f64>::zeros(n, 1);
    let mut vals = [0.0f64];
    let tol = scale * 1e-11;
    let info = partial_self_adjoint_eigen(
        vecs.as_mut(),
        &mut vals,
        op,
        v0.as_ref(),
        tol,
        par,
        MemStack::new(&mut mem),
        params,
    );
    if info.n_converged_eigen < 1 {
        return Err(Error::EigenNotConverged { what, nodes: n, restarts: MAX_RESTARTS });
    }
    Ok(vals[0])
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
