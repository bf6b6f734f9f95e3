"""Controller tables: the exact bytes a firmware runs, loaded and stepped from Python."""

from __future__ import annotations

from typing import Optional

import numpy.typing as npt

from . import _suspctl
from ._controllers import TableController
from ._native import adopt, native
from ._sim import Model, Simulation, check_road_step, road_array


def load_table(data: bytes) -> TableController:
    """Validate a controller table and return a controller that steps it.

    The table format (magic, version, float type, dimensions, counts,
    CRC-32) is documented in ``suspctl_core::table``; every load checks all
    of it. Tables come from ``OgsController.to_bytes``,
    ``DvscController.to_bytes`` or ``EmpcController.to_bytes``.

    Parameters
    ----------
    data : bytes
        The table blob.

    Returns
    -------
    TableController
        With ``step(y) -> (f, u_target, region, status, current)``, ``run(Y)``,
        ``evaluate(x) -> (u, region)``, ``reset(x_hat)``, ``x_hat`` and
        ``header``.

    Raises
    ------
    InvalidInputError
        If the table is truncated, corrupted or inconsistent (the message says which).

    Examples
    --------
    >>> ogs = suspctl.design_ogs(suspctl.QuarterCar2())
    >>> ctl = suspctl.load_table(ogs.to_bytes(dtype="f32"))
    >>> ctl.header["dtype"], ctl.header["law"]
    ('f32', 'polytopes')
    """
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise TypeError(f"data must be the table's bytes (bytes, bytearray or memoryview), got {type(data).__name__}")
    return adopt(_suspctl.load_table(data=bytes(data)))


def simulate_table(
    model: Model,
    table: TableController,
    x0: "npt.ArrayLike",
    steps: int,
    *,
    road: "Optional[npt.ArrayLike]" = None,
) -> Simulation:
    """Simulate a table controller in closed loop, as a firmware would run it.

    Each sample the plant's readings of the table's sensors
    (``table.header["sensors"]``, noise-free: ``y = C x``, and an
    accelerometer with the force still in force from the last sample) go
    through the table's observer, region lookup, saturation and damper
    rule, starting from a zero estimate. The table's mode (chosen at ``to_bytes``) decides
    both what it commands and how the plant realises it.

    As in a car, the sensors read the plant's physics and the table keeps
    its own model (its observer's), so the plant may be another car than the
    design's (a heavier body, a softer tyre, another damper): the run shows
    the design's robustness. Refused (``InvalidInputError`` naming the
    table) is only what cannot be the same sensors: one the plant cannot
    read (a wheel accelerometer without a wheel), or one the force moves at
    another sample or the other way than on the table's model (a 2nd-order
    table on ``QuarterCar4``: its "deflection" is the body position). The
    table does not store its period: it runs at the plant's ``sample_time``.

    Parameters
    ----------
    model : QuarterCar4, QuarterCar4Ride or QuarterCar2
        The plant: any car whose sensors are the table's (see above).
    table : TableController
        From ``load_table``, f32 or f64: it runs in its own arithmetic, as
        its firmware does.
    x0 : (n,) array_like
        Initial plant state (m, m/s).
    steps : int
        Number of samples.
    road : (steps * k + 1,) array_like, optional
        Road displacement under the tyre, m, k samples per period (as in
        ``simulate``); the table's observer does not see it.

    Returns
    -------
    Simulation
        ``region`` 0 marks samples outside every region or fail-safe; ``y``
        holds what the table read each sample (m, m/s, m/s^2 per sensor).

    Examples
    --------
    >>> car = suspctl.QuarterCar2()
    >>> table = suspctl.load_table(suspctl.design_ogs(car).to_bytes())
    >>> suspctl.simulate_table(car, table, car.x0, 50).mode
    'semiactive'
    """
    check_road_step(model, road, steps)
    r = road_array(road)
    run = _suspctl.simulate_table(model=native(model), table=native(table), x0=x0, steps=steps, road=r)
    return Simulation(**run, model=model, road=r)
