"""topo_loss and match_loss: known values, and gradients equal to central differences."""

import numpy as np
import pytest

import activeforce as af


def graph(seed, n=40, p=0.2):
    """A G(n, p) graph with distinct raw weights in [0.5, 3]."""
    rng = np.random.default_rng(seed)
    iu, ju = np.triu_indices(n, 1)
    keep = rng.random(iu.size) < p
    i, j = iu[keep].astype(np.uint32), ju[keep].astype(np.uint32)
    # Distinct raw weights well apart (no ties), as force magnitudes.
    w = rng.permutation(np.linspace(0.5, 3.0, i.size)) + rng.uniform(0, 1e-3, i.size)
    return n, i, j, w


def central_differences(f, w, h):
    """(f(w + h e_k) - f(w - h e_k)) / 2h for every k."""
    g = np.empty_like(w)
    for k in range(w.size):
        up, down = w.copy(), w.copy()
        up[k] += h
        down[k] -= h
        g[k] = (f(up) - f(down)) / (2 * h)
    return g


def test_known_value():
    # The crate's doc example: the triangle is filled, one H0 bar of length 1 - 0.5.
    value, grad = af.topo_loss(3, [0, 1, 2], [1, 2, 0], np.array([3.0, 2.0, 1.0]))
    assert abs(value - 0.25) < 1e-15
    assert grad.shape == (3,) and grad.dtype == np.float64


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("beta", [(1, 0), (2, 1), (0, 3)])
def test_gradient_equals_central_differences(seed, beta):
    n, i, j, w = graph(seed)
    value, grad = af.topo_loss(n, i, j, w, beta=beta)
    assert value > 0
    f = lambda x: af.topo_loss(n, i, j, x, beta=beta)[0]  # noqa: E731
    num = central_differences(f, w, 1e-7)
    assert np.allclose(grad, num, rtol=1e-5, atol=1e-6), np.abs(grad - num).max()
    assert np.abs(grad).max() > 0


@pytest.mark.parametrize("seed", range(3))
def test_gradient_without_normalisation(seed):
    n, i, j, w = graph(seed)
    w = (w - w.min()) / (w.max() - w.min()) * 0.9 + 0.05  # inside [0, 1], away from the ends
    value, grad = af.topo_loss(n, i, j, w, normalise=False)
    f = lambda x: af.topo_loss(n, i, j, x, normalise=False)[0]  # noqa: E731
    assert np.allclose(grad, central_differences(f, w, 1e-7), rtol=1e-5, atol=1e-6)
    # Normalised weights give the same loss either way.
    wn = (w - w.min()) / (w.max() - w.min())
    assert np.isclose(af.topo_loss(n, i, j, wn, normalise=False)[0], af.topo_loss(n, i, j, w)[0], rtol=1e-12)


def test_equal_weights_have_zero_gradient():
    value, grad = af.topo_loss(4, [0, 1, 2, 3], [1, 2, 3, 0], np.full(4, 2.0))
    assert (grad == 0).all()


@pytest.mark.parametrize("seed", range(3))
def test_match_loss(seed):
    n, i, j, w = graph(seed)
    w = (w - w.min()) / (w.max() - w.min()) * 0.9 + 0.05
    target = np.clip(w + np.random.default_rng(seed).normal(0, 0.05, w.size), 0.0, 1.0)
    value, grad = af.match_loss(n, i, j, w, target)
    assert value > 0
    f = lambda x: af.match_loss(n, i, j, x, target)[0]  # noqa: E731
    assert np.allclose(grad, central_differences(f, w, 1e-7), rtol=1e-5, atol=1e-6)
    zero, g0 = af.match_loss(n, i, j, w, w)
    assert zero == 0.0 and (g0 == 0).all()
