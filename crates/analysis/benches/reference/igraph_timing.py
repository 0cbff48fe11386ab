"""Single-thread timings of python-igraph (and optionally NetworkX) on periodic random
geometric graphs like the criterion benches' (density 1, mean degree 28).

    python crates/analysis/benches/reference/igraph_timing.py 1000 5000 [--networkx]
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

for arg in [a for a in sys.argv[1:] if not a.startswith("--")]:
    n, pairs, w = rgg(int(arg))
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
        "laplacian spectrum (dense, numpy)": lambda: np.linalg.eigvalsh(np.array(g.laplacian(normalized="symmetric"))),
    }
    total = 0.0
    for name, f in rows.items():
        s = t(f); total += s
        print(f"N={n:6d} igraph {name:36s} {s:9.4f} s")
    print(f"N={n:6d} igraph total {total:9.4f} s  ({g.ecount()} edges)")
    if "--networkx" in sys.argv:
        import networkx as nx
        G = nx.Graph(); G.add_nodes_from(range(n)); G.add_weighted_edges_from((int(a), int(b), x) for (a, b), x in zip(pairs, w))
        rows = {
            "betweenness": lambda: nx.betweenness_centrality(G),
            "closeness": lambda: nx.closeness_centrality(G),
            "avg_shortest_path": lambda: nx.average_shortest_path_length(G),
            "clustering": lambda: nx.average_clustering(G),
            "weighted clustering": lambda: nx.average_clustering(G, weight="weight"),
            "louvain (one seed)": lambda: nx.community.louvain_communities(G, weight="weight", seed=1),
            "eigenvector": lambda: nx.eigenvector_centrality(G, max_iter=1000),
            "algebraic_connectivity": lambda: nx.algebraic_connectivity(G, weight=None),
        }
        total = 0.0
        for name, f in rows.items():
            s = t(f); total += s
            print(f"N={n:6d} networkx {name:34s} {s:9.4f} s")
        print(f"N={n:6d} networkx total (subset) {total:9.4f} s")
