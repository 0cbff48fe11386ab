//! An exact solver for small transportation problems (discrete optimal transport) with
//! small integer costs, such as hop distances: minimise Σ c_ij x_ij subject to
//! Σ_j x_ij = a_i, Σ_i x_ij = b_j, x ≥ 0, with c_ij ∈ {0, …, 255}.
//!
//! The primal-dual (successive shortest path) method of Ford and Fulkerson on the
//! network S → sources → sinks → T: supply arcs S → i (capacity a_i), uncapacitated
//! transport arcs i → j (cost c_ij) and demand arcs j → T (capacity b_j). Each phase
//!
//! 1. finds shortest paths from S in the residual network with the reduced costs
//!    c_ij + p_i − p_j ≥ 0 (small integers, so Dijkstra runs on buckets, O(mn)) and
//!    raises every potential by min(distance, distance to T), which keeps all reduced
//!    costs ≥ 0 (the first phase needs no search: its potentials are min c);
//! 2. sends a maximum flow (Dinic) through the arcs of reduced cost exactly 0, i.e.
//!    along every shortest path. The level graph and the blocking flows work on bit
//!    sets: the admissible sinks of each source, the sources holding flow from each
//!    sink, and the live nodes of each level, so one step of the search is a few word
//!    operations rather than a scan of a row of the cost matrix.
//!
//! After a phase no shortest path of the old length is left, so the true S–T distance
//! rises by at least 1. Because every transport arc is uncapacitated, while supply and
//! demand are left the direct path S → i → j → T exists, so that distance never exceeds
//! max c; once it reaches max c every source and sink still open are joined at cost
//! max c, and the rest of the mass is sent directly. Ollivier–Ricci's hop metric (costs
//! 1, 2, 3) thus needs two max flows and one shortest-path search.
//!
//! At the end every residual arc has reduced cost ≥ 0 and every arc with flow reduced
//! cost 0, so u_i = −p_i, v_j = p_j are feasible duals whose objective equals the cost:
//! the result is optimal by LP duality ([`Transport::dual_objective`]; a property test
//! checks it). No entropic smoothing: the result is the exact optimum up to the
//! floating-point rounding of the flows. Capacities below 10⁻¹⁵ of the total mass count
//! as exhausted, so rounding crumbs cannot start another phase.

/// The solution of one transportation problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Transport {
    /// Optimal cost Σ c_ij x_ij.
    pub cost: f64,
    /// Row duals u_i.
    pub u: Vec<f64>,
    /// Column duals v_j.
    pub v: Vec<f64>,
    /// Cells with positive flow (i, j, flow), row-major.
    pub flows: Vec<(usize, usize, f64)>,
    /// Max-flow phases taken.
    pub phases: usize,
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
    /// Flow per cell, column-major (`flow[j * m + i]`).
    flow: Vec<f64>,
    /// Supply not yet sent, per source.
    left_a: Vec<f64>,
    /// Demand not yet met, per sink.
    left_b: Vec<f64>,
    /// Potentials: sources 0..m, sinks m..m+n, then S and T.
    pot: Vec<i64>,
    /// Admissible sinks of each source (m rows of `wn` words).
    admit: Vec<u64>,
    /// Sources whose supply arc from S, and sinks whose demand arc to T, are admissible.
    src_ok: Vec<u64>,
    snk_ok: Vec<u64>,
    /// BFS frontiers.
    front: Vec<u64>,
    reach: Vec<u64>,
    /// Sources with flow to each sink (n rows of `wm` words).
    holds: Vec<u64>,
    /// Live sources at each odd level, live sinks at each even level.
    src_at: Vec<u64>,
    snk_at: Vec<u64>,
    level: Vec<u32>,
    dist: Vec<u32>,
    buckets: Vec<Vec<u32>>,
    path: Vec<u32>,
}

fn words(k: usize) -> usize {
    k.div_ceil(64)
}

fn set(bits: &mut [u64], k: usize) {
    bits[k / 64] |= 1 << (k % 64);
}

fn clear(bits: &mut [u64], k: usize) {
    bits[k / 64] &= !(1 << (k % 64));
}

