"""neighbours against a brute-force minimum-image search."""

import numpy as np
import pytest

import activeforce as af


def brute(positions, side, cutoff):
    """All pairs i < j within the cutoff by the minimum image, in (i, j) order."""
    n = len(positions)
    i, j = np.triu_indices(n, 1)
    d = positions[i] - positions[j]
    d -= side * np.round(d / side)
    keep = (d * d).sum(axis=1) < cutoff * cutoff
    return i[keep], j[keep], d[keep, 0], d[keep, 1]


@pytest.mark.parametrize("n,side,cutoff", [(50, 10.0, 3.0), (400, 20.0, 2.5), (2000, 40.0, 3.0)])
def test_pairs_equal_brute_force(n, side, cutoff):
    pos = np.random.default_rng(n).uniform(0, side, (n, 2))
    nb = af.neighbours(pos, side, cutoff)
    i, j, dx, dy = brute(pos, side, cutoff)
    assert nb.i.dtype == np.uint32 and nb.dx.dtype == np.float64
    assert np.array_equal(nb.i, i) and np.array_equal(nb.j, j)
    assert np.allclose(nb.dx, dx, atol=1e-12) and np.allclose(nb.dy, dy, atol=1e-12)


def test_layouts_and_box_forms():
    pos = np.random.default_rng(1).uniform(0, 10, (300, 2))
    ref = af.neighbours(pos, 10.0, 2.0)
    # Fortran order, float32, a strided view and a list all work (converted), same pairs.
    for other, box in [(np.asfortranarray(pos), (10.0, 10.0)), (np.repeat(pos, 2, axis=0)[::2], [10.0])]:
        got = af.neighbours(other, box, 2.0)
        assert all(np.array_equal(a, b) for a, b in zip(got, ref))
    got = af.neighbours(pos.astype(np.float32), 10, 2.0)
    assert len(got.i) > 0
    assert len(af.neighbours(pos.tolist(), 10.0, 2.0).i) == len(ref.i)
    # Positions outside the box are wrapped.
    shifted = af.neighbours(pos + 10.0, 10.0, 2.0)
    assert np.array_equal(shifted.i, ref.i) and np.array_equal(shifted.j, ref.j)


def test_neighbours_then_descriptors_and_persistence():
    pos = np.random.default_rng(3).uniform(0, 12, (150, 2))
    nb = af.neighbours(pos, 12.0, 2.5)
    r = np.hypot(nb.dx, nb.dy)
    w = 1.0 - r / 2.5
    d = af.persistence(150, nb.i, nb.j, w)
    assert (d.dim == 0).sum() == 150
    desc = af.descriptors(150, nb.i, nb.j, w, positions=pos, box=12.0)
    assert np.isclose(desc["avg_edge_distance"], r.mean(), rtol=1e-12)
