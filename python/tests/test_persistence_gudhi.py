"""activeforce.persistence against GUDHI's diagrams of the same flag complexes.

Superlevel filtration in p = w is the sublevel filtration in d = 1 - w: vertices at 0,
edge e at 1 - w_e, triangles at their largest d (the convention of
crates/topology/benches/reference/compare.py). A bar (b, d) of ours is (1 - b, 1 - d) in
GUDHI's, and an essential bar dies at infinity there. Weights are multiples of 2^-k, so
1 - w is exact and the diagrams must agree exactly, ties included.
"""

import numpy as np
import pytest

import activeforce as af

gudhi = pytest.importorskip("gudhi")


def random_graph(rng, n, p, levels):
    """G(n, p) with weights drawn from `levels` equally spaced values in [0, 1] (ties)."""
    iu, ju = np.triu_indices(n, 1)
    keep = rng.random(iu.size) < p
    i, j = iu[keep], ju[keep]
    w = rng.integers(0, levels + 1, size=i.size) / levels
    order = rng.permutation(i.size)  # edge ids in no particular order
    swap = rng.random(i.size) < 0.5  # either orientation
    i, j = np.where(swap, j, i)[order], np.where(swap, i, j)[order]
    return i.astype(np.int64), j.astype(np.int64), w[order].astype(np.float64)


def gudhi_bars(n, i, j, w):
    """GUDHI's H0 and H1 intervals of the flag complex, in d = 1 - w."""
    st = gudhi.SimplexTree()
    for v in range(n):
        st.insert([v], filtration=0.0)
    for a, b, x in zip(i, j, w):
        st.insert([int(a), int(b)], filtration=1.0 - float(x))
    st.expansion(2)
    st.compute_persistence(homology_coeff_field=2, persistence_dim_max=False)
    return [sorted(map(tuple, st.persistence_intervals_in_dimension(k).tolist())) for k in (0, 1)]


def our_bars(d, k):
    """Our dimension-k bars mapped to GUDHI's convention, sorted."""
    sel = d.dim == k
    births = 1.0 - d.birth[sel]
    deaths = np.where(d.essential[sel], np.inf, 1.0 - d.death[sel])
    return sorted(zip(births.tolist(), deaths.tolist()))


CASES = [
    # (n, edge probability, weight levels): few levels mean many ties.
    (6, 0.9, 2),
    (12, 0.5, 4),
    (20, 0.4, 8),
    (30, 0.3, 16),
    (40, 0.25, 1 << 20),
    (60, 0.15, 3),
    (80, 0.1, 1 << 20),
]


@pytest.mark.parametrize("n,p,levels", CASES)
@pytest.mark.parametrize("seed", range(4))
def test_diagrams_equal_gudhi(n, p, levels, seed):
    rng = np.random.default_rng(1000 * seed + n)
    i, j, w = random_graph(rng, n, p, levels)
    d = af.persistence(n, i, j, w)
    ref = gudhi_bars(n, i, j, w)
    for k in (0, 1):
        assert our_bars(d, k) == ref[k], f"dimension {k}"


def test_geometric_graph_equals_gudhi():
    g = af.random_geometric_graph(300, 12.0, "uniform", seed=3)
    # Quantise to 2^-20 so that 1 - w is exact.
    w = np.round(g.w * (1 << 20)) / (1 << 20)
    d = af.persistence(g.n, g.i, g.j, w)
    ref = gudhi_bars(g.n, g.i, g.j, w)
    for k in (0, 1):
        assert our_bars(d, k) == ref[k]
    # The geometric graph in a periodic box is a torus: two essential H1 classes are
    # expected at this density only if the complex has them; GUDHI says how many.
    assert int((d.essential & (d.dim == 1)).sum()) == sum(np.isinf(b[1]) for b in ref[1])


def test_birth_and_death_edges_carry_the_values():
    rng = np.random.default_rng(5)
    i, j, w = random_graph(rng, 50, 0.2, 1 << 20)
    d = af.persistence(50, i, j, w, keep_zero_length=True)
    h1 = d.dim == 1
    assert (d.birth_edge[~h1] == -1).all()
    assert np.array_equal(w[d.birth_edge[h1]], d.birth[h1])
    fin = ~d.essential
    assert np.array_equal(w[d.death_edge[fin]], d.death[fin])
    assert (d.death_edge[d.essential] == -1).all()
    assert (d.birth >= d.death).all()
    # keep_zero_length adds bars of length 0 and nothing else.
    d0 = af.persistence(50, i, j, w)
    long = (d.birth > d.death) | d.essential
    assert len(d0.dim) <= len(d.dim)
    assert sorted(zip(d0.dim[~d0.essential], d0.birth[~d0.essential], d0.death[~d0.essential])) == sorted(
        zip(d.dim[long & ~d.essential], d.birth[long & ~d.essential], d.death[long & ~d.essential])
    )


def test_table_conventions():
    # The crate's doc example: a 4-cycle has one component and one essential H1 class.
    d = af.persistence(4, [0, 1, 2, 3], [1, 2, 3, 0], np.array([0.9, 0.8, 0.7, 0.6]))
    assert d.dim.dtype == np.uint32 and d.birth.dtype == np.float64
    assert d.essential.dtype == np.bool_ and d.birth_edge.dtype == np.int64
    assert d.dim.tolist() == [0, 0, 0, 0, 1]
    assert d.death.tolist() == [0.9, 0.8, 0.7, 0.0, 0.0]
    assert d.essential.tolist() == [False, False, False, True, True]
    assert d.birth_edge.tolist() == [-1, -1, -1, -1, 3]
    assert d.death_edge.tolist() == [0, 1, 2, -1, -1]
    assert d._asdict().keys() == {"dim", "birth", "death", "essential", "birth_edge", "death_edge"}


def test_repeated_calls_of_other_sizes_agree():
    # The buffers are kept per thread between calls: a large graph in between changes
    # nothing, and neither does the loss (its own buffers) or another keep_zero_length.
    small = af.random_geometric_graph(300, 12.0, "uniform", seed=9)
    big = af.random_geometric_graph(5000, 28.0, "smooth", seed=9)
    first = af.persistence(small.n, small.i, small.j, small.w)
    af.persistence(big.n, big.i, big.j, big.w, keep_zero_length=True)
    af.topo_loss(big.n, big.i, big.j, big.w)
    again = af.persistence(small.n, small.i, small.j, small.w)
    assert all(np.array_equal(a, b) for a, b in zip(first, again))
