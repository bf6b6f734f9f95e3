"""The quarter-car models and the laws that are not designs (passive, semiactive, clipped LQR)."""

from typing import Any, Optional, Tuple

import numpy as np
import numpy.typing as npt

from . import _suspctl
from ._dampers import Damper
from ._dampers import _adopt as _adopt_damper
from ._native import Native, adopt, forward, native

_MODEL_PARAMETERS = """
    Parameters
    ----------
    wheel_mass : float, optional
        Unsprung mass M_w, kg. Default ``28.58``.
    body_mass : float, optional
        Sprung mass M_s, kg. Default ``288.9``.
    tyre_stiffness : float, optional
        lambda_t, N/m. Default ``155900.0``.
    spring_stiffness : float, optional
        Suspension spring lambda_s, N/m. Default ``14345.0``.
    sample_time : float, optional
        Controller period T, s. Default ``0.01``.
    u_max : float, optional
        Actuator force bound, N. Default ``3000.0``.
    f_min : float, optional
        Smallest damping coefficient, N s/m. Default ``800.0``.
    f_max : float, optional
        Largest damping coefficient, N s/m. Default ``3000.0``.
    travel_limit : float, optional
        Suspension travel either way before the end stops, m. Default ``inf``: none.
    end_stop_stiffness : float, optional
        End-stop stiffness beyond ``+-travel_limit``, N/m. Default ``150000.0``.
    damper : IdealDamper, ValveDamper or MrDamper, optional
        The damper the car carries, which ``simulate`` and ``compare`` run.
        Default: the paper's ideal damper.
"""


def _rebuild(cls: type, params: dict, damper: Optional[Damper] = None) -> "_Model":
    """A model of class ``cls`` with ``params`` and ``damper`` (how models are pickled, for executors)."""
    return cls(**params, damper=damper)


