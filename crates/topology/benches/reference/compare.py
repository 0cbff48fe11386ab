"""Compare topology's diagrams with GUDHI (exact, double), giotto-ph and ripser.py (both
float32) on a graph written by `cargo run --release -p topology --example export`, and time
each on one thread (CPU seconds, median of K calls on the same graph, as a training loop
would call it; each tool's fastest documented input path: a scipy sparse matrix for
giotto-ph and ripser.py, `SimplexTree.insert_batch` for GUDHI).

Superlevel filtration in p = w  <->  sublevel filtration in d = 1 - w: vertices at d = 0,
edge at 1 - w, triangles at their largest d. A bar (b, d) of topology is (1 - b, 1 - d)
there, essential bars have death inf.

usage: python compare.py DIR [--no-gudhi] [--no-gph] [--no-ripser] [--repeat K]
"""
import json
import sys
import time

import numpy as np


def load(dirname):
    g = np.loadtxt(f"{dirname}/graph.csv", delimiter=",", skiprows=1)
    i, j, w, n = g[:, 0].astype(int), g[:, 1].astype(int), g[:, 2], int(g[0, 3])
    d = np.loadtxt(f"{dirname}/diagram.csv", delimiter=",", skiprows=1, ndmin=2)
    return n, i, j, w, d


def ours(d, dim, min_len):
    sel = d[d[:, 0] == dim]
    births = 1.0 - sel[:, 1]
    deaths = np.where(sel[:, 3] == 1, np.inf, 1.0 - sel[:, 2])
    return clean(zip(births, deaths), min_len)


def clean(pairs, min_len):
    """Bars longer than min_len (rounding of 1 - w, or float32, can turn a bar of
    length ~1e-17 or ~1e-8 into zero and back)."""
    return sorted((float(b), float(e)) for b, e in pairs if abs(e - b) > min_len)


def same(a, b, tol):
    """Essential and finite bars compared separately (float32 rounding may reorder a
    finite and an essential bar of nearly equal birth)."""
    ea, eb = [p for p in a if np.isinf(p[1])], [p for p in b if np.isinf(p[1])]
    fa, fb = [p for p in a if not np.isinf(p[1])], [p for p in b if not np.isinf(p[1])]
    ok1, m1 = same_sorted(ea, eb, tol)
    ok2, m2 = same_sorted(fa, fb, tol)
    return ok1 and ok2, f"essential {m1}; finite {m2}"


def same_marginals(a, b, tol):
    """Sorted births and sorted deaths within tol: robust to float32 reordering bars of
    nearly equal birth, used for giotto-ph."""
    if len(a) != len(b):
        return False, f"{len(a)} vs {len(b)} bars"
    worst = 0.0
    for k in (0, 1):
        x = np.sort([p[k] for p in a])
        y = np.sort([p[k] for p in b])
        fin = ~np.isinf(x)
        if (np.isinf(x) != np.isinf(y)).any():
            return False, "essential mismatch"
        if fin.any():
            worst = max(worst, float(np.max(np.abs(x[fin] - y[fin]))))
    return worst <= tol, f"max |diff| {worst:.3g}"


def same_sorted(a, b, tol):
    if len(a) != len(b):
        return False, f"{len(a)} vs {len(b)} bars"
    worst = 0.0
    for (x, y), (u, v) in zip(a, b):
        if np.isinf(y) != np.isinf(v):
            return False, "essential mismatch"
        worst = max(worst, abs(x - u), 0.0 if np.isinf(y) else abs(y - v))
    return worst <= tol, f"max |diff| {worst:.3g}"


def sparse_distances(n, i, j, w):
    """The graph as a sparse distance matrix d = 1 - w, vertices born at 0 (its diagonal)."""
    from scipy.sparse import coo_matrix

    rows = np.concatenate([i, np.arange(n)])
    cols = np.concatenate([j, np.arange(n)])
    vals = np.concatenate([1.0 - w, np.zeros(n)])
    return coo_matrix((vals, (rows, cols)), shape=(n, n))


def timed(call, repeat):
    """The last result of `repeat` calls and the median CPU seconds of one call."""
    times = []
    for _ in range(repeat):
        t = time.process_time()
        res = call()
        times.append(time.process_time() - t)
    return res, float(np.median(times))


def run_gph(n, i, j, w, repeat):
    from gph import ripser_parallel

    mat = sparse_distances(n, i, j, w)
    res, secs = timed(
        lambda: ripser_parallel(mat, metric="precomputed", maxdim=1, n_threads=1, collapse_edges=False), repeat
    )
    return [clean(res["dgms"][k], 1e-6) for k in (0, 1)], secs


def run_ripser(n, i, j, w, repeat):
    from ripser import ripser

    mat = sparse_distances(n, i, j, w)
    res, secs = timed(lambda: ripser(mat, maxdim=1, distance_matrix=True), repeat)
    return [clean(res["dgms"][k], 1e-6) for k in (0, 1)], secs


def run_gudhi(n, i, j, w, repeat):
    import gudhi

    def call():
        st = gudhi.SimplexTree()
        st.insert_batch(np.arange(n).reshape(1, n), np.zeros(n))
        st.insert_batch(np.vstack([i, j]), 1.0 - w)
        st.expansion(2)
        st.compute_persistence(homology_coeff_field=2, persistence_dim_max=False)
        return [st.persistence_intervals_in_dimension(k) for k in (0, 1)]

    res, secs = timed(call, repeat)
    return [clean(res[k], 1e-12) for k in (0, 1)], secs


def main():
    dirname = sys.argv[1]
    repeat = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 3
    n, i, j, w, d = load(dirname)
    out = {"n": n, "edges": len(w), "repeat": repeat}
    if "--no-gph" not in sys.argv:
        dg, secs = run_gph(n, i, j, w, repeat)
        out["giotto_ph_seconds"] = secs
        out["giotto_ph_same"] = [same_marginals(ours(d, k, 1e-6), dg[k], 2e-7) for k in (0, 1)]
    if "--no-ripser" not in sys.argv:
        dg, secs = run_ripser(n, i, j, w, repeat)
        out["ripser_seconds"] = secs
        out["ripser_same"] = [same_marginals(ours(d, k, 1e-6), dg[k], 2e-7) for k in (0, 1)]
    if "--no-gudhi" not in sys.argv:
        dg, secs = run_gudhi(n, i, j, w, repeat)
        out["gudhi_seconds"] = secs
        out["gudhi_same"] = [same(ours(d, k, 1e-12), dg[k], 1e-12) for k in (0, 1)]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
