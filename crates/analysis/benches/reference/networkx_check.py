"""Compare the analysis crate with NetworkX on random weighted graphs.

Run from the workspace root with a venv holding networkx, numpy, scipy:
    python crates/analysis/benches/reference/networkx_check.py
It builds the `edgelist` example, and prints the largest deviation per descriptor.
"""
import os, subprocess, sys, tempfile
import networkx as nx
import numpy as np

ROOT = os.getcwd()
env = dict(os.environ)
subprocess.run(["cargo", "build", "-q", "-p", "analysis", "--example", "edgelist"], check=True, env=env)
target = env.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
exe = os.path.join(target, "debug", "examples", "edgelist")

worst = {}
def record(name, a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    both_nan = np.isnan(a) & np.isnan(b)
    d = np.where(both_nan, 0.0, np.abs(a - b))
    worst[name] = max(worst.get(name, 0.0), float(np.nanmax(d)) if d.size else 0.0)

rng = np.random.default_rng(7)
for trial in range(int(os.environ.get("TRIALS", "12"))):
    n = int(rng.integers(20, int(os.environ.get("NMAX", "300"))))
    if trial % 3 == 0:
        pos = {i: (rng.random(), rng.random()) for i in range(n)}
        G = nx.random_geometric_graph(n, np.sqrt(8.0 / (np.pi * n)), pos=pos)
    else:
        G = nx.gnp_random_graph(n, float(rng.uniform(0.02, 0.15)), seed=int(rng.integers(1 << 30)))
    for u, v in G.edges():
        G[u][v]["weight"] = float(rng.uniform(0.05, 1.0))
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
        for u, v, w in G.edges(data="weight"):
            f.write(f"{u},{v},{w!r}\n")
        path = f.name
    out = subprocess.run([exe, path, str(n)], check=True, capture_output=True, text=True).stdout
    ours = {l.split()[0]: [float(x) for x in l.split()[1:]] for l in out.splitlines()}
    degs = [d for _, d in G.degree()]
    record("mean_degree", ours["mean_degree"], [2 * G.number_of_edges() / n])
    record("median_degree", ours["median_degree"], [np.median(degs)])
    record("avg_clustering", ours["avg_clustering"], [nx.average_clustering(G)])
    record("avg_clustering_weighted", ours["avg_clustering_weighted"], [nx.average_clustering(G, weight="weight")])
    record("assortativity", ours["assortativity"], [nx.degree_assortativity_coefficient(G)])
    conn = nx.is_connected(G)
    ev = np.linalg.eigvalsh(nx.normalized_laplacian_matrix(G, weight=None).toarray())
    record("spectral_gap", ours["spectral_gap"], [ev[1] if conn else 0.0])
    evw = np.linalg.eigvalsh(nx.normalized_laplacian_matrix(G, weight="weight").toarray())
    record("spectral_gap_weighted", ours["spectral_gap_weighted"], [evw[1] if conn else 0.0])
    ac = nx.algebraic_connectivity(G, weight=None, method="tracemin_lu", tol=1e-12) if conn else 0.0
    record("algebraic_connectivity", ours["algebraic_connectivity"], [ac])
    record("triangles", ours["triangles"], [sum(nx.triangles(G).values()) / 3])
    cc = max(nx.connected_components(G), key=lambda c: (len(c), -min(c)))
    record("avg_shortest_path", ours["avg_shortest_path"], [nx.average_shortest_path_length(G.subgraph(cc))])
    k = int(round(2 * G.number_of_edges() / n))
    rc = nx.rich_club_coefficient(G, normalized=False)
    record("rich_club", ours["rich_club"], [rc.get(k, float("nan"))])
    qs = [nx.community.modularity(G, nx.community.louvain_communities(G, weight="weight", seed=s), weight="weight") for s in range(5)]
    record("modularity (mean of 5 seeds, different RNG)", ours["modularity"], [np.mean(qs)])
    nodes = range(n)
    record("clustering", ours["clustering"], [nx.clustering(G)[v] for v in nodes])
    record("closeness", ours["closeness"], [nx.closeness_centrality(G)[v] for v in nodes])
    record("betweenness", ours["betweenness"], [nx.betweenness_centrality(G)[v] for v in nodes])
    try:
        e = nx.eigenvector_centrality(G, max_iter=10000)
        record("eigenvector", ours["eigenvector"], [e[v] for v in nodes])
    except nx.PowerIterationFailedConvergence:
        pass
    lam = max(np.linalg.eigvalsh(nx.to_numpy_array(G, weight=None)))
    kz = nx.katz_centrality(G, alpha=0.9 / lam, beta=1.0, weight=None, max_iter=1000)
    record("katz", ours["katz"], [kz[v] for v in nodes])
    os.unlink(path)

for name, d in worst.items():
    print(f"{name:48s} max |ours - networkx| = {d:.3e}")
