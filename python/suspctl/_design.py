"""Design entry points for the paper's switching controllers."""

from __future__ import annotations

from typing import Any, Dict, Optional, Sequence, Tuple

import numpy.typing as npt

from . import _suspctl
from ._controllers import DvscController, OgsController
from ._empc import resolve_progress
from ._native import adopt, native
from ._sim import Model, check_count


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
        State weight shape. Default ``diag(1, 0.01)`` (2nd order) or
        ``diag(1, 1, 0.01, 0.01)`` (4th order).
    R : float, optional
        Input weight, 1/N^2. Default 1.
    m : int, optional
        Number of gains. Default 5 (2nd order) or 10 (4th order).
    rho : (m,) array_like, optional
        All ``m`` weights, increasing (sets ``m``). Default: chosen
        automatically from ``cover`` and ``last_cover``.
    rho_range : (float, float), optional
        ``(rho_1, rho_m)``; the weights between are spaced by eq. (9).
    cover : (k, n) array_like, optional
        States region 1 must hold (default: the paper's x0). ``rho_1`` is the
        largest weight whose region holds them scaled by ``1 + margin``;
        each test is exact and bounded (``InvalidInputError`` when states are
        too large for any region, or too slow to decide).
    last_cover : (k, n) array_like, optional
        States region m must hold (e.g. box vertices; default: the box
        ``|x_i| <= max(0.1 |x0_i|, 1 mm or 0.01 m/s)``).
    margin : float, optional
        Relative margin on ``cover``. Default 0.
    state_constraints : (S, s), optional
        Extra constraints ``S x <= s`` on every region.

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
        _suspctl.design_ogs(native(model), Q, R, m, rho, rho_range, cover, last_cover, margin, state_constraints)
    )


