"""Road profiles: ISO 8608 random roads and discrete events (bump, step, pothole), each a ``Road`` that knows its step."""

from __future__ import annotations

from typing import Dict, Optional, Tuple

import numpy as np
import numpy.typing as npt

from . import _suspctl
from ._sim import Road, number, pair, positive

#: ISO 8608 class means of the displacement PSD at n0 = 0.1 cycles/m, m^3.
ISO8608_CLASSES: Dict[str, float] = {c: _suspctl.iso8608_gd(road_class=c) for c in "ABCDEFGH"}
#: ISO 8608 reference spatial frequency, cycles/m.
ISO8608_N0: float = _suspctl.ISO8608_N0
#: ISO 8608's spatial-frequency band, cycles/m.
ISO8608_BAND = (0.011, 2.83)
#: Time a deterministic road's event starts by default, s: after ``ride_metrics``' start-up skip.
EVENT_AT = 5.0


#: Most samples a road holds (a road of 10 million controller periods at 10 samples a period).
MAX_ROAD_SAMPLES = 100_000_000


def _grid(duration: float, dt: float) -> int:
    """Number of samples ``N`` of a road of ``duration`` s at step ``dt`` s (N + 1 values)."""
    duration, dt = positive("duration", duration, "s"), positive("dt", dt, "s")
    n = int(round(duration / dt))
    if not 2 <= n <= MAX_ROAD_SAMPLES:
        raise _suspctl.InvalidInputError(
            f"duration must span 2 to {MAX_ROAD_SAMPLES} samples of dt = {dt} s, got {duration} s"
        )
    return n


def iso8608_road(
    road_class: str,
    speed: float,
    duration: float,
    dt: float,
    *,
    seed: int = 0,
    band: Optional[Tuple[float, float]] = None,
) -> Road:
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
        Seed of the phases. Default ``0``.
    band : (float, float), optional
        Spatial frequencies kept, cycles/m. Default: ISO 8608's
        (0.011, 2.83), cut at the grid's Nyquist ``1 / (2 speed dt)``.

    Returns
    -------
    Road
        Displacement at ``t = 0, dt, ..., N dt``, m (mean zero).

    Examples
    --------
    >>> r = suspctl.iso8608_road("C", 20.0, 10.0, 0.01, seed=1)
    >>> r.shape
    (1001,)
    """
    if not isinstance(road_class, str) or road_class not in ISO8608_CLASSES:
        raise _suspctl.InvalidInputError(f"road_class must be one of {list(ISO8608_CLASSES)}, got {road_class!r}")
    speed = positive("speed", speed, "m/s")
    n = _grid(duration, dt)
    nyquist = 1.0 / (2.0 * speed * dt)
    lo, hi = (ISO8608_BAND[0], min(ISO8608_BAND[1], nyquist)) if band is None else pair("band", band, "cycles/m")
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
    seed = _suspctl.count(name="seed", value=seed, low=0, high=None)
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
    if not 0 <= number("at", at, "s") <= duration:
        raise _suspctl.InvalidInputError(f"at must be in [0, duration] (s), got {at!r}")
    s = (t - at) / length_s
    return t, np.where((s >= 0) & (s <= 1), s, np.nan)


def bump(height: float, length: float, speed: float, duration: float, dt: float, *, at: float = EVENT_AT) -> Road:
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
        Time the tyre reaches the bump, s (after ``ride_metrics``' start-up skip). Default ``5.0``.

    Returns
    -------
    Road
        Displacement, m.
    """
    length, speed = positive("length", length, "m"), positive("speed", speed, "m/s")
    _, s = _event(length / speed, at, duration, dt)
    height = number("height", height, "m")
    return Road(np.nan_to_num(0.5 * height * (1.0 - np.cos(2.0 * np.pi * s))), dt)


def step_road(height: float, duration: float, dt: float, *, at: float = EVENT_AT) -> Road:
    """A step in the road: 0 before ``at``, ``height`` from then on.

    Parameters
    ----------
    height : float
        Height, m (negative for a step down).
    duration, dt : float
        Length and step of the time grid, s.
    at : float
        Time of the step, s (after ``ride_metrics``' start-up skip). Default ``5.0``.

    Returns
    -------
    Road
        Displacement, m.
    """
    t, _ = _event(dt, at, duration, dt)
    return Road(np.where(t >= at, number("height", height, "m"), 0.0), dt)


def pothole(depth: float, length: float, speed: float, duration: float, dt: float, *, at: float = EVENT_AT) -> Road:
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
        Time the tyre reaches the pothole, s (after ``ride_metrics``' start-up skip). Default ``5.0``.

    Returns
    -------
    Road
        Displacement, m.
    """
    depth = positive("depth", depth, "m")
    length, speed = positive("length", length, "m"), positive("speed", speed, "m/s")
    _, s = _event(length / speed, at, duration, dt)
    return Road(np.where(np.isnan(s), 0.0, -depth), dt)
