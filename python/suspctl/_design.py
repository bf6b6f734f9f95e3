"""Design entry points for the paper's switching controllers."""

from __future__ import annotations

from typing import Optional, Tuple

import numpy.typing as npt

from . import _suspctl
from ._controllers import DvscController, OgsController
from ._native import adopt, native
from ._records import R1Search
from ._sim import Model


def design_ogs(
    model: Model,
    *,
    Q: Optional[npt.ArrayLike] = None,
    R: Optional[float] = None,
    m: Optional[int] = None,
    rho: Optional[npt.ArrayLike] = None,
    rho_range: Optional[Tuple[float, float]] = None,
    cover: Optional[npt.ArrayLike] = None,
    last_cover: Optional[npt.ArrayLike] = None,
    margin: Optional[float] = None,
    state_constraints: Optional[Tuple[npt.ArrayLike, npt.ArrayLike]] = None,
) -> OgsController:
    """Design an optimal gain switching (OGS) controller (paper §2).

    A family of discrete LQR gains for weights ``rho_i Q`` and ``R`` whose
    norms grow by a constant ratio (eq. 9 with exponent 1/(m-1)); region
    ``Gamma_i`` is the exact maximal output admissible set of
    ``|k_i (G - H k_i)^t x| <= u_max`` for all t >= 0 (Gilbert & Tan).
    On-line: the highest-index region containing x (nesting is not assumed).

    Parameters
    ----------
    model : QuarterCar4 or QuarterCar2
    Q : (n, n) array_like, optional
        State weight shape. Default ``diag(1, 0.01)`` (2nd order) or ``diag(1, 1, 0.01, 0.01)`` (4th order).
    R : float, optional
        Input weight, 1/N^2. Default ``1.0``.
    m : int, optional
        Number of gains. Default ``5`` (2nd order) or ``10`` (4th order).
    rho : (m,) array_like, optional
        All ``m`` weights, increasing (sets ``m``). Default: chosen
        automatically from ``cover`` and ``last_cover``.
    rho_range : (float, float), optional
        ``(rho_1, rho_m)``; the weights between are spaced by eq. (9).
        Default: chosen automatically, as ``rho``.
    cover : (k, n) array_like, optional
        States region 1 must hold. ``rho_1`` is the largest weight whose
        region holds them scaled by ``1 + margin``; each test is exact and
        bounded (``InvalidInputError`` when states are too large for any
        region, or too slow to decide). Default: the paper's x0.
    last_cover : (k, n) array_like, optional
        States region m must hold (e.g. box vertices). Default: the box
        ``|x_i| <= max(0.1 |x0_i|, 1 mm or 0.01 m/s)``.
    margin : float, optional
        Relative margin on ``cover``. Default ``0.0``.
    state_constraints : (S, s), optional
        Extra constraints ``S x <= s`` on every region. Default none.

    Returns
    -------
    OgsController
        With ``evaluate(x) -> (u, region)``, ``gains``, ``rhos``, ``regions``
        (list of ``(A, b)``), ``report`` and ``cut_vertices``.

    Examples
    --------
    >>> ogs = suspctl.design_ogs(suspctl.QuarterCar2())
    >>> u, region = ogs.evaluate([0.01, 0.1])
    >>> region
    1
    """
    return adopt(
        _suspctl.design_ogs(
            model=native(model),
            Q=Q,
            R=R,
            m=m,
            rho=rho,
            rho_range=rho_range,
            cover=cover,
            last_cover=last_cover,
            margin=margin,
            state_constraints=state_constraints,
        )
    )


def design_dvsc(
    model: Model,
    *,
    poles: Optional[npt.ArrayLike] = None,
    h: Optional[float] = None,
    m: Optional[int] = None,
    R1: Optional[npt.ArrayLike] = None,
    time: Optional[str] = None,
) -> DvscController:
    """Design a discrete variable structure controller (dVSC, paper §3).

    Subcontroller p places the poles ``h^(p-1) * poles``; its ellipsoid is
    ``G_p = {x : x' R_p x <= c_p}`` with ``R_p`` from a Lyapunov equation
    with ``Q_1 = -(A_1' R_1 + R_1 A_1)`` (must be positive definite) and
    ``c_p = u_max^2 / (k_p R_p^-1 k_p')`` (eq. 20). The report gives the
    nesting test (22) per p and whether each subcontroller and ``G_p``
    survive sampling at the controller period.

    Parameters
    ----------
    model : QuarterCar4 or QuarterCar2
    poles : (n,) array_like of complex, optional
        Poles of subcontroller 1, 1/s, continuous time, with Re < 0 (also
        for ``time="discrete"``, which maps them). Default: the paper's §6 data.
    h : float, optional
        Pole ratio (> 1). Default ``1.5`` (2nd order) or ``1.1`` (4th order): the paper's.
    m : int, optional
        Number of subcontrollers. Default ``5`` (2nd order) or ``10`` (4th order): the paper's.
    R1 : (n, n) array_like, optional
        Shape of G_1. Default: the paper's.
    time : {"continuous", "discrete"}, optional
        ``continuous``: the paper's design. ``discrete``: poles mapped by
        ``z = exp(lambda T)``, placed on the ZOH model, discrete Lyapunov
        equations with ``Q_1 = T * Q_1^c`` (from the same R1), stable at the
        controller rate. Default ``"continuous"``.

    Returns
    -------
    DvscController
        With ``evaluate(x) -> (u, region)``, ``gains``, ``shapes``,
        ``levels``, ``q1``, ``poles`` and ``report``.

    Examples
    --------
    >>> d = suspctl.design_dvsc(suspctl.QuarterCar4(), time="discrete")
    >>> all(d.report["sampled_ok"])
    True
    """
    return adopt(_suspctl.design_dvsc(model=native(model), poles=poles, h=h, m=m, R1=R1, time=time))


def search_r1(
    model: Model, cover: npt.ArrayLike, *, time: Optional[str] = None, max_rounds: Optional[int] = None
) -> R1Search:
    """Search a dVSC ``R_1`` automatically (the paper's hardest step).

    Rounds of semidefinite programs (Clarabel's PSD cone) look for an ``R_1``
    with ``Q_1 > 0``, every ``cover`` state inside ``G_1`` and every nesting
    matrix (22) positive definite, for the paper's poles, ``h`` and ``m``.
    Needs suspctl built with the ``sdp`` feature (system OpenBLAS:
    ``MATURIN_PEP517_ARGS="--features sdp" pip install .``); otherwise raises
    NotImplementedError.

    Parameters
    ----------
    model : QuarterCar4 or QuarterCar2
    cover : (k, n) array_like
        States ``G_1`` must contain (m, m/s).
    time : {"continuous", "discrete"}, optional
        Design domain (see ``design_dvsc``). Default ``"continuous"``.
    max_rounds : int, optional
        Largest number of SDP rounds. Default ``30``.

    Returns
    -------
    R1Search
        ``R1`` (ndarray, or None if not found), ``rounds``, and ``reason``
        (None when found, else why not). Pass ``R1`` to ``design_dvsc``.
    """
    return _suspctl.search_r1(model=native(model), cover=cover, time=time, max_rounds=max_rounds)
