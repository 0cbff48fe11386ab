"""activeforce.descriptors against NetworkX's deterministic values (to 1e-9).

Louvain modularity is left out: NetworkX draws other random numbers. The conventions are
those of crates/analysis/benches/reference/networkx_check.py.
"""

import numpy as np
import pytest

import activeforce as af

nx = pytest.importorskip("networkx")
pytest.importorskip("scipy")

TOL = 1e-9


def graphs():
    """Seeded weighted random geometric and G(n, p) graphs."""
    rng = np.random.default_rng(11)
    out = []
    for trial in range(8):
        n = int(rng.integers(20, 120))
        if trial % 2 == 0:
            pos = {v: (rng.random(), rng.random()) for v in range(n)}
            G = nx.random_geometric_graph(n, np.sqrt(8.0 / (np.pi * n)), pos=pos)
        else:
            G = nx.gnp_random_graph(n, float(rng.uniform(0.04, 0.15)), seed=int(rng.integers(1 << 30)))
        for u, v in G.edges():
            G[u][v]["weight"] = float(rng.uniform(0.05, 1.0))
        out.append(G)
    return out


GRAPHS = graphs()


def arrays(G):
    """A NetworkX graph as (n, i, j, w)."""
    e = list(G.edges(data="weight"))
    i = np.array([a for a, _, _ in e], dtype=np.int64)
    j = np.array([b for _, b, _ in e], dtype=np.int64)
    w = np.array([x for _, _, x in e], dtype=np.float64)
    return G.number_of_nodes(), i, j, w


def close(a, b):
    """Equal to TOL (relative above 1), NaN equal to NaN."""
    a, b = float(a), float(b)
    if np.isnan(a) or np.isnan(b):
        return np.isnan(a) and np.isnan(b)
    return abs(a - b) <= TOL * max(1.0, abs(b))


@pytest.mark.parametrize("k", range(len(GRAPHS)))
def test_graph_descriptors_equal_networkx(k):
    G = GRAPHS[k]
    n, i, j, w = arrays(G)
    d = af.descriptors(n, i, j, w, node_metrics=True)
    degs = [deg for _, deg in G.degree()]
    conn = nx.is_connected(G)
    cc = max(nx.connected_components(G), key=lambda c: (len(c), -min(c)))
    mean_degree = 2 * G.number_of_edges() / n
    rc = nx.rich_club_coefficient(G, normalized=False)
    expected = {
        "nodes": n,
        "edges": G.number_of_edges(),
        "mean_degree": mean_degree,
        "median_degree": float(np.median(degs)),
        "avg_clustering": nx.average_clustering(G),
        "avg_clustering_weighted": nx.average_clustering(G, weight="weight"),
        "assortativity": nx.degree_assortativity_coefficient(G),
        "spectral_gap": nx.normalized_laplacian_spectrum(G, weight=None)[1] if conn else 0.0,
        "spectral_gap_weighted": nx.normalized_laplacian_spectrum(G, weight="weight")[1] if conn else 0.0,
        "algebraic_connectivity": nx.laplacian_spectrum(G, weight=None)[1] if conn else 0.0,
        "interaction_strength": sum(x for _, _, x in G.edges(data="weight")),
        "triangles": sum(nx.triangles(G).values()) // 3,
        "avg_shortest_path": nx.average_shortest_path_length(G.subgraph(cc)),
        "connected": conn,
        "components": nx.number_connected_components(G),
        "largest_component": len(cc),
        "rich_club": rc.get(round(mean_degree), float("nan")),
    }
    for name, value in expected.items():
        assert close(d[name], value), f"{name}: ours {d[name]!r}, networkx {value!r}"
    assert d["triangles"] == expected["triangles"] and isinstance(d["triangles"], int)
    assert d["connected"] is conn

    m = d["node_metrics"]
    nodes = range(n)
    clustering = nx.clustering(G)
    closeness = nx.closeness_centrality(G)
    betweenness = nx.betweenness_centrality(G)
    assert np.array_equal(m["degree"], degs)
    for name, ref in [("clustering", clustering), ("closeness", closeness), ("betweenness", betweenness)]:
        ref = np.array([ref[v] for v in nodes])
        assert np.allclose(m[name], ref, rtol=0, atol=TOL), name
    if conn:
        # The power iterations stop where NetworkX's do (its default tol, 1e-6 per node);
        # the crate iterates past NetworkX's 100 iterations on the same sequence.
        ev = nx.eigenvector_centrality(G, max_iter=10000)
        assert np.allclose(m["eigenvector"], [ev[v] for v in nodes], rtol=0, atol=TOL)
        lam = max(np.linalg.eigvalsh(nx.to_numpy_array(G, weight=None)))
        kz = nx.katz_centrality(G, alpha=0.9 / lam, beta=1.0, weight=None, max_iter=1000)
        assert np.allclose(m["katz"], [kz[v] for v in nodes], rtol=0, atol=TOL)


