"""Times activeforce from Python against the Python references on the same graphs, in one
script, and writes the tables `cargo xtask bench-report` renders into docs/performance.md:

* target/bench-report/reference/python-persistence.json: activeforce.persistence vs GUDHI
  (SimplexTree.insert_batch, expansion(2), compute_persistence: its fastest documented
  input path) and ripser.py's sparse-matrix path, on the topology crate's benchmark graphs
  (random geometric graphs in a periodic box, density 1, mean degree 28, smooth and uniform
  weights, seed 7), N = 1,000 and 20,000.
* target/bench-report/reference/python-descriptors.json: activeforce.descriptors (every
  descriptor and the node metrics, Louvain included) vs NetworkX on its deterministic set
  (everything but Louvain, which draws other random numbers, and Ollivier-Ricci, which
  NetworkX lacks), on the same kind of graph.

* target/bench-report/reference/python-egnn.json (with --egnn-model, e.g.
  out/paper/pinn/egnn): the trained EGNN's forward pass, activeforce.EgnnModel.forward
  vs the same network written in PyTorch (gathers, matrix products and index_add_, under
  torch.inference_mode) with the same weights, on jittered-lattice configurations at
  density 1 (N = 10,000 and 100,000 by default); wall-clock medians over alternating
  rounds, both on --threads threads, and the largest pair-force difference.

Times are CPU seconds (time.process_time, all threads of the process) of calls on the same
graph, as a training loop would call them: for persistence the median over --repeat rounds
(halved above N = 5,000, at least 3), each round timing ours three times and each reference
once, so that all sample the same load of the machine; for the descriptors the median of
--repeat calls (one NetworkX call above N = 1,000). Each reference's
diagram is checked against ours (bar counts per dimension). Run from the repository root
after `pip install ./python`, with gudhi, ripser, scipy and networkx installed:

    python python/bench/compare.py [--sizes 1000,20000] [--descriptor-sizes 1000]
        [--repeat K] [--quick] [--out target/bench-report/reference]

RAYON_NUM_THREADS defaults to 1 here (one thread, as the references use), or to
--threads when given (PyTorch then uses as many). Set
OPENBLAS_CORETYPE/OPENBLAS_L2_SIZE as needed before running: they change numpy's kernels
(NetworkX's spectral descriptors use them).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

_threads = [a.split("=", 1)[1] for a in sys.argv if a.startswith("--threads=")]
_threads += [sys.argv[k + 1] for k, a in enumerate(sys.argv[:-1]) if a == "--threads"]
os.environ.setdefault("RAYON_NUM_THREADS", _threads[0] if _threads else "1")

import numpy as np  # noqa: E402

import activeforce as af  # noqa: E402


def timed(call, repeat):
    """The last result of `repeat` calls and the median CPU seconds of one call."""
    times = []
    res = None
    for _ in range(repeat):
        t = time.process_time()
        res = call()
        times.append(time.process_time() - t)
    return res, float(np.median(times))


def fmt(seconds):
    """Seconds as a short string with a unit (s, ms, µs)."""
    if seconds >= 1:
        return f"{seconds:.3g} s"
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.3g} ms"
    return f"{seconds * 1e6:.3g} µs"


def clean(pairs, min_len):
    """The bars longer than min_len, sorted (float32 rounding can make or unmake bars of length ~0)."""
    return sorted((float(b), float(e)) for b, e in pairs if abs(e - b) > min_len)


# ---------------------------------------------------------------- persistence


def ours_persistence(g):
    """A call of activeforce.persistence on g, returning the bar counts per dimension."""
    def call():
        """One call; the bar counts per dimension."""
        d = af.persistence(g.n, g.i, g.j, g.w)
        return [int((d.dim == k).sum()) for k in (0, 1)]

    return call


def gudhi_persistence(g):
    """A call of GUDHI on g (d = 1 - w, vertices at 0), returning the bar counts per dimension."""
    import gudhi

    n, i, j, w = g.n, g.i.astype(np.int64), g.j.astype(np.int64), g.w

    def call():
        """Build the flag complex, compute its persistence; the bar counts per dimension."""
        st = gudhi.SimplexTree()
        st.insert_batch(np.arange(n).reshape(1, n), np.zeros(n))
        st.insert_batch(np.vstack([i, j]), 1.0 - w)
        st.expansion(2)
        st.compute_persistence(homology_coeff_field=2, persistence_dim_max=False)
        return [len(clean(st.persistence_intervals_in_dimension(k), 1e-12)) for k in (0, 1)]

    return call


def ripser_persistence(g):
    """A call of ripser.py on g's sparse distance matrix, returning the bar counts per dimension."""
    from ripser import ripser
    from scipy.sparse import coo_matrix

    n = g.n
    rows = np.concatenate([g.i, np.arange(n)])
    cols = np.concatenate([g.j, np.arange(n)])
    vals = np.concatenate([1.0 - g.w, np.zeros(n)])
    mat = coo_matrix((vals, (rows, cols)), shape=(n, n))

    def call():
        """One call; the bar counts per dimension."""
        res = ripser(mat, maxdim=1, distance_matrix=True)
        return [len(clean(res["dgms"][k], 1e-6)) for k in (0, 1)]

    return call