/// Lowest index set in both `a` and `b`.
fn first_common(a: &[u64], b: &[u64]) -> Option<usize> {
    a.iter().zip(b).enumerate().find_map(|(w, (&x, &y))| {
        let z = x & y;
        (z != 0).then(|| w * 64 + z.trailing_zeros() as usize)
    })
}

/// Lowest index set in `bits`.
fn first(bits: &[u64]) -> Option<usize> {
    bits.iter().enumerate().find_map(|(w, &x)| (x != 0).then(|| w * 64 + x.trailing_zeros() as usize))
}

/// Indices set in `bits`.
fn ones(bits: &[u64]) -> impl Iterator<Item = usize> + '_ {
    bits.iter().enumerate().flat_map(|(w, &x)| {
        let mut x = x;
        std::iter::from_fn(move || {
            (x != 0).then(|| {
                let k = x.trailing_zeros() as usize;
                x &= x - 1;
                w * 64 + k
            })
        })
    })
}

/// Solves the problem with supplies `a` (m), demands `b` (n) and costs `c` (row-major
/// m×n). The sums of `a` and `b` should agree; a rounding-level difference is left
/// unsent. Returns the cost, or `None` if more than `max_phases` phases were needed.
/// An empty side gives cost 0.
pub fn solve(a: &[f64], b: &[f64], c: &[u8], max_phases: usize, ws: &mut TransportWorkspace) -> Option<f64> {
    run(a, b, c, max_phases, false, ws).map(|_| cost(a.len(), b.len(), c, ws))
}

/// As [`solve`], also returning duals and flows (for certificates in tests).
pub fn solve_full(a: &[f64], b: &[f64], c: &[u8], max_phases: usize, ws: &mut TransportWorkspace) -> Option<Transport> {
    let (m, n) = (a.len(), b.len());
    let phases = run(a, b, c, max_phases, true, ws)?;
    if m == 0 || n == 0 {
        return Some(Transport { cost: 0.0, u: vec![0.0; m], v: vec![0.0; n], flows: vec![], phases });
    }
    let u = ws.pot[..m].iter().map(|&p| -p as f64).collect();
    let v = ws.pot[m..m + n].iter().map(|&p| p as f64).collect();
    let flows = (0..m * n).map(|k| (k / n, k % n, ws.flow[(k % n) * m + k / n])).filter(|&(_, _, x)| x > 0.0).collect();
    Some(Transport { cost: cost(m, n, c, ws), u, v, flows, phases })
}

/// Σ c x of the flows left in `ws`.
fn cost(m: usize, n: usize, c: &[u8], ws: &TransportWorkspace) -> f64 {
    if m == 0 || n == 0 {
        return 0.0;
    }
    (0..m).map(|i| (0..n).map(|j| ws.flow[j * m + i] * f64::from(c[i * n + j])).sum::<f64>()).sum()
}

