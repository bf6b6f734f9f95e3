"""Ride analysis: road profiles, comfort and road-holding metrics, comparisons and sweeps.

Roads are displacement arrays on the simulator's grid (one value per sample
time, m), for ``simulate(..., road=...)``. Units are SI throughout.
"""

from __future__ import annotations

import concurrent.futures
import functools
import itertools
import math
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import _suspctl
from ._controllers import TableController
from ._models import ClippedLqr, Passive
from ._records import RideMetrics
from ._sim import (
    Model,
    Road,
    Simulation,
    check_count,
    check_model,
    check_road_step,
    finite_array,
    real_array,
    road_per_period,
    simulate,
)

#: ISO 8608 class means of the displacement PSD at n0 = 0.1 cycles/m, m^3.
ISO8608_CLASSES: Dict[str, float] = {c: _suspctl.iso8608_gd(c) for c in "ABCDEFGH"}
#: ISO 8608 reference spatial frequency, cycles/m.
ISO8608_N0 = 0.1
#: ISO 8608's spatial-frequency band, cycles/m.
ISO8608_BAND = (0.011, 2.83)
#: Gravity for the static tyre load, m/s^2.
GRAVITY = 9.81
#: Start-up transient excluded by default from ``ride_metrics``, s: five time
#: constants of the body mode at f_min = 800 N s/m (zeta 0.2 at 1.1 Hz: 0.72 s),
#: leaving e^-5.5 < 0.5 % of the start-up response. Deterministic roads
#: (``bump``, ``step_road``, ``pothole``) start their event after it by default.
DEFAULT_SKIP = 4.0


def _number(name: str, v: Any, unit: str, positive: bool = False) -> float:
    """``v`` as a float: a finite real number (a Python or numpy int or float, not a bool), > 0 if ``positive``."""
    real = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))
    if not (real and math.isfinite(v) and (v > 0 or not positive)):
        raise _suspctl.InvalidInputError(
            f"{name} must be a finite number{' > 0' if positive else ''} ({unit}), got {v!r}"
        )
    return float(v)


def _grid(duration: float, dt: float) -> int:
    """Number of samples ``N`` of a road of ``duration`` s at step ``dt`` s (N + 1 values)."""
    duration, dt = _number("duration", duration, "s", True), _number("dt", dt, "s", True)
    n = int(round(duration / dt))
    if n < 2:
        raise _suspctl.InvalidInputError(f"duration must span at least 2 samples of dt = {dt} s, got {duration} s")
    return n


def _positive(name: str, v: Any, unit: str) -> float:
    return _number(name, v, unit, positive=True)


def iso8608_road(
    road_class: str, speed: float, duration: float, dt: float, seed: int = 0, band: Optional[Tuple[float, float]] = None
) -> np.ndarray:
    """A random road of ISO 8608 class ``road_class`` driven at ``speed``.

    The displacement PSD is ``Gd(n) = Gd(n0) (n / n0)^-2`` (one-sided, m^3)
    with ``n0 = 0.1`` cycles/m and the class mean ``Gd(n0)``
    (:data:`ISO8608_CLASSES`), on the spatial frequencies ``n`` of ``band``.
    The profile is a sum of cosines on the grid's frequency lines
    ``k / duration`` (Hz; ``n = f / speed``), each of amplitude
    ``sqrt(2 Gd(n) dn)`` and a phase drawn from ``seed``: its periodogram is
    the PSD exactly, and it repeats with period ``duration``.

    Parameters
    ----------
    road_class : str
        ISO 8608 class, ``"A"`` to ``"H"``.
    speed : float
        Vehicle speed, m/s (> 0).
    duration : float
        Length in time, s.
    dt : float
        Sample step, s (the model's ``sample_time``).
    seed : int
        Seed of the phases.
    band : (float, float), optional
        Spatial frequencies kept, cycles/m. Default ISO 8608's
        (0.011, 2.83), cut at the grid's Nyquist ``1 / (2 speed dt)``.

    Returns
    -------
    (N+1,) ndarray
        Displacement at ``t = 0, dt, ..., N dt``, m (mean zero).

    Examples
    --------
    >>> r = suspctl.iso8608_road("C", 20.0, 10.0, 0.01, seed=1)
    >>> r.shape
    (1001,)
    """
    if not isinstance(road_class, str) or road_class not in ISO8608_CLASSES:
        raise _suspctl.InvalidInputError(f"road_class must be one of {list(ISO8608_CLASSES)}, got {road_class!r}")
    speed = _positive("speed", speed, "m/s")
    n = _grid(duration, dt)
    nyquist = 1.0 / (2.0 * speed * dt)
    lo, hi = band if band is not None else (ISO8608_BAND[0], min(ISO8608_BAND[1], nyquist))
    if not (0 < lo < hi <= nyquist):
        raise _suspctl.InvalidInputError(
            f"band must satisfy 0 < low < high <= 1 / (2 speed dt) = {nyquist:.4g} cycles/m, got ({lo}, {hi})"
        )
    dn = 1.0 / (n * dt * speed)
    k = np.arange(n // 2 + 1)
    ns = k * dn
    keep = (ns >= lo) & (ns <= hi) & (k > 0) & (2 * k < n)  # no DC, no Nyquist line
    amp = np.zeros(k.shape)
    amp[keep] = np.sqrt(2.0 * psd_iso8608(road_class, ns[keep]) * dn)
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, k.shape)
    r = np.fft.irfft(0.5 * n * amp * np.exp(1j * phase), n=n)
    return Road(np.append(r, r[0]), dt)