class _Model(Native):
    """What every model class shares; ``None`` keeps the paper's parameter."""

    __slots__ = ()

    def __init__(
        self,
        *,
        wheel_mass: Optional[float] = None,
        body_mass: Optional[float] = None,
        tyre_stiffness: Optional[float] = None,
        spring_stiffness: Optional[float] = None,
        sample_time: Optional[float] = None,
        u_max: Optional[float] = None,
        f_min: Optional[float] = None,
        f_max: Optional[float] = None,
        travel_limit: Optional[float] = None,
        end_stop_stiffness: Optional[float] = None,
        damper: Optional[Damper] = None,
    ) -> None:
        if damper is not None and not isinstance(damper, Damper):
            raise TypeError(f"damper must be an IdealDamper, ValveDamper or MrDamper, got {type(damper).__name__}")
        self._hold(
            self._native_type(
                wheel_mass=wheel_mass,
                body_mass=body_mass,
                tyre_stiffness=tyre_stiffness,
                spring_stiffness=spring_stiffness,
                sample_time=sample_time,
                u_max=u_max,
                f_min=f_min,
                f_max=f_max,
                travel_limit=travel_limit,
                end_stop_stiffness=end_stop_stiffness,
                damper=native(damper),
            )
        )

    def __reduce__(self) -> Tuple[Any, ...]:
        return (_rebuild, (type(self), self.params, self.damper))

    damper = property(lambda self: _adopt_damper(self._native.damper), doc="The damper the car carries.")

    A = forward("A", "State matrix ``A`` (n x n) of ``x' = A x + B u``, 1/s and 1/s^2.")
    B = forward("B", "Input matrix ``B`` (n x 1): state rate per N of actuator force.")
    C = forward("C", "Measurement matrix ``C`` (p x n) of ``y = C x``.")
    E = forward(
        "E",
        "Road input matrix ``E`` (n x 1; ``x' = A x + B u + E w``, ``w`` the road displacement in m\n"
        "or its velocity in m/s, see ``road_enters``), or None without a road.",
    )
    road_enters = forward(
        "road_enters", 'What ``E`` multiplies: ``"displacement"`` (m), ``"velocity"`` (m/s), or None without a road.'
    )
    tyre_load = forward(
        "tyre_load",
        "Dynamic tyre load ``l x + g r`` (N, r the road displacement in m) as ``(l, g)``:\n"
        "``l`` (1 x n) and ``g`` (N/m); None without a tyre.",
    )
    deflection_rows = forward(
        "deflection_rows", "Rows ``(c_d, c_v)`` (1 x n each): suspension deflection (m) and its rate (m/s)."
    )
    params = forward("params", "The parameters as a dict, in the constructor's names and units.")
    order = forward("order", "State dimension n.")
    x0 = forward("x0", "The paper's initial state (state units: m and m/s).")

    def discretize(self) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Zero-order-hold discretisation at ``sample_time``.

        Returns
        -------
        G, H : ndarray
            ``x[k+1] = G x[k] + H u[k]``, u in N.
        """
        return self._native.discretize()

    def passive_a(self, f: float) -> npt.NDArray[np.float64]:
        """State matrix of the car on a passive damper.

        Parameters
        ----------
        f : float
            Damping coefficient, N s/m.

        Returns
        -------
        ndarray
            ``A`` (n x n) of ``x' = A x`` with the damper force ``-f`` times the deflection rate.
        """
        return self._native.passive_a(f=f)


class QuarterCar4(_Model, native=_suspctl.QuarterCar4):
    __doc__ = (
        """4th-order quarter car (paper §5.1), state ``[x_w, x_s, v_w, v_s]`` (m, m, m/s, m/s).

    The active model ``x' = A x + B u``: the actuator force ``u`` (N) stands
    in for spring and damper. Measurements ``y = C x`` are (minus the)
    deflection ``x_w - x_s`` and the body velocity; the deflection is
    ``x_s - x_w``, its rate ``v_s - v_w``.
    """
        + _MODEL_PARAMETERS
        + """
    Examples
    --------
    >>> suspctl.QuarterCar4().x0
    [0.015, 0.1, 0.0, 0.0]
    """
    )
    __slots__ = ()


class QuarterCar4Ride(_Model, native=_suspctl.QuarterCar4Ride):
    __doc__ = (
        """The 4th-order quarter car in ride coordinates, state ``[x_s - x_w, v_s, x_w - r, v_w]`` (m, m/s, m, m/s).

    Suspension deflection, body velocity, tyre deflection and wheel velocity,
    driven by the road velocity (``road_enters == "velocity"``): the same physics
    and measurements ``y`` as ``QuarterCar4`` with the same parameters, so a
    law designed on it rides on the road's low frequencies instead of fighting
    them. ``simulate`` takes the road as displacement samples, as for
    ``QuarterCar4``.
    """
        + _MODEL_PARAMETERS
        + """
    Examples
    --------
    >>> [round(v, 3) for v in suspctl.QuarterCar4Ride().x0]
    [0.085, 0.0, 0.015, 0.0]
    """
    )
    __slots__ = ()


class QuarterCar2(_Model, native=_suspctl.QuarterCar2):
    __doc__ = (
        """2nd-order model (paper §5.2): the body on a rigid wheel, state ``[x_s, v_s]`` (m, m/s).

    The active model ``x' = A x + B u``; ``C`` is the identity; the deflection
    is ``x_s``, its rate ``v_s``. Wheel mass and tyre stiffness are unused.
    """
        + _MODEL_PARAMETERS
        + """
    Examples
    --------
    >>> float(suspctl.QuarterCar2(body_mass=300.0).B[1, 0]) * 300.0
    1.0
    """
    )
    __slots__ = ()


MODEL_CLASSES = (QuarterCar4, QuarterCar4Ride, QuarterCar2)


class Passive(Native, native=_suspctl.Passive):
    """A passive damper of constant coefficient ``f``.

    Parameters
    ----------
    f : float
        Damping coefficient, N s/m (finite, >= 0; ``simulate`` also checks
        it against the model's ``[f_min, f_max]``).

    Examples
    --------
    >>> suspctl.Passive(1500.0).f
    1500.0
    """

    __slots__ = ()

    def __init__(self, f: float) -> None:
        self._hold(_suspctl.Passive(f=f))

    f = forward("f", "Damping coefficient, N s/m.")

    def __reduce__(self) -> Tuple[Any, ...]:
        return (Passive, (self.f,))


class SemiactiveLaw(Native, native=_suspctl.SemiactiveLaw):
    """A semiactive law used in cars today, on ``model`` (its rows and damper range).

    Each reads only what a car measures (deflection rate, body velocity and,
    for ``add`` and ``mixed_sh_add``, body acceleration) and commands a
    coefficient in ``[f_min, f_max]``.

    Parameters
    ----------
    model : QuarterCar4 or QuarterCar2
        The car.
    kind : str
        ``"skyhook_two_state"`` (Karnopp et al. 1974), ``"skyhook"``
        (continuous; needs ``c_sky``), ``"groundhook"`` (needs ``c_ground``),
        ``"hybrid"`` (needs ``c_sky``, ``c_ground``, ``alpha``), ``"add"``
        (Savaresi et al. 2005), ``"mixed_sh_add"`` (Savaresi & Spelta 2007;
        needs ``crossover``).
    c_sky, c_ground : float, optional
        Sky and ground dampers, N s/m (>= 0). Default none: each kind names the gains it needs.
    alpha : float, optional
        Skyhook weight of ``hybrid``, in [0, 1]. Default none.
    crossover : float, optional
        Crossover frequency of ``mixed_sh_add``, rad/s (> 0). Default none.

    Examples
    --------
    >>> suspctl.SemiactiveLaw(suspctl.QuarterCar4(), "skyhook", c_sky=2500.0)
    SemiactiveLaw(kind='skyhook', c_sky=2500.0)
    """

    __slots__ = ("_args",)
    _args: Tuple[Any, ...]

    def __init__(
        self,
        model: Any,
        kind: str,
        *,
        c_sky: Optional[float] = None,
        c_ground: Optional[float] = None,
        alpha: Optional[float] = None,
        crossover: Optional[float] = None,
    ) -> None:
        self._hold(
            _suspctl.SemiactiveLaw(
                model=native(model), kind=kind, c_sky=c_sky, c_ground=c_ground, alpha=alpha, crossover=crossover
            )
        )
        # What it was built from, so that it pickles (the native law keeps only the model's rows).
        object.__setattr__(self, "_args", (model, kind, c_sky, c_ground, alpha, crossover))

    def __reduce__(self) -> Tuple[Any, ...]:
        return (_semiactive, self._args)


def _semiactive(*args: Any) -> SemiactiveLaw:
    """A SemiactiveLaw from its constructor's arguments in order (how it is pickled)."""
    model, kind, c_sky, c_ground, alpha, crossover = args
    return SemiactiveLaw(model, kind, c_sky=c_sky, c_ground=c_ground, alpha=alpha, crossover=crossover)


class ClippedLqr(Native, native=_suspctl.ClippedLqr):
    """Linear state feedback ``u = -K x`` (N), clipped at ``u_max`` by the simulator.

    Parameters
    ----------
    K : (1, n) array_like
        Gain row, N per state unit (finite).

    Examples
    --------
    >>> suspctl.ClippedLqr([[2.0, 3.0]]).K.tolist()
    [[2.0, 3.0]]
    """

    __slots__ = ()

    def __init__(self, K: npt.ArrayLike) -> None:
        self._hold(_suspctl.ClippedLqr(K=K))

    @staticmethod
    def design(model: Any, Q: npt.ArrayLike, R: npt.ArrayLike) -> "ClippedLqr":
        """Discrete LQR on the model's discretisation.

        Parameters
        ----------
        model : QuarterCar4, QuarterCar4Ride or QuarterCar2
            The car.
        Q : (n, n) array_like
            State weight (symmetric, positive semidefinite).
        R : (1, 1) array_like
            Force weight, 1/N^2 (positive).

        Returns
        -------
        ClippedLqr
            The law ``u = -K x`` with ``K`` the discrete LQR gain.
        """
        return adopt(_suspctl.ClippedLqr.design(model=native(model), Q=Q, R=R))

    K = forward("K", "Gain row ``K`` (1 x n), N per state unit.")

    def __reduce__(self) -> Tuple[Any, ...]:
        return (ClippedLqr, (self.K,))
