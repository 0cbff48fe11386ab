"""activeforce.torch: the autograd Functions give topo_loss's value and gradient."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import activeforce as af  # noqa: E402
import activeforce.torch as aft  # noqa: E402


def graph():
    """A geometric graph with int64 ids and raw weights in [0.1, 2.1]."""
    g = af.random_geometric_graph(200, 10.0, "smooth", seed=4)
    return g.n, g.i.astype(np.int64), g.j.astype(np.int64), g.w * 2.0 + 0.1


def test_topo_loss_backward_equals_the_gradient():
    n, i, j, w = graph()
    value, grad = af.topo_loss(n, i, j, w, beta=(1, 1))
    wt = torch.tensor(w, requires_grad=True)
    loss = aft.topo_loss(wt, n, torch.from_numpy(i), torch.from_numpy(j), beta=(1, 1))
    assert loss.dim() == 0 and loss.dtype == torch.float64
    (3.0 * loss).backward()
    assert float(loss) == value
    assert np.array_equal(wt.grad.numpy(), 3.0 * grad)


def test_training_step_lowers_the_loss():
    n, i, j, w = graph()
    wt = torch.tensor(w, dtype=torch.float32, requires_grad=True)
    opt = torch.optim.SGD([wt], lr=0.01)
    first = None
    for _ in range(20):
        opt.zero_grad()
        loss = aft.topo_loss(wt, n, i, j)
        loss.backward()
        opt.step()
        with torch.no_grad():
            wt.clamp_(min=0.0)
        first = float(loss) if first is None else first
    assert float(aft.topo_loss(wt.detach(), n, i, j)) < first


def test_match_loss_backward():
    n, i, j, w = graph()
    w = (w - w.min()) / (w.max() - w.min())
    target = np.clip(w + 0.05 * np.sin(np.arange(w.size)), 0, 1)
    value, grad = af.match_loss(n, i, j, w, target)
    wt = torch.tensor(w, requires_grad=True)
    aft.match_loss(wt, n, i, j, target).backward()
    assert np.allclose(wt.grad.numpy(), grad, rtol=0, atol=0)


def test_bad_tensors():
    n, i, j, w = graph()
    with pytest.raises(ValueError, match="expected a 1-D tensor"):
        aft.topo_loss(torch.tensor(w).reshape(-1, 1), n, i, j)
    with pytest.raises(ValueError, match="edge columns differ in length"):
        aft.topo_loss(torch.tensor(w[:-1]), n, i, j)