/// Runs the phases, leaving flows (and, with `duals`, optimal potentials) in `ws`.
/// Returns the number of max-flow phases.
fn run(a: &[f64], b: &[f64], c: &[u8], max_phases: usize, duals: bool, ws: &mut TransportWorkspace) -> Option<usize> {
    let (m, n) = (a.len(), b.len());
    if m == 0 || n == 0 {
        return Some(0);
    }
    assert_eq!(c.len(), m * n, "transport: cost matrix must be m × n");
    let (wm, wn) = (words(m), words(n));
    let (s_node, t_node) = (m + n, m + n + 1);
    let total = a.iter().sum::<f64>().max(b.iter().sum::<f64>());
    let crumb = 1e-15 * total;
    let cmin = i64::from(*c.iter().min().expect("m, n > 0"));
    let cmax = i64::from(*c.iter().max().expect("m, n > 0"));

    ws.flow.clear();
    ws.flow.resize(m * n, 0.0);
    ws.left_a.clear();
    ws.left_a.extend_from_slice(a);
    ws.left_b.clear();
    ws.left_b.extend_from_slice(b);
    ws.holds.clear();
    ws.holds.resize(n * wm, 0);
    ws.admit.resize(m * wn, 0);
    ws.level.resize(m + n + 2, 0);
    // First phase: from p = 0, Dijkstra would give every source 0 and every sink and T
    // the least cost (all supply and demand open, no flow yet).
    ws.pot.clear();
    ws.pot.resize(m + n + 2, 0);
    ws.pot[m..].fill(cmin);
    ws.pot[s_node] = 0;

    let open = |ws: &TransportWorkspace| ws.left_a.iter().any(|&x| x > crumb) && ws.left_b.iter().any(|&x| x > crumb);
    let mut phases = 0;
    loop {
        let distance = ws.pot[t_node] - ws.pot[s_node];
        if distance >= cmax {
            // Every open source and sink are joined at cost max c with reduced cost 0:
            // send the rest directly (north-west corner), optimal with these duals.
            complete(m, crumb, ws);
            break;
        }
        if phases == max_phases {
            return None;
        }
        phases += 1;
        max_flow(m, n, wm, wn, c, crumb, ws);
        if !open(ws) {
            break;
        }
        if !duals && distance + 1 >= cmax {
            // The next distance is max c: no search needed for the cost alone.
            complete(m, crumb, ws);
            break;
        }
        shortest_paths(m, n, wm, c, crumb, ws)?;
    }
    Some(phases)
}

/// Sends the open supply to the open demand in index order.
fn complete(m: usize, crumb: f64, ws: &mut TransportWorkspace) {
    let (mut i, mut j) = (0, 0);
    let n = ws.left_b.len();
    while i < m && j < n {
        if ws.left_a[i] <= crumb {
            i += 1;
            continue;
        }
        if ws.left_b[j] <= crumb {
            j += 1;
            continue;
        }
        let q = ws.left_a[i].min(ws.left_b[j]);
        ws.flow[j * m + i] += q;
        ws.left_a[i] -= q;
        ws.left_b[j] -= q;
    }
}

/// Dijkstra from S on the integer reduced costs (buckets), then p += min(d, d_T).
fn shortest_paths(m: usize, n: usize, wm: usize, c: &[u8], crumb: f64, ws: &mut TransportWorkspace) -> Option<()> {
    let (s_node, t_node) = (m + n, m + n + 1);
    let TransportWorkspace { pot: p, dist, buckets, left_a, left_b, holds, .. } = ws;
    dist.clear();
    dist.resize(m + n + 2, u32::MAX);
    buckets.iter_mut().for_each(Vec::clear);
    fn relax(dist: &mut [u32], buckets: &mut Vec<Vec<u32>>, head: usize, d: u32, reduced: i64) {
        debug_assert!(reduced >= 0, "reduced costs stay non-negative");
        let nd = d + reduced as u32;
        if nd < dist[head] {
            dist[head] = nd;
            if buckets.len() <= nd as usize {
                buckets.resize_with(nd as usize + 1, Vec::new);
            }
            buckets[nd as usize].push(head as u32);
        }
    }
    relax(dist, buckets, s_node, 0, 0);
    let mut d = 0usize;
    'search: while d < buckets.len() {
        while let Some(v) = buckets[d].pop() {
            let v = v as usize;
            if dist[v] != d as u32 {
                continue; // a stale entry: v was reached more cheaply since
            }
            let du = d as u32;
            if v == t_node {
                break 'search;
            } else if v == s_node {
                for i in 0..m {
                    if left_a[i] > crumb {
                        relax(dist, buckets, i, du, p[s_node] - p[i]);
                    }
                }
            } else if v < m {
                let row = &c[v * n..(v + 1) * n];
                for (j, &cij) in row.iter().enumerate() {
                    relax(dist, buckets, m + j, du, i64::from(cij) + p[v] - p[m + j]);
                }
            } else {
                let j = v - m;
                if left_b[j] > crumb {
                    relax(dist, buckets, t_node, du, p[v] - p[t_node]);
                }
                for i in ones(&holds[j * wm..(j + 1) * wm]) {
                    relax(dist, buckets, i, du, p[v] - p[i] - i64::from(c[i * n + j]));
                }
            }
        }
        d += 1;
    }
    let dt = dist[t_node];
    if dt == u32::MAX {
        // Supply and demand are both open, so S → i → j → T exists: unreachable.
        return None;
    }
    for (p, &dv) in p.iter_mut().zip(dist.iter()) {
        *p += i64::from(dv.min(dt));
    }
    Some(())
}

