//! An exact solver for small transportation problems (discrete optimal transport):
//! minimise Σ c_ij x_ij subject to Σ_j x_ij = a_i, Σ_i x_ij = b_j, x ≥ 0.
//!
//! The transportation simplex (the u–v or MODI method, Dantzig 1951): a basic solution
//! is a spanning tree of the bipartite supply–demand graph (m + n − 1 cells, some
//! possibly at zero flow), started by the least-cost rule. Each pivot solves the duals
//! u_i + v_j = c_ij on the tree, lets in the cell of most negative reduced cost
//! c_ij − u_i − v_j, and pushes flow round the cycle it closes. It stops when no reduced
//! cost is below −tol·max c: then the duals are feasible and the primal cost equals the
//! dual objective, which certifies optimality ([`Transport::dual_objective`]). After
//! many degenerate pivots in a row it switches to Bland's rule (first eligible cell),
//! which cannot cycle. No entropic smoothing: the result is the exact W₁ up to
//! floating-point rounding of the flows.

/// The solution of one transportation problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Transport {
    /// Optimal cost Σ c_ij x_ij.
    pub cost: f64,
    /// Row duals u_i.
    pub u: Vec<f64>,
    /// Column duals v_j.
    pub v: Vec<f64>,
    /// Basic cells (i, j, flow).
    pub flows: Vec<(usize, usize, f64)>,
    /// Simplex pivots taken.
    pub pivots: usize,
}

impl Transport {
    /// Σ u_i a_i + Σ v_j b_j, equal to `cost` at the optimum (strong duality).
    pub fn dual_objective(&self, a: &[f64], b: &[f64]) -> f64 {
        self.u.iter().zip(a).map(|(u, a)| u * a).sum::<f64>() + self.v.iter().zip(b).map(|(v, b)| v * b).sum::<f64>()
    }
}

/// Reusable buffers for [`solve`], so that per-edge calls allocate nothing.
#[derive(Debug, Default, Clone)]
pub struct TransportWorkspace {
    order: Vec<u32>,
    basic: Vec<bool>,
    cells: Vec<(u32, u32, f64)>,
    adj: Vec<Vec<u32>>,
    u: Vec<f64>,
    v: Vec<f64>,
    known: Vec<bool>,
    stack: Vec<u32>,
    parent: Vec<(u32, u32)>,
    ra: Vec<f64>,
    rb: Vec<f64>,
}

/// Solves the problem with supplies `a` (m), demands `b` (n), costs `c` (row-major m×n,
/// finite, ≥ 0). The sums of `a` and `b` should agree; a rounding-level difference is
/// absorbed by the last allocation. Returns the cost, or `None` if more than
/// `max_pivots` pivots were needed. An empty side gives cost 0.
pub fn solve(a: &[f64], b: &[f64], c: &[f64], max_pivots: usize, ws: &mut TransportWorkspace) -> Option<f64> {
    solve_full(a, b, c, max_pivots, ws).map(|t| t.cost)
}

