"""Control primitives and the damper rule: the public functions over the native ones, with their docs and defaults."""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np
import numpy.typing as npt

from . import _suspctl

F64 = npt.NDArray[np.float64]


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
        Default none: no cross term.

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
    return _suspctl.dlqr(G=G, H=H, Q=Q, R=R, N=N)


def zoh(A: npt.ArrayLike, B: npt.ArrayLike, dt: float) -> Tuple[F64, F64]:
    """Exact zero-order-hold discretisation (paper eq. 27).

    Parameters
    ----------
    A : (n, n) array_like
        Continuous state matrix.
    B : (n, m) array_like
        Continuous input matrix.
    dt : float
        Sample period, s (> 0).

    Returns
    -------
    G, H : ndarray
        ``G = expm(A dt)``, ``H = int_0^dt expm(A s) ds B`` (Van Loan's
        augmented exponential).

    Examples
    --------
    >>> G, H = suspctl.zoh([[0, 1], [0, 0]], [[0], [1]], 0.1)
    >>> round(float(H[0, 0]), 12)  # dt^2 / 2
    0.005
    """
    return _suspctl.zoh(A=A, B=B, dt=dt)


def lyap(A: npt.ArrayLike, Q: npt.ArrayLike) -> F64:
    """Solve the continuous Lyapunov equation ``A X + X A' + Q = 0``.

    Parameters
    ----------
    A : (n, n) array_like
        No two eigenvalues may sum to zero.
    Q : (n, n) array_like

    Returns
    -------
    X : (n, n) ndarray

    Examples
    --------
    >>> float(suspctl.lyap([[-2.0]], [[4.0]])[0, 0])
    1.0
    """
    return _suspctl.lyap(A=A, Q=Q)


def dlyap(A: npt.ArrayLike, Q: npt.ArrayLike) -> F64:
    """Solve the discrete Lyapunov equation ``A X A' - X + Q = 0``.

    Parameters
    ----------
    A : (n, n) array_like
        No two eigenvalues may have product one.
    Q : (n, n) array_like

    Returns
    -------
    X : (n, n) ndarray

    Examples
    --------
    >>> float(suspctl.dlyap([[0.5]], [[3.0]])[0, 0])
    4.0
    """
    return _suspctl.dlyap(A=A, Q=Q)


def place(A: npt.ArrayLike, B: npt.ArrayLike, poles: npt.ArrayLike) -> F64:
    """Single-input pole placement: ``eig(A - B K) = poles``.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, 1) array_like
    poles : (n,) array_like of complex
        Distinct; complex poles in conjugate pairs.

    Returns
    -------
    K : (1, n) ndarray

    Raises
    ------
    PoleRequestError
        For repeated or unpaired poles, a wrong count, or an uncontrollable (A, B).

    Examples
    --------
    >>> K = suspctl.place([[0, 1], [0, 0]], [[0], [1]], [-1, -2])
    >>> K.round(12).tolist()
    [[2.0, 3.0]]
    """
    return _suspctl.place(A=A, B=B, poles=poles)


def ctrb(A: npt.ArrayLike, B: npt.ArrayLike) -> F64:
    """Controllability matrix ``[B, A B, ..., A^(n-1) B]``.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like

    Returns
    -------
    (n, n m) ndarray
    """
    return _suspctl.ctrb(A=A, B=B)


def obsv(A: npt.ArrayLike, C: npt.ArrayLike) -> F64:
    """Observability matrix ``[C; C A; ...; C A^(n-1)]``.

    Parameters
    ----------
    A : (n, n) array_like
    C : (p, n) array_like

    Returns
    -------
    (n p, n) ndarray
    """
    return _suspctl.obsv(A=A, C=C)


def is_controllable(A: npt.ArrayLike, B: npt.ArrayLike) -> bool:
    """Whether (A, B) is controllable (PBH rank test via SVD).

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like

    Returns
    -------
    bool
    """
    return _suspctl.is_controllable(A=A, B=B)


def is_observable(A: npt.ArrayLike, C: npt.ArrayLike) -> bool:
    """Whether (A, C) is observable (PBH rank test on the dual pair).

    Parameters
    ----------
    A : (n, n) array_like
    C : (p, n) array_like

    Returns
    -------
    bool
    """
    return _suspctl.is_observable(A=A, C=C)


def is_stabilisable(A: npt.ArrayLike, B: npt.ArrayLike, discrete: bool) -> bool:
    """Whether every unstable mode of (A, B) is controllable (PBH test).

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    discrete : bool
        Unstable means ``|lambda| >= 1`` if True, ``Re lambda >= 0`` if False.

    Returns
    -------
    bool
    """
    return _suspctl.is_stabilisable(A=A, B=B, discrete=discrete)


def damper_coefficient(
    u: float, deflection: float, rate: float, spring_stiffness: float, f_min: float, f_max: float
) -> float:
    """Semiactive damper rule (paper eq. 28-29).

    ``f* = -(u + spring_stiffness * deflection) / rate`` clipped to
    ``[f_min, f_max]``; ``f_max`` when ``|rate| <= 1e-6`` m/s.

    Parameters
    ----------
    u : float
        Target (active) force, N.
    deflection : float
        Suspension deflection, m (4th order: x2 - x1; 2nd order: x1).
    rate : float
        Deflection rate, m/s (4th order: x4 - x3; 2nd order: x2).
    spring_stiffness : float
        lambda_s, N/m.
    f_min, f_max : float
        Damping coefficient range, N s/m.

    Returns
    -------
    float
        Damping coefficient, N s/m.

    Examples
    --------
    >>> round(suspctl.damper_coefficient(-343.45, 0.01, 0.1, 14345, 800, 3000), 9)
    2000.0
    """
    return _suspctl.damper_coefficient(
        u=u, deflection=deflection, rate=rate, spring_stiffness=spring_stiffness, f_min=f_min, f_max=f_max
    )


def damper_force(f: float, deflection: float, rate: float, spring_stiffness: float) -> float:
    """Force of the spring and a damper set to ``f``: ``-(k d + f v)``.

    Parameters
    ----------
    f : float
        Damping coefficient, N s/m.
    deflection : float
        Suspension deflection, m.
    rate : float
        Deflection rate, m/s.
    spring_stiffness : float
        lambda_s, N/m.

    Returns
    -------
    float
        Force on the body, N.
    """
    return _suspctl.damper_force(f=f, deflection=deflection, rate=rate, spring_stiffness=spring_stiffness)
