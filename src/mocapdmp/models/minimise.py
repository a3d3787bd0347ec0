"""L-BFGS over numpy vectors, for the solvers that optimise through a decoder (goal poses, ``latent``, constraints).

They minimise small smooth losses whose gradients come from
:meth:`~mocapdmp.models.model.Model.decode_vjp`; they run on scipy's
L-BFGS-B in float64, so none imports torch, and on one BLAS thread
(:func:`mocapdmp.core.blas.one_blas_thread`: their matrices are small).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..core.blas import one_blas_thread


def minimise(
    objective: Callable[[np.ndarray], tuple[float, np.ndarray]], x0: np.ndarray, iterations: int, *,
    ftol: float = 1e-10, gtol: float = 1e-7,
) -> np.ndarray:  # fmt: skip
    """The minimiser L-BFGS finds from ``x0`` in at most ``iterations`` iterations (``objective``: loss and gradient).

    scipy's L-BFGS-B without bounds, stopping when the loss changes by less
    than ``ftol`` (relative to ``max(|loss|, 1)``; the losses here are of
    order 0.01 to 1, so it is about absolute) or no gradient entry is above
    ``gtol``; at most 1.25 evaluations per iteration, as torch's L-BFGS
    allows, so a hard problem stops in bounded time.
    """
    from scipy.optimize import minimize

    with one_blas_thread():
        res = minimize(
            objective, x0, jac=True, method="L-BFGS-B",
            options={"maxiter": int(iterations), "maxfun": int(iterations * 5 // 4) + 1, "ftol": ftol, "gtol": gtol},
        )  # fmt: skip
    return np.asarray(res.x, dtype=np.float64)


__all__ = ["minimise"]