def psd_iso8608(road_class: str, n: npt.ArrayLike) -> np.ndarray:
    """ISO 8608 displacement PSD ``Gd(n)``, m^3, at spatial frequencies ``n`` (cycles/m)."""
    return ISO8608_CLASSES[road_class] * (np.asarray(n, dtype=float) / ISO8608_N0) ** -2.0


def _event(length_s: float, at: float, duration: float, dt: float) -> Tuple[np.ndarray, np.ndarray]:
    """Sample times and the event's local time ``(t - at) / length_s`` in [0, 1] (else NaN)."""
    n = _grid(duration, dt)
    t = np.arange(n + 1) * float(dt)
    if not 0 <= _number("at", at, "s") <= duration:
        raise _suspctl.InvalidInputError(f"at must be in [0, duration] (s), got {at!r}")
    s = (t - at) / length_s
    return t, np.where((s >= 0) & (s <= 1), s, np.nan)


def bump(height: float, length: float, speed: float, duration: float, dt: float, at: float = 5.0) -> np.ndarray:
    """A ``1 - cos`` bump: ``height / 2 (1 - cos(2 pi s / length))`` over its length.

    Parameters
    ----------
    height : float
        Height, m (negative for a dip).
    length : float
        Length along the road, m (> 0).
    speed : float
        Vehicle speed, m/s (> 0).
    duration, dt : float
        Length and step of the time grid, s.
    at : float
        Time the tyre reaches the bump, s (default 5 s, after ``DEFAULT_SKIP``).

    Returns
    -------
    (N+1,) ndarray
        Displacement, m.
    """
    length, speed = _positive("length", length, "m"), _positive("speed", speed, "m/s")
    _, s = _event(length / speed, at, duration, dt)
    height = _number("height", height, "m")
    return Road(np.nan_to_num(0.5 * height * (1.0 - np.cos(2.0 * np.pi * s))), dt)


def step_road(height: float, duration: float, dt: float, at: float = 5.0) -> np.ndarray:
    """A step in the road: 0 before ``at``, ``height`` from then on.

    Parameters
    ----------
    height : float
        Height, m (negative for a step down).
    duration, dt : float
        Length and step of the time grid, s.
    at : float
        Time of the step, s (default 5 s, after ``DEFAULT_SKIP``).

    Returns
    -------
    (N+1,) ndarray
        Displacement, m.
    """
    t, _ = _event(dt, at, duration, dt)
    return Road(np.where(t >= at, _number("height", height, "m"), 0.0), dt)


def pothole(depth: float, length: float, speed: float, duration: float, dt: float, at: float = 5.0) -> np.ndarray:
    """A sharp-edged pothole: the road drops by ``depth`` over ``length``.

    Parameters
    ----------
    depth : float
        Depth, m (> 0).
    length : float
        Length along the road, m (> 0).
    speed : float
        Vehicle speed, m/s (> 0).
    duration, dt : float
        Length and step of the time grid, s.
    at : float
        Time the tyre reaches the pothole, s (default 5 s, after ``DEFAULT_SKIP``).

    Returns
    -------
    (N+1,) ndarray
        Displacement, m.
    """
    depth = _positive("depth", depth, "m")
    length, speed = _positive("length", length, "m"), _positive("speed", speed, "m/s")
    _, s = _event(length / speed, at, duration, dt)
    return Road(np.where(np.isnan(s), 0.0, -depth), dt)


