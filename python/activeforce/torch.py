"""PyTorch autograd for activeforce's topological losses (needs torch installed).

:class:`TopoLoss` and :class:`MatchLoss` are ``torch.autograd.Function`` s: the forward
pass computes the loss in Rust (on the CPU, GIL released) and saves dL/dw; the backward
pass multiplies it by the incoming gradient. The graph (node count and edge ends) is a
constant; only the edge weights carry gradients::

    import torch
    import activeforce.torch as aft

    w = model(x)                      # (m,) predicted force magnitudes, requires grad
    loss = mse + lam * aft.topo_loss(w, n, i, j)
    loss.backward()                   # dL_topo/dw flows into the model

Tensors on a GPU are copied to the CPU for the diagram and the gradient is sent back to
the weights' device and dtype.
"""

from __future__ import annotations

from typing import Any, Tuple

import numpy as np
import torch

import activeforce as _af

__all__ = ["MatchLoss", "TopoLoss", "match_loss", "topo_loss"]


def _ids(x: Any) -> np.ndarray:
    """Edge ends as a numpy array (tensors are moved to the CPU)."""
    if isinstance(x, torch.Tensor):
        return x.detach().cpu().numpy()
    return np.asarray(x)


def _weights(w: torch.Tensor, name: str) -> np.ndarray:
    """A 1-D floating tensor as a float64 numpy array on the CPU (detached)."""
    if not isinstance(w, torch.Tensor):
        raise ValueError(f"{name}: expected a torch.Tensor, got {type(w).__name__}")
    if w.dim() != 1:
        raise ValueError(f"{name}: expected a 1-D tensor of edge weights, got shape {tuple(w.shape)}")
    if not w.is_floating_point():
        raise ValueError(f"{name}: dtype {w.dtype} is not a floating-point dtype")
    return w.detach().to(device="cpu", dtype=torch.float64).numpy()


class TopoLoss(torch.autograd.Function):
    """L_topo(w) = L_0 + L_1 of one snapshot (see :func:`activeforce.topo_loss`), with
    dL/dw for the backward pass.

    ``TopoLoss.apply(w, n, i, j, beta=(1, 0), eps=1e-4, normalise=True)`` (positional
    arguments only, as for every autograd Function; :func:`topo_loss` takes keywords)
    returns a 0-d tensor of ``w``'s dtype and device.
    """

    @staticmethod
    def forward(  # type: ignore[override]
        ctx: Any,
        w: torch.Tensor,
        n: int,
        i: Any,
        j: Any,
        beta: Tuple[int, int] = (1, 0),
        eps: float = 1e-4,
        normalise: bool = True,
    ) -> torch.Tensor:
        """Computes the loss and saves dL/dw (on w's device and dtype) for backward."""
        value, grad = _af.topo_loss(n, _ids(i), _ids(j), _weights(w, "w"), beta=beta, eps=eps, normalise=normalise)
        ctx.save_for_backward(torch.from_numpy(grad).to(device=w.device, dtype=w.dtype))
        return torch.tensor(value, dtype=w.dtype, device=w.device)

    @staticmethod
    def backward(ctx: Any, grad_output: torch.Tensor) -> Tuple[Any, ...]:  # type: ignore[override]
        """dL/dw times the incoming gradient; the graph and the settings get none."""
        (grad,) = ctx.saved_tensors
        return (grad_output * grad, None, None, None, None, None, None)


class MatchLoss(torch.autograd.Function):
    """The ``match`` loss (see :func:`activeforce.match_loss`): W2² between the diagrams of
    ``w`` and of the constant ``target`` weights on the same graph, with dL/dw.

    ``MatchLoss.apply(w, n, i, j, target)`` returns a 0-d tensor.
    """

    @staticmethod
    def forward(ctx: Any, w: torch.Tensor, n: int, i: Any, j: Any, target: Any) -> torch.Tensor:  # type: ignore[override]
        """Computes the loss and saves dL/dw (on w's device and dtype) for backward."""
        t = _weights(target, "target") if isinstance(target, torch.Tensor) else np.asarray(target, dtype=np.float64)
        value, grad = _af.match_loss(n, _ids(i), _ids(j), _weights(w, "w"), t)
        ctx.save_for_backward(torch.from_numpy(grad).to(device=w.device, dtype=w.dtype))
        return torch.tensor(value, dtype=w.dtype, device=w.device)

    @staticmethod
    def backward(ctx: Any, grad_output: torch.Tensor) -> Tuple[Any, ...]:  # type: ignore[override]
        """dL/dw times the incoming gradient; the graph and the target get none."""
        (grad,) = ctx.saved_tensors
        return (grad_output * grad, None, None, None, None)


def topo_loss(
    w: torch.Tensor,
    n: int,
    i: Any,
    j: Any,
    beta: Tuple[int, int] = (1, 0),
    eps: float = 1e-4,
    normalise: bool = True,
) -> torch.Tensor:
    """Differentiable :func:`activeforce.topo_loss` of the edge weights ``w`` (1-D tensor)."""
    return TopoLoss.apply(w, n, i, j, tuple(beta), float(eps), bool(normalise))


def match_loss(w: torch.Tensor, n: int, i: Any, j: Any, target: Any) -> torch.Tensor:
    """Differentiable :func:`activeforce.match_loss` of the edge weights ``w`` (1-D tensor)."""
    return MatchLoss.apply(w, n, i, j, target)