/// As [`solve`], also returning duals and flows (for certificates in tests).
pub fn solve_full(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    max_pivots: usize,
    ws: &mut TransportWorkspace,
) -> Option<Transport> {
    let (m, n) = (a.len(), b.len());
    if m == 0 || n == 0 {
        return Some(Transport { cost: 0.0, u: vec![0.0; m], v: vec![0.0; n], flows: vec![], pivots: 0 });
    }
    debug_assert_eq!(c.len(), m * n);
    let cmax = c.iter().copied().fold(0.0f64, f64::max);
    let tol = 1e-12 * cmax.max(1.0);

    // Least-cost start: cells by increasing cost; each allocation crosses out one line
    // (the row when it is exhausted first or at a tie), the last one both.
    ws.order.clear();
    ws.order.extend(0..(m * n) as u32);
    ws.order.sort_unstable_by_key(|&k| (c[k as usize].to_bits(), k));
    ws.basic.clear();
    ws.basic.resize(m * n, false);
    ws.cells.clear();
    ws.ra.clear();
    ws.ra.extend_from_slice(a);
    ws.rb.clear();
    ws.rb.extend_from_slice(b);
    let mut row_open = vec![true; m];
    let mut col_open = vec![true; n];
    let (mut rows_left, mut cols_left) = (m, n);
    for &k in &ws.order {
        let (i, j) = (k as usize / n, k as usize % n);
        if !row_open[i] || !col_open[j] {
            continue;
        }
        let last = rows_left == 1 && cols_left == 1;
        let q = if last { ws.ra[i].max(ws.rb[j]) } else { ws.ra[i].min(ws.rb[j]) };
        ws.cells.push((i as u32, j as u32, q.max(0.0)));
        ws.basic[k as usize] = true;
        ws.ra[i] -= q;
        ws.rb[j] -= q;
        if last {
            break;
        }
        if (ws.ra[i] <= ws.rb[j] && rows_left > 1) || cols_left == 1 {
            row_open[i] = false;
            rows_left -= 1;
        } else {
            col_open[j] = false;
            cols_left -= 1;
        }
    }

    let nodes = m + n;
    ws.adj.resize_with(nodes, Vec::new);
    let mut pivots = 0usize;
    let mut degenerate_run = 0usize;
    loop {
        // Tree adjacency: node i < m is row i, node m + j is column j; entries are cell ids.
        for l in ws.adj.iter_mut().take(nodes) {
            l.clear();
        }
        for (id, &(i, j, _)) in ws.cells.iter().enumerate() {
            ws.adj[i as usize].push(id as u32);
            ws.adj[m + j as usize].push(id as u32);
        }
        // Duals by traversing the tree from row 0 (u_0 = 0).
        ws.u.clear();
        ws.u.resize(m, 0.0);
        ws.v.clear();
        ws.v.resize(n, 0.0);
        ws.known.clear();
        ws.known.resize(nodes, false);
        ws.known[0] = true;
        ws.stack.clear();
        ws.stack.push(0);
        while let Some(x) = ws.stack.pop() {
            let x = x as usize;
            for &id in &ws.adj[x] {
                let (i, j, _) = ws.cells[id as usize];
                let (i, j) = (i as usize, j as usize);
                let y = if x < m { m + j } else { i };
                if !ws.known[y] {
                    ws.known[y] = true;
                    if y >= m {
                        ws.v[j] = c[i * n + j] - ws.u[i];
                    } else {
                        ws.u[i] = c[i * n + j] - ws.v[j];
                    }
                    ws.stack.push(y as u32);
                }
            }
        }
        // Entering cell: most negative reduced cost (Bland: the first negative one).
        let bland = degenerate_run > m * n;
        let mut enter = None;
        let mut best = -tol;
        'scan: for i in 0..m {
            for j in 0..n {
                let k = i * n + j;
                if ws.basic[k] {
                    continue;
                }
                let r = c[k] - ws.u[i] - ws.v[j];
                if r < best {
                    enter = Some((i, j));
                    if bland {
                        break 'scan;
                    }
                    best = r;
                }
            }
        }
        let Some((ei, ej)) = enter else { break };
        if pivots >= max_pivots {
            return None;
        }
        pivots += 1;
        // Path in the tree from row ei to column ej (DFS with parent links).
        ws.parent.clear();
        ws.parent.resize(nodes, (u32::MAX, u32::MAX));
        ws.parent[ei] = (ei as u32, u32::MAX);
        ws.stack.clear();
        ws.stack.push(ei as u32);
        let target = m + ej;
        while let Some(x) = ws.stack.pop() {
            let x = x as usize;
            if x == target {
                break;
            }
            for &id in &ws.adj[x] {
                let (i, j, _) = ws.cells[id as usize];
                let y = if x < m { m + j as usize } else { i as usize };
                if ws.parent[y].0 == u32::MAX {
                    ws.parent[y] = (x as u32, id);
                    ws.stack.push(y as u32);
                }
            }
        }
        // Walk back from the column: cells alternate −, +, −, ... ending with − at row ei.
        let mut theta = f64::INFINITY;
        let mut leave = usize::MAX;
        let mut y = target;
        let mut minus = true;
        while y != ei {
            let (x, id) = ws.parent[y];
            if minus {
                let f = ws.cells[id as usize].2;
                if f < theta || (f == theta && (id as usize) < leave) {
                    theta = f;
                    leave = id as usize;
                }
            }
            minus = !minus;
            y = x as usize;
        }
        let mut y = target;
        let mut minus = true;
        while y != ei {
            let (x, id) = ws.parent[y];
            let cell = &mut ws.cells[id as usize];
            if minus {
                cell.2 -= theta;
            } else {
                cell.2 += theta;
            }
            minus = !minus;
            y = x as usize;
        }
        degenerate_run = if theta > 0.0 { 0 } else { degenerate_run + 1 };
        let (li, lj, _) = ws.cells[leave];
        ws.basic[li as usize * n + lj as usize] = false;
        ws.basic[ei * n + ej] = true;
        ws.cells[leave] = (ei as u32, ej as u32, theta);
    }
    let cost = ws.cells.iter().map(|&(i, j, f)| c[i as usize * n + j as usize] * f).sum();
    let flows = ws.cells.iter().map(|&(i, j, f)| (i as usize, j as usize, f)).collect();
    Some(Transport { cost, u: ws.u.clone(), v: ws.v.clone(), flows, pivots })
}