/// Dinic's max flow on the admissible arcs (reduced cost 0, capacity left), on bit sets.
fn max_flow(m: usize, n: usize, wm: usize, wn: usize, c: &[u8], crumb: f64, ws: &mut TransportWorkspace) {
    let (s_node, t_node) = (m + n, m + n + 1);
    // Admissible transport arcs for the current potentials.
    let need = &ws.pot[m..m + n];
    for i in 0..m {
        let pi = ws.pot[i];
        let row = &c[i * n..(i + 1) * n];
        for (w, bits) in ws.admit[i * wn..(i + 1) * wn].iter_mut().enumerate() {
            let lo = 64 * w;
            let hi = (lo + 64).min(n);
            *bits = row[lo..hi]
                .iter()
                .zip(&need[lo..hi])
                .enumerate()
                .fold(0u64, |acc, (k, (&cij, &pj))| acc | (u64::from(i64::from(cij) + pi == pj) << k));
        }
    }
    ws.src_ok.clear();
    ws.src_ok.resize(wm, 0);
    for i in 0..m {
        if ws.pot[i] == ws.pot[s_node] {
            set(&mut ws.src_ok, i);
        }
    }
    ws.snk_ok.clear();
    ws.snk_ok.resize(wn, 0);
    for j in 0..n {
        if ws.pot[m + j] == ws.pot[t_node] {
            set(&mut ws.snk_ok, j);
        }
    }
    let is_set = |bits: &[u64], k: usize| bits[k / 64] >> (k % 64) & 1 == 1;
    loop {
        // Level graph: sources at odd levels 1, 3, ..., sinks at even levels 2, 4, ...
        ws.level.fill(u32::MAX);
        ws.src_at.clear();
        ws.snk_at.clear();
        ws.front.clear();
        ws.front.resize(wm, 0);
        for i in 0..m {
            if is_set(&ws.src_ok, i) && ws.left_a[i] > crumb {
                set(&mut ws.front, i);
                ws.level[i] = 1;
            }
        }
        let mut reached_t = None;
        let mut depth = 1u32;
        while ws.front.iter().any(|&x| x != 0) {
            ws.src_at.extend_from_slice(&ws.front);
            // Sinks first reached from this level's sources.
            ws.reach.clear();
            ws.reach.resize(wn, 0);
            for i in ones(&ws.front) {
                for (s, &a) in ws.reach.iter_mut().zip(&ws.admit[i * wn..(i + 1) * wn]) {
                    *s |= a;
                }
            }
            for j in 0..n {
                if is_set(&ws.reach, j) {
                    if ws.level[m + j] == u32::MAX {
                        ws.level[m + j] = depth + 1;
                    } else {
                        clear(&mut ws.reach, j);
                    }
                }
            }
            ws.snk_at.extend_from_slice(&ws.reach);
            if ones(&ws.reach).any(|j| is_set(&ws.snk_ok, j) && ws.left_b[j] > crumb) {
                reached_t = Some(depth + 2);
                break;
            }
            // Sources first reached back along flows.
            ws.front.fill(0);
            for j in ones(&ws.reach) {
                for (s, &h) in ws.front.iter_mut().zip(&ws.holds[j * wm..(j + 1) * wm]) {
                    *s |= h;
                }
            }
            for i in 0..m {
                if is_set(&ws.front, i) {
                    if ws.level[i] == u32::MAX {
                        ws.level[i] = depth + 2;
                    } else {
                        clear(&mut ws.front, i);
                    }
                }
            }
            depth += 2;
        }
        let Some(t_level) = reached_t else { break };
        ws.level[t_node] = t_level;
        // Blocking flow: depth-first from S along live nodes of the next level; dead
        // ends are removed from their level's set.
        ws.path.clear();
        let mut v = s_node;
        loop {
            if v == t_node {
                // Go on from the tail of the first arc the augmentation saturated.
                let e = augment(m, wm, wn, crumb, ws);
                v = ws.path[e] as usize;
                ws.path.truncate(e);
                continue;
            }
            let step = if v == s_node {
                first(&ws.src_at[..wm]) // the first live level-1 source
            } else if v < m {
                let l = (ws.level[v] as usize - 1) / 2;
                first_common(&ws.admit[v * wn..(v + 1) * wn], &ws.snk_at[l * wn..(l + 1) * wn]).map(|j| m + j)
            } else {
                let j = v - m;
                if ws.level[v] + 1 == t_level {
                    (is_set(&ws.snk_ok, j) && ws.left_b[j] > crumb).then_some(t_node)
                } else {
                    let l = ws.level[v] as usize / 2;
                    if (l + 1) * wm <= ws.src_at.len() {
                        first_common(&ws.holds[j * wm..(j + 1) * wm], &ws.src_at[l * wm..(l + 1) * wm])
                    } else {
                        None
                    }
                }
            };
            match step {
                Some(w) => {
                    ws.path.push(v as u32);
                    v = w;
                }
                None => {
                    if v == s_node {
                        break;
                    }
                    kill(m, wm, wn, v, ws);
                    v = ws.path.pop().expect("a node other than S was reached by an arc") as usize;
                }
            }
        }
    }
}