def bench_persistence(sizes, repeat, skip):
    """Rounds of (ours x 3, each reference once), so that every tool samples the same load
    of the machine; the medians over the rounds."""
    rows = []
    for n in sizes:
        for kind in ("smooth", "uniform"):
            g = af.random_geometric_graph(n, 28.0, kind, seed=7)
            rounds = repeat if n <= 5000 else max(3, repeat // 2)
            tools = {"ours": ours_persistence(g)}
            if "gudhi" not in skip:
                tools["gudhi"] = gudhi_persistence(g)
            if "ripser" not in skip:
                tools["ripser"] = ripser_persistence(g)
            times = {name: [] for name in tools}
            counts = {}
            tools["ours"]()  # first call: the buffers are allocated once per thread
            for _ in range(rounds):
                for name, call in tools.items():
                    for _ in range(3 if name == "ours" else 1):
                        t = time.process_time()
                        counts[name] = call()
                        times[name].append(time.process_time() - t)
            med = {name: float(np.median(v)) for name, v in times.items()}
            row = {"graph": f"N = {n:,} {kind}", "edges": len(g.w), "ours": med["ours"]}
            for name in tools:
                if name == "ours":
                    continue
                # ripser.py works in float32 and may drop bars shorter than 1e-6.
                ok = counts[name] == counts["ours"] if name == "gudhi" else counts[name][1] <= counts["ours"][1]
                row[name] = med[name]
                row[name + "_same"] = ok
                print(
                    f"N={n:6d} {kind:8s} ours {fmt(med['ours']):>9s}  {name} {fmt(med[name]):>9s}  "
                    f"ratio {med[name] / med['ours']:6.1f}  bars ours {counts['ours']} {name} {counts[name]}",
                    flush=True,
                )
            rows.append(row)
    return rows


# ---------------------------------------------------------------- descriptors


def networkx_deterministic(n, i, j, w):
    """NetworkX's values of the deterministic descriptors and node metrics."""
    import networkx as nx
    import scipy.sparse.linalg as sla

    G = nx.Graph()
    G.add_nodes_from(range(n))
    G.add_weighted_edges_from(zip(i.tolist(), j.tolist(), w.tolist()))
    out = {}
    degs = [d for _, d in G.degree()]
    out["mean_degree"] = 2 * G.number_of_edges() / n
    out["median_degree"] = float(np.median(degs))
    out["avg_clustering"] = nx.average_clustering(G)
    out["avg_clustering_weighted"] = nx.average_clustering(G, weight="weight")
    out["assortativity"] = nx.degree_assortativity_coefficient(G)
    conn = nx.is_connected(G)
    out["spectral_gap"] = nx.normalized_laplacian_spectrum(G, weight=None)[1] if conn else 0.0
    out["spectral_gap_weighted"] = nx.normalized_laplacian_spectrum(G, weight="weight")[1] if conn else 0.0
    out["algebraic_connectivity"] = nx.algebraic_connectivity(G, weight=None) if conn else 0.0
    out["interaction_strength"] = G.size(weight="weight")
    out["triangles"] = sum(nx.triangles(G).values()) // 3
    comps = list(nx.connected_components(G))
    cc = max(comps, key=lambda c: (len(c), -min(c)))
    H = G if len(cc) == n else G.subgraph(cc).copy()
    out["avg_shortest_path"] = nx.average_shortest_path_length(H)
    out["components"] = len(comps)
    out["largest_component"] = len(cc)
    out["rich_club"] = nx.rich_club_coefficient(G, normalized=False).get(round(out["mean_degree"]), float("nan"))
    out["clustering"] = nx.clustering(G)
    out["closeness"] = nx.closeness_centrality(G)
    out["betweenness"] = nx.betweenness_centrality(G)
    out["eigenvector"] = nx.eigenvector_centrality(G, max_iter=1000)
    lam = sla.eigsh(nx.to_scipy_sparse_array(G, weight=None, dtype=float), k=1, which="LA")[0][0]
    out["katz"] = nx.katz_centrality(G, alpha=0.9 / lam, beta=1.0, weight=None, max_iter=1000)
    return out


def bench_descriptors(sizes, repeat):
    """activeforce.descriptors (node metrics on) vs NetworkX's deterministic set per size."""
    rows = []
    for n in sizes:
        g = af.random_geometric_graph(n, 28.0, "smooth", seed=7)
        d, ours = timed(lambda: af.descriptors(g.n, g.i, g.j, g.w, node_metrics=True), max(repeat, 3))
        reps = repeat if n <= 1000 else 1
        ref, secs = timed(lambda: networkx_deterministic(g.n, g.i, g.j, g.w), reps)
        worst = 0.0
        for name in ("mean_degree", "avg_clustering", "assortativity", "spectral_gap", "triangles", "avg_shortest_path"):
            worst = max(worst, abs(float(d[name]) - float(ref[name])))
        for name in ("clustering", "closeness", "betweenness"):
            worst = max(worst, float(np.max(np.abs(d["node_metrics"][name] - [ref[name][v] for v in range(n)]))))
        print(
            f"N={n:6d} descriptors ours {fmt(ours):>9s}  networkx {fmt(secs):>9s}  ratio {secs / ours:6.1f}  "
            f"max |diff| {worst:.2e}",
            flush=True,
        )
        rows.append({"graph": f"N = {n:,} smooth", "edges": len(g.w), "ours": ours, "networkx": secs, "diff": worst})
    return rows


# ---------------------------------------------------------------- main


def lattice(n, seed):
    """N positions at density 1: N sites drawn from a k x k square lattice (k = ceil(sqrt N))
    jittered by up to 0.3 spacings, so no two are closer than 0.4 spacings; uniform angles."""
    rng = np.random.default_rng(seed)
    side = float(np.sqrt(n))
    k = int(np.ceil(side - 1e-9))
    spacing = side / k
    g = np.stack(np.meshgrid(np.arange(k), np.arange(k), indexing="ij"), -1).reshape(-1, 2).astype(float)
    g = g[rng.choice(len(g), size=n, replace=False)]
    pos = ((g + 0.5 + rng.uniform(-0.3, 0.3, size=g.shape)) * spacing) % side
    return pos, rng.uniform(-np.pi, np.pi, size=n), side


def torch_egnn(weights, layers):
    """The EGNN's forward pass (crates/egnn/src/model.rs) in PyTorch, weights from
    EgnnModel.weights()."""
    import torch

    w = {k: torch.from_numpy(np.asarray(v)) if isinstance(v, np.ndarray) else v for k, v in weights.items()}
    mean = w["feature_mean"].to(torch.float64)
    std = w["feature_std"].to(torch.float64)

    def lin(name, x):
        return x @ w[name + ".weight"] + w[name + ".bias"]

    def forward(theta, i, j, dx, dy):
        n, p = theta.shape[0], i.shape[0]
        recv, send = torch.cat([i, j]), torch.cat([j, i])
        d = torch.stack([dx, dy], 1)
        d = torch.cat([d, -d])
        r2 = (d * d).sum(1)
        unit = d * r2.rsqrt()[:, None]
        c, s = torch.cos(theta), torch.sin(theta)
        cr = c[recv] * unit[:, 0] + s[recv] * unit[:, 1]
        cs = c[send] * unit[:, 0] + s[send] * unit[:, 1]
        ee = c[recv] * c[send] + s[recv] * s[send]
        feats = ((torch.stack([r2, 1.0 / r2, cr, cs, ee], 1) - mean) / std).to(torch.float32)
        h = w["embedding"].expand(n, -1)
        m = None
        for l in range(layers):
            q = f"layers.{l}."
            pre = lin(q + "receiver", h)[recv] + (h @ w[q + "sender.weight"])[send] + feats @ w[q + "attributes.weight"]
            m = torch.relu(lin(q + "message", torch.relu(pre)))
            agg = torch.zeros_like(h).index_add_(0, recv, m) / w["mean_degree"]
            u = torch.relu(agg @ w[q + "node_aggregate.weight"] + lin(q + "node_self", h))
            h = lin(q + "node_out", u) + h
        phi = lin("force_out", torch.relu(lin("force_hidden", m)))
        mag = (phi[:p] + phi[p:]) * (0.5 * w["pair_scale"])
        pair = unit[:p].to(torch.float32) * mag
        inter = torch.zeros(n, 2).index_add_(0, recv, torch.cat([pair, -pair]))
        e = torch.stack([c, s], 1).to(torch.float32)
        return pair, inter + e * (lin("propulsion", h) * w["force_scale"])

    return forward


def bench_egnn(model_dir, sizes, repeat, threads):
    """EgnnModel.forward vs the PyTorch network, wall-clock medians over alternating rounds."""
    import torch

    torch.set_num_threads(threads)
    model = af.EgnnModel(model_dir)
    weights = model.weights()
    layers = len({k.split(".")[1] for k in weights if k.startswith("layers.")})
    forward = torch_egnn(weights, layers)
    rows = []
    for n in sizes:
        pos, theta, side = lattice(n, 11)
        nb = af.neighbours(pos, side, 3.0)
        args = (theta, nb.i, nb.j, nb.dx, nb.dy)
        targs = (
            torch.from_numpy(theta),
            torch.from_numpy(nb.i.astype(np.int64)),
            torch.from_numpy(nb.j.astype(np.int64)),
            torch.from_numpy(nb.dx),
            torch.from_numpy(nb.dy),
        )
        ours_t, torch_t = [], []
        ours = theirs = None
        for _ in range(repeat):
            t = time.perf_counter()
            ours = model.forward(*args)
            ours_t.append(time.perf_counter() - t)
            t = time.perf_counter()
            with torch.inference_mode():
                theirs = forward(*targs)
            torch_t.append(time.perf_counter() - t)
        pair = theirs[0].numpy().astype(np.float64)
        diff = float(np.abs(ours["pair_force"] - pair).max() / np.abs(pair).max())
        fdiff = float(np.abs(ours["force"] - theirs[1].numpy()).max() / np.abs(theirs[1].numpy()).max())
        rows.append(
            {
                "n": n,
                "edges": 2 * len(nb.i),
                "ours": float(np.median(ours_t)),
                "torch": float(np.median(torch_t)),
                "diff": max(diff, fdiff),
            }
        )
        print(f"egnn N={n}: activeforce {fmt(rows[-1]['ours'])}, PyTorch {fmt(rows[-1]['torch'])}, rel diff {rows[-1]['diff']:.1e}")
    return rows, model.label, torch.__version__


def main():
    """Parses the options, runs both benchmarks and writes the JSON tables."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sizes", default="1000,20000", help="persistence graph sizes")
    p.add_argument("--descriptor-sizes", default="1000", help="descriptor graph sizes (NetworkX is O(N E))")
    p.add_argument("--repeat", type=int, default=5, help="rounds (persistence) or calls (descriptors) per measurement")
    p.add_argument("--quick", action="store_true", help="N = 1,000 only, 3 calls")
    p.add_argument("--skip", default="", help="comma-separated: gudhi, ripser, networkx")
    p.add_argument("--out", default="target/bench-report/reference", help="where the JSON tables go")
    p.add_argument("--only", choices=["all", "python", "egnn"], default="all",
                   help="python: persistence and descriptors; egnn: the forward pass only")
    p.add_argument("--egnn-model", default="", help="an EGNN checkpoint directory (e.g. out/paper/pinn/egnn)")
    p.add_argument("--egnn-sizes", default="10000,100000", help="particle counts of the forward-pass comparison")
    p.add_argument("--threads", type=int, default=None, help="threads of both sides (default: RAYON_NUM_THREADS or 1)")
    a = p.parse_args()
    sizes = [int(s) for s in a.sizes.split(",") if s]
    dsizes = [int(s) for s in a.descriptor_sizes.split(",") if s]
    repeat = a.repeat
    if a.quick:
        sizes, dsizes, repeat = [1000], [1000], 3
    skip = {s for s in a.skip.split(",") if s}
    command = "python python/bench/compare.py " + " ".join(sys.argv[1:])
    where = f"activeforce {af.__version__}, Python {platform.python_version()}, RAYON_NUM_THREADS={os.environ['RAYON_NUM_THREADS']}"
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)

    if a.egnn_model and a.only in ("all", "egnn"):
        threads = int(os.environ["RAYON_NUM_THREADS"])
        erows, label, tv = bench_egnn(a.egnn_model, [int(s) for s in a.egnn_sizes.split(",") if s], max(repeat, 3), threads)
        table = {
            "title": f"Python: the trained EGNN's forward pass ({label}), activeforce.EgnnModel vs PyTorch {tv} "
            f"(wall time, median; {threads} thread(s) each; {where})",
            "command": command.strip(),
            "columns": ["particles", "directed edges", "activeforce", "PyTorch", "PyTorch / activeforce", "max rel. difference"],
            "rows": [
                [r["n"], r["edges"], fmt(r["ours"]), fmt(r["torch"]), round(r["torch"] / r["ours"], 2), f"{r['diff']:.1e}"]
                for r in erows
            ],
        }
        (out / "python-egnn.json").write_text(json.dumps(table, indent=1, ensure_ascii=False) + "\n")
        print(f"wrote {out}/python-egnn.json")
    if a.only == "egnn":
        return

    rows = bench_persistence(sizes, repeat, skip)
    table = {
        "title": f"Python: activeforce.persistence vs GUDHI and ripser.py (CPU time, median; {where})",
        "command": command.strip(),
        "columns": ["graph", "edges", "activeforce", "GUDHI", "GUDHI / activeforce", "ripser.py", "ripser.py / activeforce"],
        "rows": [
            [
                r["graph"],
                r["edges"],
                fmt(r["ours"]),
                fmt(r["gudhi"]) if "gudhi" in r else "-",
                round(r["gudhi"] / r["ours"], 1) if "gudhi" in r else "-",
                fmt(r["ripser"]) if "ripser" in r else "-",
                round(r["ripser"] / r["ours"], 1) if "ripser" in r else "-",
            ]
            for r in rows
        ],
    }
    (out / "python-persistence.json").write_text(json.dumps(table, indent=1, ensure_ascii=False) + "\n")

    if "networkx" not in skip and dsizes:
        drows = bench_descriptors(dsizes, repeat)
        table = {
            "title": "Python: activeforce.descriptors (all descriptors and node metrics) vs NetworkX's "
            f"deterministic set (CPU time, median; {where})",
            "command": command.strip(),
            "columns": ["graph", "edges", "activeforce", "NetworkX", "NetworkX / activeforce", "max |difference|"],
            "rows": [
                [r["graph"], r["edges"], fmt(r["ours"]), fmt(r["networkx"]), round(r["networkx"] / r["ours"], 1), f"{r['diff']:.1e}"]
                for r in drows
            ],
        }
        (out / "python-descriptors.json").write_text(json.dumps(table, indent=1, ensure_ascii=False) + "\n")
    print(f"wrote {out}/python-persistence.json" + ("" if "networkx" in skip else " and python-descriptors.json"))


if __name__ == "__main__":
    main()
