"""The observer-based compensator: state feedback on the estimate of a Luenberger observer."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..core.system import LinearSystem
from .feasibility import gain_matrix, numeric_linear

__all__ = ["compensator"]


def compensator(lin: LinearSystem, K: Any, L: Any, params: Mapping[Any, Any] | None = None
                ) -> LinearSystem:
    """Regulator ``u = -K x̂`` with the observer of gain L, as one system from y to u.

    ``A_c = A - B K - L C + L D K``, ``B_c = L``, ``C_c = -K``, ``D_c = 0``. The loop it closes
    with the plant has the eigenvalues of ``A - B K`` and of ``A - L C`` (separation).

    Parameters
    ----------
    lin : LinearSystem
        The plant's linear model.
    K : array_like
        Inputs x states, e.g. from `place` or `lqr`.
    L : array_like
        States x outputs, e.g. from `observer`.
    params : mapping, optional
        Parameter values for a symbolic `lin`.

    Returns
    -------
    LinearSystem
        States ``<state>_hat``; inputs named as the plant's outputs and outputs named as the
        plant's inputs, so that `interconnect` joins the two by name.

    Raises
    ------
    ModelError
        For gains of the wrong shape or missing parameters.

    Examples
    --------
    >>> lin = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]],
    ...                    states=["x", "v"], inputs=["F"], outputs=["y"])
    >>> comp = compensator(lin, [[2.0, 3.0]], [[9.0], [20.0]])
    >>> comp.A
    array([[ -9.,   1.],
           [-22.,  -3.]])
    >>> comp.inputs, comp.outputs
    ([y], [F])
    """
    num = numeric_linear(lin, params, "compensator")
    A, B, C, D = (np.asarray(M, dtype=float) for M in num)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    K = gain_matrix(K, (m, n), "K", "compensator", "inputs x states")
    L = gain_matrix(L, (n, p), "L", "compensator", "states x outputs")
    return LinearSystem(A - B @ K - L @ C + L @ D @ K, L, -K, np.zeros((m, p)),
                        states=[f"{x.name}_hat" for x in num.states], inputs=num.outputs,
                        outputs=num.inputs)