/// Removes node `v` from its level's live set.
fn kill(m: usize, wm: usize, wn: usize, v: usize, ws: &mut TransportWorkspace) {
    if v < m {
        let l = (ws.level[v] as usize - 1) / 2;
        clear(&mut ws.src_at[l * wm..(l + 1) * wm], v);
    } else {
        let l = (ws.level[v] as usize - 2) / 2;
        clear(&mut ws.snk_at[l * wn..(l + 1) * wn], v - m);
    }
}

/// Pushes the bottleneck capacity along `ws.path` (S, i, j, i', j', ..., the last sink)
/// to T and removes what it saturates: an exhausted source or sink, a flow that fell
/// to zero (the bottleneck is left at exactly 0, as x − x = 0 in floating point).
/// Returns the position in the path of the tail of the first saturated arc.
fn augment(m: usize, wm: usize, wn: usize, crumb: f64, ws: &mut TransportWorkspace) -> usize {
    let path = std::mem::take(&mut ws.path);
    debug_assert!(path.len() >= 3 && path.len() % 2 == 1);
    let first = path[1] as usize;
    let last = path[path.len() - 1] as usize - m;
    let mut theta = ws.left_a[first].min(ws.left_b[last]);
    // Reverse arcs sink j → source i carry flow(i, j) at most.
    for k in (2..path.len() - 1).step_by(2) {
        let (j, i) = (path[k] as usize - m, path[k + 1] as usize);
        theta = theta.min(ws.flow[j * m + i]);
    }
    let mut saturated = usize::MAX;
    ws.left_a[first] -= theta;
    if ws.left_a[first] <= crumb {
        kill(m, wm, wn, first, ws);
        saturated = 0;
    }
    ws.left_b[last] -= theta;
    if ws.left_b[last] <= crumb {
        kill(m, wm, wn, m + last, ws);
        saturated = saturated.min(path.len() - 1);
    }
    for k in (1..path.len()).step_by(2) {
        let (i, j) = (path[k] as usize, path[k + 1] as usize - m);
        ws.flow[j * m + i] += theta;
        set(&mut ws.holds[j * wm..(j + 1) * wm], i);
        if k + 2 < path.len() {
            let i2 = path[k + 2] as usize;
            let f = &mut ws.flow[j * m + i2];
            *f -= theta;
            if *f <= crumb {
                clear(&mut ws.holds[j * wm..(j + 1) * wm], i2);
                saturated = saturated.min(k + 1);
            }
        }
    }
    ws.path = path;
    // The bottleneck is exactly 0 afterwards; should rounding leave it a crumb above,
    // restart from S.
    if saturated == usize::MAX { 0 } else { saturated }
}
