"""The flat parameter vector the training loop optimises, and full-batch L-BFGS on it.

The training loop's parameters (the autoencoder's, and learned DMP weights)
are made views into one flat float tensor (:class:`FlatParams`), so an
optimiser step is a handful of vector operations instead of a handful per
parameter tensor, and L-BFGS sees the vector it works on. Adam and
Adadelta are torch.optim's update functions (``torch.optim.adam.adam``,
``torch.optim.adadelta.adadelta``, what ``torch.optim.Adam.step`` and
``Adadelta.step`` call) on that one tensor, driven by :class:`TorchStep`
(benchmarks/adam.py: an Adam of the project's own was no faster); their
state is stored per parameter tensor (:meth:`FlatParams.per_param`),
torch's layout.

Every optimiser takes one *step* per loss-and-gradient evaluation, the
unit of work, so ``--steps`` bounds the work the same way for each:

:class:`LBFGS`
    Limited-memory BFGS (Nocedal and Wright, Numerical Optimization,
    algorithm 7.4, with the initial scaling of their eq. 7.20) and a
    backtracking line search on the Armijo condition. It needs the same loss
    at every evaluation: a full batch without input noise. Its curvature
    memory is not stored; a resumed run rebuilds it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
from torch.optim.adadelta import adadelta
from torch.optim.adam import adam

from ...core.errors import DataError


class FlatParams:
    """Parameters as views into one flat tensor, and their gradients as views into another.

    After construction each parameter's ``data`` and ``grad`` live in
    :attr:`flat` and :attr:`grad`; backward passes accumulate into
    :attr:`grad` in place (zero it with :meth:`zero_grad`).
    """

    def __init__(self, params: Sequence[torch.nn.Parameter]) -> None:
        if not params:
            raise ValueError("no parameters to optimise")
        first = params[0]
        self.params = list(params)
        self.sizes = [p.numel() for p in self.params]
        n = sum(self.sizes)
        self.flat = torch.empty(n, dtype=first.dtype, device=first.device)
        self.grad = torch.zeros(n, dtype=first.dtype, device=first.device)
        offset = 0
        for p, size in zip(self.params, self.sizes):
            view = self.flat[offset : offset + size]
            view.copy_(p.detach().reshape(-1))
            p.data = view.view_as(p)
            p.grad = self.grad[offset : offset + size].view_as(p)
            offset += size

    def zero_grad(self) -> None:
        self.grad.zero_()

    def split(self, vector: torch.Tensor) -> list[torch.Tensor]:
        """``vector`` (n,) cut into one piece per parameter (flattened)."""
        return list(torch.split(vector, self.sizes))

    def per_param(self, state: dict[str, torch.Tensor]) -> dict[str, np.ndarray]:
        """Flat optimiser state as arrays named ``{param index}.{key}`` (torch's per-parameter layout)."""
        out: dict[str, np.ndarray] = {}
        n = self.flat.numel()
        for key, value in state.items():
            if value.numel() == n and n > 1:
                for i, piece in enumerate(self.split(value)):
                    out[f"{i}.{key}"] = piece.detach().reshape(self.params[i].shape).cpu().numpy()
            else:
                for i in range(len(self.params)):
                    out[f"{i}.{key}"] = value.detach().cpu().numpy()
        return out

    def from_per_param(self, arrays: dict[str, np.ndarray], keys: Sequence[str]) -> dict[str, torch.Tensor]:
        """The inverse of :meth:`per_param` (a stored state that does not fit is a DataError)."""
        out: dict[str, torch.Tensor] = {}
        for key in keys:
            pieces = [arrays.get(f"{i}.{key}") for i in range(len(self.params))]
            if any(p is None for p in pieces):
                raise DataError(f"--resume: the stored optimizer state lacks {key!r} for some parameters")
            if pieces[0].ndim == 0 and all(np.asarray(p).ndim == 0 for p in pieces):  # a scalar such as the step count
                out[key] = torch.as_tensor(np.asarray(pieces[0]))
                continue
            if [np.asarray(p).size for p in pieces] != self.sizes:
                raise DataError(f"--resume: the stored optimizer state ({key}) does not fit the network")
            flat = np.concatenate([np.asarray(p).reshape(-1) for p in pieces])
            out[key] = torch.as_tensor(flat, dtype=self.flat.dtype, device=self.flat.device)
        return out


class TorchStep:
    """torch.optim's Adam or Adadelta update on one flat tensor, without the ``torch.optim.Optimizer`` class.

    The steps are torch's own functions with torch's defaults, so they equal
    ``torch.optim.Adam(lr=...)`` and ``torch.optim.Adadelta(lr=...)``
    step for step (tested). The class is left out because constructing it
    imports ``torch._dynamo`` (its ``add_param_group`` is wrapped in
    ``torch._disable_dynamo``): a fresh process took 1.4 s to its first step
    with the class, 0.3 s with this one, including this module's import
    (benchmarks/adam.py, 2 cores), for a compiler training never uses. ``state`` holds
    torch's state keys (``step``, ``exp_avg``, ``exp_avg_sq``; Adadelta:
    ``step``, ``square_avg``, ``acc_delta``) and ``lr`` is read at each step.
    """

    METHODS = ("adam", "adadelta")

    def __init__(self, flat: torch.Tensor, method: str, lr: float) -> None:
        if method not in self.METHODS:
            raise ValueError(f"unknown method {method!r}, expected one of {self.METHODS}")
        self.flat = flat
        self.method = method
        self.lr = float(lr)
        self.state: dict[str, torch.Tensor] = {}

    def _init_state(self) -> None:
        keys = ("exp_avg", "exp_avg_sq") if self.method == "adam" else ("square_avg", "acc_delta")
        # as torch.optim does without capturable or fused: a CPU scalar of torch's scalar dtype
        scalar = torch.float64 if torch.get_default_dtype() == torch.float64 else torch.float32
        self.state = {"step": torch.tensor(0.0, dtype=scalar)}
        self.state.update({k: torch.zeros_like(self.flat, memory_format=torch.preserve_format) for k in keys})

    @torch.no_grad()
    def step(self) -> None:
        """One update of ``flat`` from ``flat.grad``."""
        if self.flat.grad is None:
            raise ValueError("the flat tensor has no gradient")
        if not self.state:
            self._init_state()
        common = dict(foreach=None, capturable=False, differentiable=False, maximize=False, has_complex=False)
        s = self.state
        if self.method == "adam":
            adam([self.flat], [self.flat.grad], [s["exp_avg"]], [s["exp_avg_sq"]], [], [s["step"]], **common,
                 fused=None, grad_scale=None, found_inf=None, amsgrad=False, beta1=0.9, beta2=0.999, lr=self.lr,
                 weight_decay=0.0, eps=1e-8, decoupled_weight_decay=False)  # fmt: skip
        else:
            adadelta([self.flat], [self.flat.grad], [s["square_avg"]], [s["acc_delta"]], [s["step"]], **common,
                     lr=self.lr, rho=0.9, eps=1e-6, weight_decay=0.0)  # fmt: skip


class LBFGS:
    """Full-batch L-BFGS, one loss-and-gradient evaluation per :meth:`observe`.

    The caller evaluates the loss and gradient at the current
    ``params.flat`` and hands them to :meth:`observe`, which accepts or
    rejects that point and writes the next point to evaluate into
    ``params.flat``. :meth:`restore` puts back the accepted iterate (call it
    when stopping: the last evaluated point may be a rejected trial).

    The product of the inverse-Hessian approximation with the gradient uses
    the compact representation of Byrd, Nocedal and Schnabel (1994, eq. 3.1
    with ``H0 = gamma I``): the correction pairs are rows of one
    ``(2 m, n)`` matrix, so a direction costs two matrix-vector products and
    an ``m x m`` triangular solve instead of ``4 m`` vector operations; it
    equals the two-loop recursion (tested).

    Parameters
    ----------
    params : FlatParams
    memory : int
        Correction pairs kept (``m``).
    c1 : float
        Armijo constant of the sufficient-decrease condition.
    """

    def __init__(self, params: FlatParams, memory: int = 50, c1: float = 1e-4) -> None:
        self.params, self.memory, self.c1 = params, int(memory), float(c1)
        n = params.flat.numel()
        m = self.memory
        self.pairs = torch.zeros(2 * m, n, dtype=params.flat.dtype, device=params.flat.device)  # rows: s_i, then y_i
        self.sy = np.zeros((m, m))  # s_i . y_j by slot
        self.yy = np.zeros((m, m))  # y_i . y_j by slot
        self.slots: list[int] = []  # slots in the order the pairs came
        self.pg = np.zeros(2 * m)  # the stored pairs times the iterate's gradient
        self.x: torch.Tensor | None = None  # the accepted iterate
        self.loss = math.inf
        self.g: torch.Tensor | None = None
        self.d: torch.Tensor | None = None
        self.gd = 0.0
        self.t = 1.0
        self.backtracks = 0
        self.converged = False  # no descent is left to find

    # -- the curvature memory ---------------------------------------------------
    def clear(self) -> None:
        self.slots.clear()

    def accept(self, s: torch.Tensor, y: torch.Tensor, g: torch.Tensor) -> None:
        """A step ``s`` changed the gradient by ``y`` to ``g``: store the pair if it keeps H positive definite.

        One pass over the stored pairs gives both their products with ``y``
        (for the new pair's entries) and with ``g`` (for the next direction).
        """
        m = self.memory
        prods = (torch.stack([g, y]) @ self.pairs.T).double().cpu().numpy().T  # (2 m, 2); faster than pairs @ (n, 2)
        self.pg = prods[:, 0].copy()
        sy, yy = float(s @ y), float(y @ y)
        if not sy > 1e-10 * yy:
            return
        if len(self.slots) == m:
            slot = self.slots.pop(0)
        else:
            slot = next(i for i in range(m) if i not in self.slots)
        self.pairs[slot].copy_(s)
        self.pairs[m + slot].copy_(y)
        self.sy[:, slot] = prods[:m, 1]
        self.yy[:, slot] = self.yy[slot, :] = prods[m:, 1]
        self.sy[slot, slot], self.yy[slot, slot] = sy, yy
        self.pg[slot], self.pg[m + slot] = float(s @ g), float(y @ g)
        self.slots.append(slot)

    def inverse_hessian_times_gradient(self) -> torch.Tensor:
        """``H g`` at the accepted iterate for the stored pairs (``g`` itself without any)."""
        assert self.g is not None
        g = self.g
        if not self.slots:
            return g.clone()
        m = self.memory
        idx = np.array(self.slots)
        a, b = self.pg[:m][idx], self.pg[m:][idx]  # S'g, Y'g in the order the pairs came
        R = np.triu(self.sy[np.ix_(idx, idx)])
        YY = self.yy[np.ix_(idx, idx)]
        gamma = R[-1, -1] / YY[-1, -1]
        u = np.linalg.solve(R, a)
        p = np.linalg.solve(R.T, np.diag(R) * u + gamma * (YY @ u) - gamma * b)
        coef = np.zeros(2 * m)
        coef[idx] = p
        coef[m + idx] = -gamma * u
        c = torch.as_tensor(coef, dtype=g.dtype, device=g.device)
        return torch.addmv(g, self.pairs.T, c, beta=gamma)

    # -- the iteration ------------------------------------------------------------
    def observe(self, loss: float, grad: torch.Tensor) -> bool:
        """Take the evaluation at ``params.flat``; returns whether that point was accepted."""
        flat = self.params.flat
        if self.x is None:  # the starting point
            if not math.isfinite(loss):
                raise DataError(f"the training loss is {loss} before the first step: check the data")
            self.x, self.loss, self.g = flat.clone(), loss, grad.clone()
            self._new_direction()
            return True
        assert self.d is not None and self.g is not None
        if math.isfinite(loss) and loss <= self.loss + self.c1 * self.t * self.gd:
            self.accept(flat - self.x, grad - self.g, grad)
            self.x.copy_(flat)
            self.loss = loss
            self.g.copy_(grad)
            self.backtracks = 0
            self._new_direction()
            return True
        # rejected: shorten the step (the minimum of a quadratic through f(0), f'(0), f(t), kept in [0.1 t, 0.5 t])
        self.backtracks += 1
        if math.isfinite(loss):
            denom = 2.0 * (loss - self.loss - self.gd * self.t)
            t_new = -self.gd * self.t * self.t / denom if denom > 0 else 0.5 * self.t
            self.t = min(max(t_new, 0.1 * self.t), 0.5 * self.t)
        else:
            self.t *= 0.1
        if self.backtracks > 20:  # no decrease along this direction
            if not self.slots:
                self.converged = True
                self.restore()
                return False
            self.clear()  # start again from the gradient
            self.backtracks = 0
            self._new_direction()
        else:
            torch.add(self.x, self.d, alpha=self.t, out=flat)
        return False

    def _new_direction(self) -> None:
        """``d = -H g`` and the first trial point ``x + t d`` (written into the parameters)."""
        assert self.x is not None and self.g is not None
        d = self.inverse_hessian_times_gradient().neg_()
        gd = float(self.g @ d)
        if not self.slots or not gd < 0:
            # no curvature yet (or it was lost): a gradient step of length at most 1 in the L1 norm
            self.clear()
            d = self.g.neg()
            gd = float(self.g @ d)
            self.t = min(1.0, 1.0 / max(float(self.g.abs().sum()), 1e-12))
        else:
            self.t = 1.0
        if gd == 0.0:
            self.converged = True
        self.d, self.gd = d, gd
        torch.add(self.x, self.d, alpha=self.t, out=self.params.flat)

    def restore(self) -> None:
        """Put the accepted iterate back into the parameters."""
        if self.x is not None:
            self.params.flat.copy_(self.x)


__all__ = ["FlatParams", "LBFGS", "TorchStep"]