def design_dvsc(
    model: Model,
    *,
    poles: Optional[npt.ArrayLike] = None,
    h: Optional[float] = None,
    m: Optional[int] = None,
    R1: Optional[npt.ArrayLike] = None,
    time: str = "continuous",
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
        Pole ratio (> 1). Default: the paper's (1.1 for 4th order, 1.5 for 2nd).
    m : int, optional
        Number of subcontrollers. Default: the paper's (10, 5).
    R1 : (n, n) array_like, optional
        Shape of G_1. Default: the paper's.
    time : {"continuous", "discrete"}
        ``continuous``: the paper's design. ``discrete``: poles mapped by
        ``z = exp(lambda T)``, placed on the ZOH model, discrete Lyapunov
        equations with ``Q_1 = T * Q_1^c`` (from the same R1), stable at the
        controller rate.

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
    return adopt(_suspctl.design_dvsc(native(model), poles, h, m, R1, time))


def search_r1(model: Model, cover: npt.ArrayLike, *, time: str = "continuous", max_rounds: int = 30) -> Dict[str, Any]:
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
    time : {"continuous", "discrete"}
        Design domain (see ``design_dvsc``).
    max_rounds : int
        Largest number of SDP rounds.

    Returns
    -------
    dict
        ``R1`` (ndarray, or None if not found), ``rounds``, and ``reason``
        (None when found, else why not). Pass ``R1`` to ``design_dvsc``.
    """
    return _suspctl.search_r1(native(model), cover, time, max_rounds)


#: The ride designs ``design_ride`` makes today.
RIDE_METHODS = ("clipped_lqr", "ogs", "dvsc", "empc")


def design_ride(
    car: Model,
    method: str,
    *,
    road_holding: Optional[float] = None,
    travel: Optional[float] = None,
    force: Optional[float] = None,
    road_class: Optional[str] = None,
    speed: Optional[float] = None,
    measurement_std: Optional[Tuple[float, float]] = None,
    force_std: Optional[float] = None,
    frequency_weighting: Optional[bool] = None,
    horizon: int = 3,
    terminal: str = "lqr_invariant",
    progress: Any = False,
    m: Optional[int] = None,
    rho_1: Optional[float] = None,
    h: Optional[float] = None,
    sensors: Optional[Sequence[str]] = None,
    accelerometer_std: Optional[float] = None,
) -> Any:
    """Design a controller for the road, in ride coordinates (``QuarterCar4Ride``).

    The cost per second is ``a_s^2 + road_holding F_t^2 + travel d^2 +
    force u^2`` (body acceleration m/s^2, Wk-weighted by default, dynamic tyre load N, suspension
    travel m, force N), sampled exactly at the car's period (Van Loan), so
    the discrete cost has a state-force cross term. The observer is the
    steady-state Kalman filter of the ride model on the car's sensors
    (deflection and body velocity) with the road velocity of an ISO 8608
    road of ``road_class`` at ``speed`` as process noise.

    Parameters
    ----------
    car : QuarterCar4 or QuarterCar4Ride
        The car (its parameters; the design is in ride coordinates).
    method : {"clipped_lqr", "ogs", "dvsc", "empc"}
        ``"clipped_lqr"``: LQR of the ride cost, saturated, realised by the
        damper rule (Tseng & Hrovat). ``"ogs"``: ``m`` gains of the family
        ``rho J + (1 - rho) R u^2`` (``J`` the ride cost, ``R`` its force
        weight) for ``rho`` from ``rho_1`` to 1, each on its admissible set
        (the force range, and the travel if the car has a ``travel_limit``):
        the ride LQR innermost, softer gains outside. ``"dvsc"``: ``m``
        pole-placed subcontrollers on nested ellipsoids, the innermost with
        the ride LQR's poles, each outer one ``h`` times slower.
        ``"empc"``: explicit MPC of the same cost with the force range and
        the car's travel ``|d| <= travel_limit`` as constraints, so the end
        stops stay out of reach (the car must have a finite
        ``travel_limit``); outside its feasible set it damps as hard as the
        damper can (``u = -(k_s d + f_max v)``). OGS, dVSC and eMPC are designed without the Wk
        filter (4 states).
    road_holding : float, optional
        Weight of the dynamic tyre load, per N^2 (default 1e-5).
    travel : float, optional
        Weight of the suspension travel, per m^2 (default 1000).
    force : float, optional
        Weight of the force, per N^2 (default 0: the body acceleration
        already weighs it by ``1 / M_s^2``).
    road_class : str, optional
        ISO 8608 class ``"A"`` to ``"H"`` the observer expects (default ``"C"``).
    speed : float, optional
        Speed, m/s (default 20).
    measurement_std : (float, float), optional
        Noise std of the deflection (m) and body velocity (m/s) sensors
        (default ``(1e-4, 1e-3)``).
    force_std : float, optional
        Std of the force error the observer cannot know (the damper's), N,
        as process noise through ``H`` (default 100).
    frequency_weighting : bool, optional
        Weigh the body acceleration through ISO 2631-1 Wk, as comfort is
        judged (default True): a 4-state fit of Wk (within 5.5 % of ISO
        2631-1's table over 0.5-80 Hz) appended to the design model (the
        table holds 8 states). Clipped LQR only:
        the other methods take False (the default there).
    horizon : int
        ``"empc"``: the horizon N (default 3).
    terminal : {"lqr_invariant", "none"}
        ``"empc"``: the terminal constraint (default ``"lqr_invariant"``).
    progress : bool or callable, optional
        ``"empc"``: the search's progress, as in ``design_empc`` (True: a
        progress bar; default none).
    m : int, optional
        ``"ogs"``: the number of gains; ``"dvsc"``: of subcontrollers (default 5).
    rho_1 : float, optional
        ``"ogs"``: the softest gain's weight, in (0, 1) (default 0.01: its
        force weighs 100 times the ride cost's).
    h : float, optional
        ``"dvsc"``: the pole ratio between neighbouring subcontrollers, > 1 (default 1.2).
    sensors : sequence of str, optional
        What the observer reads, in the table's order: ``"deflection"``,
        ``"body_velocity"`` (the paper's two, always first; the default),
        then any of ``"body_acceleration"`` and ``"wheel_acceleration"``
        (accelerometers, which production cars carry; a wheel
        accelerometer reads the tyre load the paper's two barely see). The
        table's ``y`` then has one entry per sensor (``header["sensors"]``).
    accelerometer_std : float, optional
        Noise std of each accelerometer, m/s^2 (default 0.05).

    Returns
    -------
    RideController, OgsController, DvscController or EmpcController
        ``RideController`` (clipped LQR): ``K``, ``L``, ``report``,
        ``evaluate``, ``law`` (for ``simulate`` on ``QuarterCar4Ride``),
        ``to_bytes`` and ``export_rust``. The others (OGS, dVSC, eMPC) are
        the classes their own ``design_*`` returns, on the ride state, their
        tables taking the road's observer by default. Every table reads
        only ``y`` and so runs on ``QuarterCar4``.

    Examples
    --------
    >>> ride = suspctl.design_ride(suspctl.QuarterCar4(), "clipped_lqr", road_holding=1e-5)
    >>> table = suspctl.load_table(ride.to_bytes("f64"))
    """
    if method not in RIDE_METHODS:
        raise _suspctl.InvalidInputError(f"method must be one of {list(RIDE_METHODS)}, got {method!r}")
    if method != "clipped_lqr":
        if frequency_weighting:
            raise _suspctl.InvalidInputError(
                f"frequency_weighting: the ride {method} is designed without the Wk filter (pass False)"
            )
        frequency_weighting = False
    check_count("horizon", horizon)
    if isinstance(sensors, str):
        raise _suspctl.InvalidInputError(f"sensors must be a sequence of sensor names, got the string {sensors!r}")
    if m is not None:
        check_count("m", m)
        m = int(m)
    return adopt(
        _suspctl.design_ride(
            native(car),
            method,
            road_holding,
            travel,
            force,
            road_class,
            speed,
            measurement_std,
            force_std,
            frequency_weighting,
            int(horizon),
            terminal,
            resolve_progress(progress),
            m,
            rho_1,
            h,
            None if sensors is None else [str(s) for s in sensors],
            accelerometer_std,
        )
    )
