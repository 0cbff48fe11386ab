//! Eigenvector and Katz centrality: NetworkX's power iterations, written on the
//! compressed rows of [`Graph`].
//!
//! rustworkx-core implements the same iterations line for line, but on a petgraph
//! graph built for each call and with hash-map node weights; at N = 1,000 (mean degree
//! 28) λ_max + both centralities took 175 ms with it and 85 ms with the loops below (3–7
//! ms each; the rest was λ_max, by faer's solver then), which perform the same
//! arithmetic (only the order of each neighbour sum differs, at round-off). It stays
//! the cross-check in the tests (`centralities_match_rustworkx`).
//!
//! Both iterations spend their time in y = A x, hundreds of times over (eigenvector
//! centrality needs 473 steps on the N = 5,000 benchmark graph). Summing each node's
//! neighbours row by row costs a mispredicted loop exit per row, as degrees vary; the
//! rows are therefore laid out in slices of [`SLICE`] rows of similar degree (rows
//! sorted by degree, each slice padded to its longest row with a zero entry, the
//! "sliced ELLPACK" layout of sparse linear algebra), and the slice's rows are summed
//! side by side. Each row's sum still runs over its sorted neighbours in order, so the
//! values are those of the row-by-row loop, bit for bit. At N = 5,000 that took the
//! eigenvector iteration from 56 ms to 28 ms of CPU time (one thread, measured with a
//! probe of both loops in the same run).

use crate::graph::Graph;

/// Iteration limit here, where NetworkX's 100 iterations are not enough.
pub const EIGENVECTOR_MAX_ITER: usize = 10_000;
/// NetworkX's `max_iter` for Katz centrality.
pub const KATZ_MAX_ITER: usize = 1000;
/// NetworkX's tolerance (per node) for both power iterations.
pub const TOL: f64 = 1e-6;
/// Katz's α as a fraction of 1/λ_max.
pub const KATZ_ALPHA_FRACTION: f64 = 0.9;

/// Rows summed side by side in the sliced layout of the adjacency products.
pub const SLICE: usize = 8;

/// The adjacency rows in slices of [`SLICE`] rows of similar degree (sliced ELLPACK).
/// Vectors it multiplies have one extra entry, index n, held at zero: the padding of
/// the shorter rows of a slice points there.
struct SlicedRows {
    n: usize,
    /// Node of each row slot, slice by slice (n for the slots past the last node).
    rows: Vec<u32>,
    /// Start of each slice in `columns`; slice s has `(start[s + 1] − start[s]) / SLICE`
    /// columns.
    start: Vec<usize>,
    /// Column-major neighbour indices of each slice: entry c·SLICE + r is the c-th
    /// neighbour of the slice's r-th row, or n past the row's end.
    columns: Vec<u32>,
}

impl SlicedRows {
    fn new(g: &Graph) -> Self {
        let n = g.node_count();
        let pad = n as u32;
        let mut rows: Vec<u32> = (0..n as u32).collect();
        // Longest rows first; ties by node id, so the layout is a function of the graph.
        rows.sort_by_key(|&v| std::cmp::Reverse(g.neighbours(v as usize).len()));
        rows.resize(n.div_ceil(SLICE) * SLICE, pad);
        let mut start = vec![0];
        let mut columns = Vec::with_capacity(2 * g.edge_count() + n);
        for slice in rows.chunks_exact(SLICE) {
            let row = |r: usize| if slice[r] == pad { &[][..] } else { g.neighbours(slice[r] as usize) };
            let width = (0..SLICE).map(|r| row(r).len()).max().unwrap_or(0);
            for c in 0..width {
                columns.extend((0..SLICE).map(|r| row(r).get(c).copied().unwrap_or(pad)));
            }
            start.push(columns.len());
        }
        Self { n, rows, start, columns }
    }

    /// A zero vector of the length the products take (n + 1).
    fn vector(&self) -> Vec<f64> {
        vec![0.0; self.n + 1]
    }

    /// y = A x (unweighted): each y_v a sum over v's sorted neighbours, in order. `x` and
    /// `y` have length n + 1 with `x[n] == 0`; `y[n]` is left at 0.
    fn times(&self, x: &[f64], y: &mut [f64]) {
        self.times_plus(x, y, 0.0);
    }

    /// y = A x + c·x (same lengths and padding as [`SlicedRows::times`]); returns Σ y².
    fn times_plus(&self, x: &[f64], y: &mut [f64], c: f64) -> f64 {
        let mut norm2 = 0.0;
        assert!(x.len() == self.n + 1 && y.len() == self.n + 1 && x[self.n] == 0.0);
        for (s, slots) in self.rows.chunks_exact(SLICE).enumerate() {
            let mut sum = [0.0f64; SLICE];
            for column in self.columns[self.start[s]..self.start[s + 1]].chunks_exact(SLICE) {
                // Indexed, not zipped: this form compiles to SLICE independent sums held in
                // registers (a zip over the chunk ran 2-3x slower).
                #[allow(clippy::needless_range_loop)]
                for r in 0..SLICE {
                    // SAFETY: every entry of `columns` is a node id < n or the padding
                    // index n, and x.len() == n + 1 (asserted above).
                    sum[r] += unsafe { *x.get_unchecked(column[r] as usize) };
                }
            }
            for (&v, acc) in slots.iter().zip(sum) {
                // Padding slots (v == n) have no entries: they write y[n] = 0.
                let yv = acc + c * x[v as usize];
                y[v as usize] = yv;
                norm2 += yv * yv;
            }
        }
        norm2
    }
}