def wk_weighting(f: npt.ArrayLike) -> np.ndarray:
    """|Wk(f)| of ISO 2631-1 (vertical whole-body vibration, seated).

    The product of the band limits (high pass 0.4 Hz, low pass 100 Hz,
    Butterworth), the acceleration-velocity transition (f3 = f4 = 12.5 Hz,
    Q4 = 0.63) and the upward step (f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz,
    Q6 = 0.91), ISO 2631-1:1997 Annex A.

    Parameters
    ----------
    f : array_like
        Frequencies, Hz.

    Returns
    -------
    ndarray
        The weighting's gain at ``f`` (1 at about 6 Hz).
    """
    s = 2j * np.pi * finite_array("f", f)
    w = lambda hz: 2.0 * np.pi * hz  # noqa: E731
    with np.errstate(divide="ignore", invalid="ignore"):
        hh = 1.0 / (1.0 + np.sqrt(2.0) * w(0.4) / s + (w(0.4) / s) ** 2)
    hl = 1.0 / (1.0 + np.sqrt(2.0) * s / w(100.0) + (s / w(100.0)) ** 2)
    ht = (1.0 + s / w(12.5)) / (1.0 + s / (0.63 * w(12.5)) + (s / w(12.5)) ** 2)
    hs = (
        (1.0 + s / (0.91 * w(2.37)) + (s / w(2.37)) ** 2)
        / (1.0 + s / (0.91 * w(3.35)) + (s / w(3.35)) ** 2)
        * (2.37 / 3.35) ** 2
    )
    return np.nan_to_num(np.abs(hh * hl * ht * hs))


