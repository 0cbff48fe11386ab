"""Single-thread CPU timings of python-igraph (and with --networkx, NetworkX on the full
set of descriptors the analysis computes, less Ollivier-Ricci, which NetworkX lacks) on
periodic random geometric graphs like the criterion benches' (density 1, mean degree 28).

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
        python crates/analysis/benches/reference/igraph_timing.py 1000 5000 [--networkx] [--edges DIR]

With --edges DIR the graphs are read from DIR/rgg_N.csv (written by the Rust example
descriptors_cputime), so both sides time the same graphs. --only NAME times the igraph
rows whose name starts with NAME; --repeat K prints the median of K calls of each.
"""
import sys, time
import numpy as np
from scipy.spatial import cKDTree
import igraph as ig

def rgg(n, seed=42):
    rng = np.random.default_rng(seed)
    side = np.sqrt(n)
    pts = rng.random((n, 2)) * side
    pairs = cKDTree(pts, boxsize=side).query_pairs(np.sqrt(28 / np.pi), output_type="ndarray")
    w = 1.0 - rng.random(len(pairs))
    return n, pairs, w

def t(f):
    t0 = time.process_time(); f(); return time.process_time() - t0

def load(n, path):
    data = np.loadtxt(path, delimiter=",", ndmin=2)
    return n, data[:, :2].astype(np.int64), data[:, 2]

def option(name, default=None):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default

edges_dir = option("--edges")
only = option("--only", "")
repeat = int(option("--repeat", "1"))
valued = ("--edges", "--only", "--repeat")
sizes = [a for i, a in enumerate(sys.argv[1:], 1) if not a.startswith("--") and sys.argv[i - 1] not in valued]
for arg in sizes:
    n, pairs, w = load(int(arg), f"{edges_dir}/rgg_{arg}.csv") if edges_dir else rgg(int(arg))
    g = ig.Graph(n=n, edges=pairs.tolist()); g.es["weight"] = w
    rows = {
        "betweenness": lambda: g.betweenness(),
        "closeness": lambda: g.closeness(),
        "avg_shortest_path": lambda: g.average_path_length(),
        "clustering (local + avg)": lambda: g.transitivity_local_undirected(mode="zero"),
        "weighted clustering (Barrat)": lambda: g.transitivity_local_undirected(mode="zero", weights="weight"),
        "triangles": lambda: len(g.list_triangles()),
        "assortativity": lambda: g.assortativity_degree(),
        "louvain (one seed)": lambda: g.community_multilevel(weights="weight"),
        "eigenvector": lambda: g.eigenvector_centrality(),
        "components": lambda: g.connected_components(),
    }
    if n <= 5000:  # O(n^3) and n^2 memory: hours and 3 GB at n = 20,000
        rows["laplacian spectrum (dense, numpy)"] = lambda: np.linalg.eigvalsh(np.array(g.laplacian(normalized="symmetric")))
    total = 0.0
    for name, f in rows.items():
        if not name.startswith(only):
            continue
        s = sorted(t(f) for _ in range(repeat))[repeat // 2]; total += s
        print(f"N={n:6d} igraph {name:36s} {s:9.4f} s")
    print(f"N={n:6d} igraph total {total:9.4f} s  ({g.ecount()} edges)")
    if "--networkx" in sys.argv:
        import networkx as nx
        import scipy.sparse.linalg as sla
        G = nx.Graph(); G.add_nodes_from(range(n)); G.add_weighted_edges_from((int(a), int(b), x) for (a, b), x in zip(pairs, w))
        def lcc_path():
            # A subgraph view would slow NetworkX down several times over: copy it.
            H = G if nx.is_connected(G) else G.subgraph(max(nx.connected_components(G), key=len)).copy()
            return nx.average_shortest_path_length(H)
        def louvain_all():
            # The analysis default: 5 seeds, weighted and unweighted, and the modularity of each.
            for s in range(5):
                for wt in ("weight", None):
                    c = nx.community.louvain_communities(G, weight=wt, seed=s)
                    nx.community.modularity(G, c, weight=wt)
        def katz():
            lam = sla.eigsh(nx.to_scipy_sparse_array(G, weight=None, dtype=float), k=1, which="LA")[0][0]
            return nx.katz_centrality(G, alpha=0.9 / lam, beta=1.0, weight=None, max_iter=1000)
        def gap(weight):
            ev = np.linalg.eigvalsh(nx.normalized_laplacian_matrix(G, weight=weight).toarray())
            return ev[1]
        rows = {
            "betweenness": lambda: nx.betweenness_centrality(G),
            "closeness": lambda: nx.closeness_centrality(G),
            "avg_shortest_path (largest component)": lcc_path,
            "clustering": lambda: nx.average_clustering(G),
            "weighted clustering": lambda: nx.average_clustering(G, weight="weight"),
            "triangles": lambda: sum(nx.triangles(G).values()) // 3,
            "assortativity": lambda: nx.degree_assortativity_coefficient(G),
            "components": lambda: [len(c) for c in nx.connected_components(G)],
            "rich club (unnormalised)": lambda: nx.rich_club_coefficient(G, normalized=False),
            "louvain (5 seeds x 2 weightings + modularity)": louvain_all,
            "eigenvector": lambda: nx.eigenvector_centrality(G, max_iter=1000),
            "katz (alpha = 0.9 / lambda_max)": katz,
            "algebraic_connectivity": lambda: nx.algebraic_connectivity(G, weight=None),
            "spectral gap (dense, unweighted)": lambda: gap(None),
            "spectral gap (dense, weighted)": lambda: gap("weight"),
        }
        total = 0.0
        for name, f in rows.items():
            s = t(f); total += s
            print(f"N={n:6d} networkx {name:44s} {s:9.4f} s")
        print(f"N={n:6d} networkx total (full set without Ollivier-Ricci) {total:9.4f} s")