fn l1_change(x: &[f64], last: &[f64]) -> f64 {
    x.iter().zip(last).map(|(a, b)| (a - b).abs()).sum()
}

/// NetworkX `eigenvector_centrality(G)` (unweighted): power iteration on A + I from
/// the all-ones vector scaled to sum 1, L2-normalised each step, stopping when
/// Σ|x − x_prev| < n·1e-6. NetworkX raises after 100 iterations; here the iteration
/// goes on up to 10,000 before giving NaN for every node (same fixed point, so
/// converged values agree with NetworkX's to its tolerance). An edgeless graph gives
/// 1/√n everywhere, as in NetworkX.
pub fn eigenvector(g: &Graph) -> Vec<f64> {
    let n = g.node_count();
    if n == 0 {
        return vec![];
    }
    // NetworkX stops after 100 iterations; iterating on instead of restarting gives
    // the same sequence, so a graph that converges within 100 gets NetworkX's answer.
    let a = SlicedRows::new(g);
    let mut ax = a.vector();
    let mut x = a.vector();
    x[..n].fill(1.0 / n as f64);
    for _ in 0..EIGENVECTOR_MAX_ITER {
        let norm2 = a.times_plus(&x, &mut ax, 1.0);
        let norm = if norm2 == 0.0 { 1.0 } else { norm2.sqrt() };
        let mut change = 0.0;
        for (xv, yv) in x[..n].iter_mut().zip(&ax[..n]) {
            let next = yv / norm;
            change += (next - *xv).abs();
            *xv = next;
        }
        if change < n as f64 * TOL {
            x.truncate(n);
            return x;
        }
    }
    vec![f64::NAN; n]
}

/// NetworkX `katz_centrality(G, alpha=0.9/λ_max, beta=1, normalized=True)`
/// (unweighted): iterate x ← αAx + β from x = 0 until Σ|x − x_prev| < n·1e-6 (at most
/// 1000 iterations, NetworkX's limit), then L2-normalise. α = 0.9/λ_max(A) keeps the
/// series convergent (NetworkX's default α = 0.1 diverges once λ_max > 10). Without
/// edges x = β, i.e. 1/√n. NaN for every node if it does not converge.
pub fn katz(g: &Graph, lambda_max: f64) -> Vec<f64> {
    let n = g.node_count();
    if n == 0 {
        return vec![];
    }
    let alpha = if lambda_max > 0.0 { KATZ_ALPHA_FRACTION / lambda_max } else { 0.0 };
    let a = SlicedRows::new(g);
    let mut x = a.vector();
    let mut last = a.vector();
    for _ in 0..KATZ_MAX_ITER {
        last.copy_from_slice(&x);
        a.times(&last, &mut x);
        x[..n].iter_mut().for_each(|v| *v = alpha * *v + 1.0);
        if l1_change(&x[..n], &last[..n]) < n as f64 * TOL {
            // NetworkX multiplies by 1/‖x‖ here (and divides by ‖x‖ in eigenvector).
            x.truncate(n);
            let s = 1.0 / x.iter().map(|v| v * v).sum::<f64>().sqrt();
            x.iter_mut().for_each(|v| *v *= s);
            return x;
        }
    }
    vec![f64::NAN; n]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sliced_rows_sum_each_row_in_order_bit_for_bit() {
        // 37 nodes (not a multiple of SLICE), degrees from 0 (isolated 36) to 20, weights
        // of the vector spread over many binades so that any change of summation order
        // would show in the last bits.
        let n = 37u32;
        let mut edges = Vec::new();
        for i in 0..n - 1 {
            for j in i + 1..n - 1 {
                if (i * 7 + j * 13) % 5 < 2 || j == i + 1 {
                    edges.push((i, j));
                }
            }
        }
        let g = Graph::new(n as usize, &edges, None).unwrap();
        let a = SlicedRows::new(&g);
        let mut x = a.vector();
        for (v, xv) in x[..n as usize].iter_mut().enumerate() {
            *xv = (1.0 + v as f64).powi(3) * if v % 3 == 0 { 1e-9 } else { 1.0 } - 0.3 * v as f64;
        }
        let mut y = a.vector();
        a.times(&x, &mut y);
        for v in 0..n as usize {
            // From +0 (`Iterator::sum` starts at −0, which only an empty row would show).
            let expected = g.neighbours(v).iter().fold(0.0, |s, &u| s + x[u as usize]);
            assert_eq!(y[v].to_bits(), expected.to_bits(), "row {v}");
        }
        assert_eq!(y[n as usize], 0.0);
        assert_eq!(g.neighbours(36).len(), 0);
    }
}