def test_names_are_the_descriptors_table_columns():
    n, i, j, w = arrays(GRAPHS[0])
    d = af.descriptors(n, i, j, w)
    assert list(d) == [
        "nodes", "edges", "mean_degree", "median_degree", "avg_clustering", "avg_clustering_weighted",
        "assortativity", "spectral_gap", "spectral_gap_weighted", "algebraic_connectivity", "modularity",
        "modularity_std", "modularity_unweighted", "modularity_unweighted_std", "force_alignment_variance",
        "interaction_strength", "avg_edge_distance", "distance_variance", "triangles", "avg_shortest_path",
        "connected", "components", "largest_component", "rich_club",
    ]  # fmt: skip
    # Without positions, theta or forces these are undefined.
    for name in ("avg_edge_distance", "distance_variance", "force_alignment_variance"):
        assert np.isnan(d[name])
    assert 0.0 < d["modularity"] < 1.0


def test_positions_box_theta_and_forces():
    g = af.random_geometric_graph(200, 10.0, "smooth", seed=2)
    d = af.descriptors(g.n, g.i, g.j, g.w, positions=g.positions, box=g.box)
    dx = g.positions[g.i] - g.positions[g.j]
    dx -= g.box * np.round(dx / g.box)
    r = np.hypot(dx[:, 0], dx[:, 1])
    assert np.isclose(d["avg_edge_distance"], r.mean(), rtol=1e-12)
    assert np.isclose(d["distance_variance"], r.var(), rtol=1e-12)
    assert (r < g.cutoff).all()

    theta = np.random.default_rng(0).uniform(-np.pi, np.pi, g.n)
    # Central repulsive forces of magnitude w, given explicitly or derived from positions.
    f = g.w[:, None] * dx / r[:, None]
    a = af.descriptors(g.n, g.i, g.j, g.w, positions=g.positions, theta=theta, box=g.box)
    b = af.descriptors(g.n, g.i, g.j, g.w, theta=theta, forces=f)
    net = np.zeros((g.n, 2))
    np.add.at(net, g.i, f)
    np.add.at(net, g.j, -f)
    nz = (net != 0).any(axis=1)
    c = np.cos(theta[nz] - np.arctan2(net[nz, 1], net[nz, 0]))
    assert np.isclose(a["force_alignment_variance"], c.var(), rtol=1e-9)
    assert np.isclose(b["force_alignment_variance"], c.var(), rtol=1e-9)


def test_edge_metrics_and_seed():
    n, i, j, w = arrays(GRAPHS[1])
    d = af.descriptors(n, i, j, w, edge_metrics=True, seed=3)
    em = d["edge_metrics"]
    assert len(em["ricci"]) == len(w)
    assert np.array_equal(em["i"], np.minimum(i, j)) and np.array_equal(em["j"], np.maximum(i, j))
    assert np.isfinite(em["ricci"]).all() and (em["ricci"] <= 1.0).all()
    # Louvain is seeded: the same seed gives the same modularity.
    assert af.descriptors(n, i, j, w, seed=3)["modularity"] == d["modularity"]
