"""Control primitives with optional arguments: the native functions take every argument, so their defaults live here."""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np
import numpy.typing as npt

from . import _suspctl


def dlqr(
    G: npt.ArrayLike, H: npt.ArrayLike, Q: npt.ArrayLike, R: npt.ArrayLike, N: Optional[npt.ArrayLike] = None
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Discrete-time LQR for ``x+ = G x + H u``, ``u = -K x``.

    Minimises ``sum x' Q x + u' R u``. The Riccati equation is solved by the
    structure-preserving doubling algorithm and checked by its residual.

    Parameters
    ----------
    G : (n, n) array_like
        Discrete state matrix.
    H : (n, m) array_like
        Discrete input matrix.
    Q : (n, n) array_like
        State weight, symmetric positive semidefinite.
    R : (m, m) array_like or float
        Input weight, symmetric positive definite.
    N : (n, m) array_like, optional
        State-input cross weight: cost ``sum x' Q x + 2 x' N u + u' R u``
        with ``[Q N; N' R]`` positive semidefinite (python-control's ``N``).

    Returns
    -------
    K : (m, n) ndarray
        Optimal gain.
    S : (n, n) ndarray
        Stabilising solution of the discrete algebraic Riccati equation.
    E : (n,) complex ndarray
        Closed-loop eigenvalues of ``G - H K``.

    Raises
    ------
    NotStabilisableError
        If (G, H) is not stabilisable or (Q, G) not detectable.

    Examples
    --------
    >>> K, S, E = suspctl.dlqr([[1.0]], [[1.0]], [[2.0]], 3.0)
    >>> round(float(S[0, 0]), 6)  # (q + sqrt(q^2 + 4 q r)) / 2
    3.645751
    """
    return _suspctl.dlqr(G, H, Q, R, N)