def psd(a: npt.ArrayLike, dt: float, segment: int = 4096) -> Tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density of ``a`` by Welch's method (Hann windows, half overlapping).

    Parameters
    ----------
    a : (N,) array_like
        The signal (e.g. body acceleration, m/s^2), sampled every ``dt`` s.
    dt : float
        Sample step, s.
    segment : int
        Samples per window (at most N; default 4096).

    Returns
    -------
    f : ndarray
        Frequencies, Hz.
    p : ndarray
        PSD, units of ``a`` squared per Hz (its integral over ``f`` is the
        signal's variance).
    """
    a = real_array("a", a)
    if a.ndim != 1 or not 2 <= segment <= a.size:
        raise _suspctl.InvalidInputError(
            f"psd needs a 1-D signal of at least segment = {segment} >= 2 samples, got shape {a.shape}"
        )
    w = np.hanning(segment + 1)[:-1]  # periodic Hann
    step = segment // 2
    starts = range(0, a.size - segment + 1, step)
    spec = np.mean(
        [np.abs(np.fft.rfft((a[i : i + segment] - a[i : i + segment].mean()) * w)) ** 2 for i in starts], axis=0
    )
    p = spec * dt / np.sum(w**2)
    p[1 : -1 if segment % 2 == 0 else None] *= 2.0  # one-sided: fold the negative frequencies
    return np.fft.rfftfreq(segment, dt), p


def weighted_rms(a: npt.ArrayLike, dt: float) -> float:
    """RMS of ``a`` (m/s^2, sampled every ``dt`` s) weighted by |Wk| in the frequency domain.

    The weighting multiplies the record's discrete Fourier transform (zero
    phase), so for a record that is a whole number of periods this is the
    RMS of the ISO filter's steady output exactly.
    """
    a = real_array("a", a)
    spec = np.fft.rfft(a)
    spec *= wk_weighting(np.fft.rfftfreq(a.size, dt))
    return float(np.sqrt(np.mean(np.fft.irfft(spec, n=a.size) ** 2)))


def ride_metrics(result: Simulation, skip: float = DEFAULT_SKIP) -> RideMetrics:
    """Comfort and road-holding metrics of a simulation, after the first ``skip`` s.

    Every signal is read at every road sample (``ride_signals``: ``k`` per
    controller period, so between controller samples too) after ``skip``
    (the start-up transient, :data:`DEFAULT_SKIP`); the Wk weighting runs at
    that rate. The damper fractions count controller samples.

    Parameters
    ----------
    result : Simulation
        From ``simulate`` or ``simulate_table`` (it carries the model and road).
    skip : float
        Start-up time excluded, s (>= 0, shorter than the run).

    Returns
    -------
    RideMetrics
        ``weighted_rms_acceleration`` (ISO 2631-1 Wk, m/s^2), the
        unweighted acceleration, tyre load, travel, damper power and end-stop
        fields, each with its unit in :class:`RideMetrics`; tyre entries are
        None for the 2nd-order model (no tyre).
    """
    signals = ride_signals(result)
    assert result.model is not None  # ride_signals refuses a result without one
    p = result.model.params
    if not (math.isfinite(skip) and 0 <= skip):
        raise _suspctl.InvalidInputError(f"skip must be a finite number >= 0 (s), got {skip!r}")
    steps = result.u_applied.size
    period0 = int(math.ceil(skip / p["sample_time"] - 1e-9))
    if period0 >= steps - 1:
        raise _suspctl.InvalidInputError(f"skip = {skip} s leaves fewer than 2 of the run's {steps} samples")
    per = road_per_period(result)
    dt = p["sample_time"] / per
    sig = {k: v[period0 * per :] for k, v in signals.items()}
    u, d, v, accel = sig["force"], sig["travel"], sig["rate"], sig["body_acceleration"]
    out: Dict[str, Any] = {
        "weighted_rms_acceleration": weighted_rms(accel, dt),
        "rms_acceleration": float(np.sqrt(np.mean(accel**2))),
        "rms_travel": float(np.sqrt(np.mean(d**2))),
        "peak_travel": float(np.max(np.abs(d))),
        "mean_damper_power": float(np.mean((-u - p["spring_stiffness"] * d) * v)),
        "samples": int(u.size),
        "end_stop_hits": int(result.end_stop_hits),
        "peak_end_stop_force": float(result.peak_end_stop_force),
    }
    if "tyre_load" in sig:
        tyre = sig["tyre_load"]
        static = (p["body_mass"] + p["wheel_mass"]) * GRAVITY
        rms = float(np.sqrt(np.mean(tyre**2)))
        out.update(
            rms_tyre_load=rms,
            peak_tyre_load=float(np.max(np.abs(tyre))),
            tyre_load_ratio=rms / static,
            lift_off=bool(np.any(static + tyre < 0)),
        )
    else:
        out.update(rms_tyre_load=None, peak_tyre_load=None, tyre_load_ratio=None, lift_off=None)
    if result.f is None:
        out.update(fraction_f_min=None, fraction_f_max=None)
    else:
        f = result.f[period0:]
        at = lambda lim: float(np.mean(np.abs(f - lim) <= 1e-9 * lim))  # noqa: E731
        out.update(fraction_f_min=at(p["f_min"]), fraction_f_max=at(p["f_max"]))
    return RideMetrics(**out)


def ride_signals(result: Simulation) -> Dict[str, np.ndarray]:
    """The ride signals of a simulation at every road sample (``steps * k`` values each).

    With a road of ``k`` samples per period the signals are read at every
    road sample, between controller samples too (the simulator integrates
    them exactly), so a law that switches its damper each period is seen
    as a passenger feels it; without a road, at the sample starts.

    Parameters
    ----------
    result : Simulation
        From ``simulate`` or ``simulate_table`` (it carries the model and road).

    Returns
    -------
    dict of ndarray
        ``t`` (s), ``force`` (suspension force, N), ``body_acceleration``
        (m/s^2: the only force on the body is the suspension's), ``travel``
        (deflection, m), ``rate`` (its rate, m/s), and for a model with a
        tyre ``road`` (m) and ``tyre_load`` (dynamic, ``lambda_t (r - x_w)``, N,
        from the model's ``tyre_load`` rows).
    """
    if not isinstance(result, Simulation):
        raise TypeError(
            f"result must be a suspctl.Simulation (from simulate or simulate_table), got {type(result).__name__}"
        )
    if result.model is None:
        raise _suspctl.InvalidInputError("result carries no model: use suspctl.simulate or suspctl.simulate_table")
    p = result.model.params
    k = road_per_period(result)
    if result.x_fine is not None and result.u_fine is not None:
        u, x = result.u_fine, result.x_fine[: result.u_fine.size]
    else:
        u, x = result.u_applied, result.x[: result.u_applied.size]
    cd, cv = (r.ravel() for r in result.model.deflection_rows)
    t = result.t[0] + np.arange(u.size) * (p["sample_time"] / k)
    out = {"t": t, "force": u, "body_acceleration": u / p["body_mass"], "travel": x @ cd, "rate": x @ cv}
    if result.model.tyre_load is not None:
        road = np.zeros(u.size) if result.road is None else result.road[: u.size]
        row, gain = result.model.tyre_load
        out.update(road=road, tyre_load=x @ np.asarray(row).ravel() + gain * road)
    return out


#: Metrics ``compare`` also gives relative to the baseline.
RELATIVE = ("weighted_rms_acceleration", "rms_acceleration", "rms_tyre_load", "rms_travel", "peak_travel")


def compare(
    model: Model,
    laws: Mapping[str, Any],
    roads: Mapping[str, npt.ArrayLike],
    baseline: Optional[str] = None,
    mode: Optional[str] = None,
    skip: float = DEFAULT_SKIP,
    per_period: int = 1,
    as_frame: bool = True,
) -> Any:
    """Run every law on every road and tabulate ``ride_metrics``.

    Parameters
    ----------
    model : QuarterCar4 or QuarterCar2
        The car (a QuarterCar2 takes only flat roads).
    laws : mapping of name -> law
        Any law ``simulate`` takes (``Passive``, ``SemiactiveLaw``, ``ClippedLqr``,
        designed controllers) or a ``TableController`` (f64), run by ``simulate_table``.
    roads : mapping of name -> array_like
        Road profiles, m, on the model's grid or ``per_period`` times finer
        (all runs start at rest, x = 0).
    baseline : str, optional
        A name in ``laws``: each row also gets ``<metric>_rel``, its value over
        the baseline's on the same road, for the metrics in :data:`RELATIVE`.
    mode : str, optional
        Simulation mode for the laws (default ``semiactive``; tables use their own).
    skip : float
        Start-up transient excluded, s.
    per_period : int
        Road samples per controller period ``k`` (roads made at ``dt =
        sample_time / k``); a road of ``s * k + 1`` samples is a run of ``s`` periods.
    as_frame : bool
        A pandas DataFrame (default) or, with False, a list of dicts.

    Returns
    -------
    pandas.DataFrame or list of dict
        One row per (road, law) in the given orders: ``road``, ``law``, the metrics.
    """
    check_model(model)
    for name, given in (("laws", laws), ("roads", roads)):
        if not isinstance(given, Mapping):
            raise TypeError(f"{name} must be a mapping of names to {name}, got {type(given).__name__}")
    if baseline is not None and baseline not in laws:
        raise _suspctl.InvalidInputError(f"baseline must be one of the laws {list(laws)}, got {baseline!r}")
    check_count("per_period", per_period)
    rows: List[Dict[str, Any]] = []
    for road_name, road in roads.items():
        r = real_array(f"road {road_name!r}", road)
        n, rest = divmod(r.size - 1, per_period)
        if rest or n < 1:
            raise _suspctl.DimensionError(
                f"road {road_name!r} has {r.size} samples, not periods * per_period + 1 = s * {per_period} + 1"
            )
        check_road_step(model, road, n)
        x0 = np.zeros(model.order)
        block = []
        for name, law in laws.items():
            sim = run(model, law, x0, n, r, mode)
            block.append({"road": road_name, "law": name, **ride_metrics(sim, skip)})
        if baseline is not None:
            base = next(b for b in block if b["law"] == baseline)
            for b in block:
                for m in RELATIVE:
                    b[m + "_rel"] = None if base[m] in (None, 0) or b[m] is None else b[m] / base[m]
        rows.extend(block)
    return _table(rows, as_frame)


def run(
    model: Model,
    law: Any,
    x0: npt.ArrayLike,
    steps: int,
    road: Optional[npt.ArrayLike] = None,
    mode: Optional[str] = None,
) -> Simulation:
    """``simulate`` for a law, ``simulate_table`` for a ``TableController`` (which keeps its own mode).

    Parameters
    ----------
    model : QuarterCar4 or QuarterCar2
        The car.
    law : law or TableController
        What ``simulate`` takes, or an f64 table.
    x0 : (n,) array_like
        Initial state (m, m/s).
    steps : int
        Number of periods.
    road : array_like, optional
        Road profile, m (as in ``simulate``).
    mode : str, optional
        Simulation mode of a law.

    Returns
    -------
    Simulation
    """
    from ._tables import simulate_table

    if isinstance(law, TableController):
        return simulate_table(model, law, x0, steps, road=road)
    return simulate(model, law, x0, steps, mode=mode, road=road)


def front(
    model: Model,
    make_law: Callable[[Any], Any],
    values: Sequence[Any],
    road: npt.ArrayLike,
    *,
    executor: Optional[concurrent.futures.Executor] = None,
    per_period: int = 10,
    skip: float = DEFAULT_SKIP,
) -> List[Dict[str, Any]]:
    """One law family's comfort / road-holding front on a road: one row per parameter value.

    Each value's law (``make_law(value)``: a law or an f64 ``TableController``)
    runs from rest on ``road`` through ``sweep``, so any executor spreads the
    points (with a process pool or a cluster ``make_law`` must be picklable:
    a module-level function).

    Parameters
    ----------
    model : QuarterCar4 or QuarterCar4Ride
        The car.
    make_law : callable
        ``value -> law``.
    values : sequence
        The parameter's values, in the order the rows come back.
    road : (steps * per_period + 1,) array_like
        Road displacement, m.
    executor : concurrent.futures.Executor, optional
        Where to run the points (None: in this process, in order).
    per_period : int
        Road samples per controller period (default 10).
    skip : float
        Start-up excluded from the metrics, s (default :data:`DEFAULT_SKIP`).

    Returns
    -------
    list of dict
        ``value``, ``comfort`` (Wk-weighted RMS body acceleration, m/s^2),
        ``road_holding`` (RMS dynamic tyre load, N), ``rms_travel`` and
        ``peak_travel`` (m), and ``error`` (None, or why the point failed; its
        metrics are then None).
    """
    check_count("per_period", per_period)
    r = real_array("road", road)
    point = functools.partial(_front_point, model, make_law, r, per_period, skip)
    rows = sweep(point, {"value": list(values)}, executor=executor)
    keys = ("comfort", "road_holding", "rms_travel", "peak_travel")
    return [{"value": row["value"], **(row["result"] or dict.fromkeys(keys)), "error": row["error"]} for row in rows]


def _front_point(
    model: Model, make_law: Callable[[Any], Any], road: np.ndarray, per_period: int, skip: float, value: Any
) -> Dict[str, float]:
    """One point of ``front`` (module level, so executors can pickle it)."""
    steps, rest = divmod(road.size - 1, per_period)
    if rest or steps < 1:
        raise _suspctl.DimensionError(
            f"road has {road.size} samples, not steps * per_period + 1 with per_period = {per_period}"
        )
    m = ride_metrics(run(model, make_law(value), np.zeros(model.order), steps, road), skip)
    return {
        "comfort": m["weighted_rms_acceleration"],
        "road_holding": m["rms_tyre_load"],
        "rms_travel": m["rms_travel"],
        "peak_travel": m["peak_travel"],
    }


def front_ratio(ours: Any, others: Mapping[str, Sequence[Mapping[str, Any]]]) -> Dict[str, Any]:
    """How far one front lies below the best of others, wherever it shares a road-holding range with one.

    Each front is read as its best comfort at each tyre load or less (the
    lower envelope of its points in the (road holding, comfort) plane),
    linear between its points. At the road-holding values of every point
    inside our range, the ratio is ``ours / min(others covering it)``.

    Parameters
    ----------
    ours : sequence of dict, or mapping of name -> rows
        Rows of ``front`` (``comfort`` and ``road_holding``; failed points
        skipped); several fronts (a mapping) count as the best of them at
        each road holding any of them covers.
    others : mapping of name -> rows
        The fronts to beat.

    Returns
    -------
    dict
        ``worst`` (the largest ratio: below 1 means ours is better everywhere
        it is compared), ``at`` (its road holding, N), ``best_other`` there
        (the family's name) and ``range`` (the road holding compared, N).
    """

    def envelope(rows):
        pts = sorted((r["road_holding"], r["comfort"]) for r in rows if r.get("comfort") is not None)
        if len(pts) < 2:
            raise _suspctl.InvalidInputError("a front needs at least 2 points that ran")
        x, y = np.array(pts).T
        return x, np.minimum.accumulate(y)  # at each road holding, the best comfort at that tyre load or less

    def best(envelopes, g):
        there = [(float(np.interp(g, x, y)), k) for k, (x, y) in envelopes.items() if x[0] <= g <= x[-1]]
        return min(there) if there else None

    mine = {k: envelope(v) for k, v in (ours.items() if isinstance(ours, Mapping) else [("ours", ours)])}
    theirs = {k: envelope(v) for k, v in others.items()}
    lo, hi = min(x[0] for x, _ in mine.values()), max(x[-1] for x, _ in mine.values())
    grid = np.unique(np.concatenate([x for x, _ in [*mine.values(), *theirs.values()]]))
    worst, covered = None, []
    for g in grid[(grid >= lo) & (grid <= hi)]:
        ours_g, other = best(mine, g), best(theirs, g)
        if ours_g is None or other is None:
            continue
        covered.append(g)
        ratio = ours_g[0] / other[0]
        if worst is None or ratio > worst[0]:
            worst = (ratio, float(g), other[1])
    if worst is None:
        raise _suspctl.InvalidInputError("the fronts share no road-holding range")
    return {
        "worst": worst[0],
        "at": worst[1],
        "best_other": worst[2],
        "range": (float(min(covered)), float(max(covered))),
    }


def _table(rows: List[Dict[str, Any]], as_frame: bool) -> Any:
    """``rows`` as a DataFrame (pandas is a dependency), or as they are with ``as_frame=False``."""
    if not as_frame:
        return rows
    import pandas as pd

    return pd.DataFrame(rows)


def sweep(
    fn: Callable[..., Any],
    grid: Union[Mapping[str, Sequence[Any]], Sequence[Mapping[str, Any]]],
    executor: Optional[concurrent.futures.Executor] = None,
) -> List[Dict[str, Any]]:
    """Evaluate ``fn(**params)`` over a parameter grid, on any executor.

    Parameters
    ----------
    fn : callable
        Called with each point's parameters as keywords. With a process pool
        or a cluster it must be picklable (a module-level function).
    grid : mapping of name -> values, or sequence of mappings
        A mapping is expanded to its Cartesian product (the last name
        varying fastest); a sequence is taken point by point.
    executor : concurrent.futures.Executor, optional
        Where to run (a ``ProcessPoolExecutor``, ``dask.distributed.Client.get_executor()``,
        a Ray executor, ...). None runs in this process, in order.

    Returns
    -------
    list of dict
        In grid order: the point's parameters, then ``result`` (``fn``'s return,
        None on failure) and ``error`` (None, or the exception's type and
        message: a failing point does not lose the others).

    Examples
    --------
    >>> [r["result"] for r in suspctl.sweep(pow, {"base": [2, 3], "exp": [2]})]
    [4, 9]
    """
    if not callable(fn):
        raise TypeError(f"fn must be a callable taking the grid's names as keywords, got {fn!r}")
    points = _points(grid)
    _check_executor(executor)
    if executor is None:
        outcomes = [_call(fn, p) for p in points]
    else:
        futures = [executor.submit(_call, fn, p) for p in points]
        outcomes = [_outcome(f) for f in futures]
    return [{**p, "result": res, "error": err} for p, (res, err) in zip(points, outcomes)]


def _check_executor(executor: Any) -> None:
    """Raise ``InvalidInputError`` unless ``executor`` is None or has ``submit`` (a string once failed deep inside)."""
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise _suspctl.InvalidInputError(
            f"executor must be a concurrent.futures.Executor (with submit) or None, got {executor!r}"
        )


def _points(grid: Union[Mapping[str, Sequence[Any]], Sequence[Mapping[str, Any]]]) -> List[Dict[str, Any]]:
    """The grid's points as dicts, in order."""
    if isinstance(grid, Mapping):
        names = list(grid)
        for name in names:
            if isinstance(grid[name], (str, bytes)) or not hasattr(grid[name], "__iter__"):
                raise _suspctl.InvalidInputError(f"grid[{name!r}] must be a sequence of values, got {grid[name]!r}")
        return [dict(zip(names, vals)) for vals in itertools.product(*(list(grid[n]) for n in names))]
    if isinstance(grid, (str, bytes)) or not hasattr(grid, "__iter__") or not all(isinstance(p, Mapping) for p in grid):
        raise TypeError(f"grid must be a mapping of names to value sequences, or a sequence of mappings, got {grid!r}")
    return [dict(p) for p in grid]


def _outcome(future: "concurrent.futures.Future[Tuple[Any, Optional[str]]]") -> Tuple[Any, Optional[str]]:
    """A point's outcome, or the executor's own failure for it (a worker lost, ``fn`` not picklable)."""
    try:
        return future.result()
    except Exception as e:  # noqa: BLE001 - the executor failed this point only
        return None, f"{type(e).__name__}: {e}"


def _call(fn: Callable[..., Any], params: Dict[str, Any]) -> Tuple[Any, Optional[str]]:
    """``(fn(**params), None)``, or ``(None, "Type: message")`` if it raised."""
    try:
        return fn(**params), None
    except Exception as e:  # noqa: BLE001 - reported with its point, the sweep goes on
        return None, f"{type(e).__name__}: {e}"


#: Outputs of ``frequency_response``, per unit road displacement.
RESPONSES = ("body_acceleration", "tyre_load", "travel")


def linear_loop(model: Model, law: Any) -> np.ndarray:
    """Closed-loop state matrix of a linear law: ``Passive(c)`` (spring and damper c) or
    ``ClippedLqr`` unsaturated (active, ``A - B K``)."""
    if isinstance(law, Passive):
        lo, hi = model.params["f_min"], model.params["f_max"]
        if not lo <= law.f <= hi:  # simulate refuses it too: no damper of this car gives it
            raise _suspctl.InvalidInputError(
                f"law (passive): {law.f:g} N s/m is outside [f_min, f_max] = [{lo:g}, {hi:g}]"
            )
        return np.asarray(model.passive_a(law.f))
    if isinstance(law, ClippedLqr):
        return np.asarray(model.A) - np.asarray(model.B) @ np.asarray(law.K)
    raise _suspctl.InvalidInputError(f"law must be a linear law (Passive or ClippedLqr), got {type(law).__name__}")


def frequency_response(model: Model, law: Any, f: npt.ArrayLike) -> Dict[str, np.ndarray]:
    """Frequency responses to road displacement of the continuous closed loop of a linear law.

    Parameters
    ----------
    model : QuarterCar4 or QuarterCar4Ride
        The car (it must take a road).
    law : Passive or ClippedLqr
        A linear law (ClippedLqr as if it never saturated).
    f : array_like
        Frequencies, Hz.

    Returns
    -------
    dict of complex ndarray
        ``body_acceleration`` (m/s^2 per m), ``tyre_load`` (N per m) and
        ``travel`` (m per m) at ``f``.
    """
    check_model(model)
    f = np.atleast_1d(finite_array("f", f))
    if model.E is None:
        raise _suspctl.InvalidInputError("model takes no road input (the 2nd-order model): use QuarterCar4")
    a_cl, e = linear_loop(model, law), np.asarray(model.E)[:, 0]
    cd, _ = (r.ravel() for r in model.deflection_rows)
    body = np.asarray(model.C)[1]  # body velocity row
    tyre, tyre_road = model.tyre_load
    resp = {k: np.empty(f.shape, dtype=complex) for k in ("body_acceleration", "tyre_load", "travel")}
    n = a_cl.shape[0]
    for i, fi in enumerate(f):
        s = 2j * np.pi * fi
        w = s if model.road_enters == "velocity" else 1.0  # the input per m of road displacement
        xr = np.linalg.solve(s * np.eye(n) - a_cl, e * w)
        resp["body_acceleration"][i] = body @ (a_cl @ xr + e * w)
        resp["tyre_load"][i] = np.asarray(tyre).ravel() @ xr + tyre_road
        resp["travel"][i] = cd @ xr
    return resp


def state_space(model: Model) -> Any:
    """The model as a python-control ``StateSpace``: inputs force and road, outputs the state.

    ``x' = A x + [B E] [u; w]``, ``y = x`` (the model's state order and
    units), with the signals named; ``w`` is the road displacement (input
    ``road``, m) or, for ``QuarterCar4Ride``, its velocity (``road_velocity``,
    m/s). Needs python-control (``pip install control``).

    Parameters
    ----------
    model : QuarterCar4, QuarterCar4Ride or QuarterCar2
        The car (the active model: no spring or damper in ``A``; a
        QuarterCar2's road column is zero).

    Returns
    -------
    control.StateSpace
        Inputs ``force`` (N) and ``road`` (m) or ``road_velocity`` (m/s);
        outputs the states (m, m/s).
    """
    try:
        import control
    except ImportError as e:
        raise ImportError("state_space needs python-control: pip install control") from e
    check_model(model)
    a = np.asarray(model.A)
    b = np.asarray(model.B)
    road_in = np.zeros_like(b) if model.E is None else np.asarray(model.E)
    n = a.shape[0]
    ride = model.road_enters == "velocity"
    names = (
        ["deflection", "v_body", "tyre_deflection", "v_wheel"]
        if ride
        else ["x_wheel", "x_body", "v_wheel", "v_body"]
        if n == 4
        else ["x_body", "v_body"]
    )
    road = "road_velocity" if ride else "road"
    return control.ss(
        a, np.hstack([b, road_in]), np.eye(n), np.zeros((n, 2)), inputs=["force", road], outputs=names, states=names
    )
