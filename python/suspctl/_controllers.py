"""The designed controllers, the mpQP solution and the table controller (the public classes)."""

import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import _suspctl
from ._native import Native, forward
from ._records import TableRun

F64 = npt.NDArray[np.float64]
PathLike = Union[str, "os.PathLike[str]"]


class _Cuts(Native):
    """Plots' 2-D cuts of a partition's regions."""

    __slots__ = ()

    def cut_vertices(self, i: int, *, fixed: Optional[Sequence[Tuple[int, float]]] = None) -> F64:
        """Vertices of region ``i`` cut with some coordinates held, for plots.

        Parameters
        ----------
        i : int
            Region, 1-based.
        fixed : sequence of (int, float), optional
            Coordinates held as ``(index, value)`` (state units); 2 free
            coordinates must remain. Default: none (a model of 2 states).

        Returns
        -------
        (k, 2) ndarray
            The cut's vertices in the free coordinates, in order around it.
        """
        return self._native.cut_vertices(i=i, fixed=fixed)


def _write_rust(path: PathLike, blob: bytes, name: str) -> PathLike:
    """Writes ``blob`` to ``path`` as Rust source naming the table ``name``; returns ``path``."""
    if not isinstance(path, (str, os.PathLike)):
        # open() would take an int as a file descriptor (True as stdout).
        raise TypeError(f"path must be a str or os.PathLike, got {type(path).__name__}")
    source = _suspctl.load_table(data=blob).rust_source(name=name)
    with open(path, "w", encoding="utf-8") as out:
        out.write(source)
    return path


class _Designed(Native):
    """What every designed controller shares: ``evaluate`` and its table."""

    __slots__ = ()

    def evaluate(self, x: npt.ArrayLike) -> Tuple[float, int]:
        """The law at one state, as the on-line core computes it.

        Parameters
        ----------
        x : (n,) array_like
            State, in the model's units (m, m/s).

        Returns
        -------
        u : float
            Force, N.
        region : int
            The 1-based region; 0 if ``x`` is outside every region (the
            design's fallback, saturated).
        """
        return self._native.evaluate(x=x)

    def to_bytes(
        self,
        *,
        dtype: str = "f64",
        mode: Optional[str] = None,
        W: Optional[npt.ArrayLike] = None,
        V: Optional[npt.ArrayLike] = None,
    ) -> bytes:
        """The controller as a table blob (see ``suspctl.load_table``).

        Parameters
        ----------
        dtype : {"f64", "f32"}
            The table's float (``"f32"`` for an FPU of single precision, as a
            Cortex-M4F's). Default ``"f64"``.
        mode : str, optional
            Damper mode (one of ``suspctl.MODES``). Default ``"semiactive"``.
        W, V : array_like, optional
            Process (n x n) and measurement (p x p) noise of the table's
            Kalman observer. Default: the design's own (a ride design's road
            and sensors) or the paper's.

        Returns
        -------
        bytes
            The table.
        """
        return self._native.to_bytes(dtype=dtype, mode=mode, W=W, V=V)

    def export_rust(
        self,
        path: PathLike,
        *,
        name: str = "controller",
        dtype: str = "f64",
        mode: Optional[str] = None,
        W: Optional[npt.ArrayLike] = None,
        V: Optional[npt.ArrayLike] = None,
    ) -> PathLike:
        """Writes the table as Rust source for a firmware to ``include!``.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write.
        name : str
            The Rust constant's name. Default ``"controller"``.
        dtype, mode, W, V
            As in ``to_bytes``.

        Returns
        -------
        path
            The file written.
        """
        return _write_rust(path, self.to_bytes(dtype=dtype, mode=mode, W=W, V=V), name)


_GAINS = forward("gains", "Gains as an (m, n) array (``u = -k x``, N per state unit).")


class OgsController(_Designed, _Cuts, native=_suspctl.OgsController):
    """An optimal gain switching controller, made by ``suspctl.design_ogs``.

    ``evaluate(x)`` gives ``(u, region)`` as the on-line core computes them;
    ``gains``, ``rhos``, ``regions`` and ``report`` describe the design;
    ``to_bytes`` and ``export_rust`` give its table for a firmware.
    """

    __slots__ = ()

    gains = _GAINS
    rhos = forward("rhos", "Weights ``rho_i``, one per gain.")
    regions = forward("regions", "Regions as a list of ``(A, b)`` with ``Gamma_i = {x : A x <= b}`` (unit-norm rows).")
    report = forward("report", "The design report (``suspctl.OgsReport``).")

    def _summary(self) -> str:
        return f"regions={self.report.regions}, u_max={self.report.u_max:g}"


class DvscController(_Designed, native=_suspctl.DvscController):
    """A discrete variable structure controller, made by ``suspctl.design_dvsc``.

    ``evaluate(x)`` gives ``(u, region)`` as the on-line core computes them;
    ``gains``, ``shapes``, ``levels``, ``q1``, ``poles`` and ``report``
    describe the design; ``to_bytes`` and ``export_rust`` give its table.
    """

    __slots__ = ()

    gains = _GAINS
    shapes = forward("shapes", "Ellipsoid shapes ``R_p`` as a list of (n, n) arrays.")
    levels = forward("levels", "Levels ``c_p`` (eq. 20).")
    q1 = forward("q1", "``Q_1`` of the Lyapunov equations (n x n).")
    poles = forward("poles", "Poles of each subcontroller (continuous: s-plane, 1/s; discrete: z-plane).")
    report = forward("report", "The design report (``suspctl.DvscReport``).")

    def _summary(self) -> str:
        return f"subcontrollers={len(self.levels)}, time={self.report.time!r}"


class EmpcController(_Designed, _Cuts, native=_suspctl.EmpcController):
    """An explicit MPC controller, made by ``suspctl.design_empc``, ``suspctl.design_itoc`` or ``suspctl.design_ride``.

    ``evaluate(x)`` gives ``(u, region)`` (region 0 outside the feasible
    set: the fallback, saturated; the LQR law of the same cost, or for a
    ride design the hardest damper law); ``regions``, ``report`` and
    ``first_moves`` describe the partition; ``verify`` checks it against
    direct QP solutions at ``sample_feasible`` states; ``cut_vertices``
    gives 2-D cuts for plots; ``merge`` and ``online`` describe the merged
    law and search tree that ``to_bytes`` and ``export_rust`` write as a
    table (the tree's knobs are theirs: ``tree_copies``, ``leaves``).
    """

    __slots__ = ()

    regions = forward(
        "regions",
        "Regions as a list of dicts: ``active``, ``A``, ``b`` (``A x <= b``), ``K``, ``k`` (the whole\n"
        "input sequence ``U = K x + k``, N), ``centre``, ``radius``.",
    )
    first_moves = forward(
        "first_moves",
        "First moves as an (m, n + 1) array: row i is ``[k_i, c_i]`` with ``u = c_i - k_i x`` (N),\n"
        "the tables' convention.",
    )
    report = forward(
        "report",
        "The design report (``suspctl.EmpcReport``, or ``suspctl.ItocReport`` for ``design_itoc``);\n"
        "``partial`` says why a bounded search stopped early.",
    )
    problem = forward(
        "problem",
        "The condensed mpQP as a dict ``H, f, F, A, b, B`` (``min 1/2 z'Hz + (F x + f)'z s.t.\n"
        "A z <= b + B x``, z the inputs in N) and the state box ``theta_A, theta_b``: to hand the\n"
        "same problem to another solver.",
    )

    def _summary(self) -> str:
        r = self.report
        return f"horizon={r.horizon}, terminal={r.terminal!r}, regions={r.regions}, partial={r.partial!r}"

    merge = forward(
        "merge",
        "Merging alone, without the search tree (``suspctl.MergeReport``): fast on the largest partitions.",
    )

    def verify(self, *, samples: Optional[int] = None, seed: int = 0) -> Any:
        """Checks the partition against direct QP solutions at seeded feasible states.

        Parameters
        ----------
        samples : int, optional
            States to check. Default ``10000``.
        seed : int
            Seed of the states (``sample_feasible``'s). Default ``0``.

        Returns
        -------
        Verification
            ``max_error`` (N), ``uncovered`` and ``conflicts``.
        """
        return self._native.verify(samples=samples, seed=seed)

    def sample_feasible(self, count: int, *, seed: int = 0) -> F64:
        """Seeded states inside the feasible set.

        Hit-and-run in the joint polytope of states and input sequences, so
        uniform there however small the set is in the box.

        Parameters
        ----------
        count : int
            How many states.
        seed : int
            The seed. Default ``0``.

        Returns
        -------
        (count, n) ndarray
            The states (m, m/s).
        """
        return self._native.sample_feasible(count=count, seed=seed)

    def online(self, *, tree_copies: Optional[int] = None, leaves: Optional[str] = None) -> Any:
        """The on-line form that ``to_bytes`` writes with the same ``tree_copies`` and ``leaves``.

        Parameters
        ----------
        tree_copies, leaves : optional
            As in ``to_bytes``.

        Returns
        -------
        OnlineReport
            Merging, the search tree and its worst lookup (``worst_rows``).
        """
        return self._native.online(tree_copies=tree_copies, leaves=leaves)

    def to_bytes(
        self,
        *,
        dtype: str = "f64",
        mode: Optional[str] = None,
        W: Optional[npt.ArrayLike] = None,
        V: Optional[npt.ArrayLike] = None,
        tree_copies: Optional[int] = None,
        leaves: Optional[str] = None,
        allow_partial: bool = False,
    ) -> bytes:
        """The controller as a table blob (kind 3: merged regions, search tree, fallback).

        Parameters
        ----------
        dtype, mode, W, V
            As in ``OgsController.to_bytes``.
        tree_copies : int, optional
            Bound on a region's leaf entries (at least 1): more take more
            flash and give a shorter worst lookup. Default ``12``.
        leaves : {"candidates", "law"}, optional
            ``"law"`` makes each leaf one law, checking only the feasible
            set's facets. Default ``"candidates"``.
        allow_partial : bool
            Write a partial design's table (``report.partial``), which leaves
            feasible states to the fallback, unmarked. Default ``False``: refused.

        Returns
        -------
        bytes
            The table (see ``suspctl.load_table``).
        """
        return self._native.to_bytes(
            dtype=dtype, mode=mode, W=W, V=V, tree_copies=tree_copies, leaves=leaves, allow_partial=allow_partial
        )

    def export_rust(
        self,
        path: PathLike,
        *,
        name: str = "controller",
        dtype: str = "f64",
        mode: Optional[str] = None,
        W: Optional[npt.ArrayLike] = None,
        V: Optional[npt.ArrayLike] = None,
        tree_copies: Optional[int] = None,
        leaves: Optional[str] = None,
        allow_partial: bool = False,
    ) -> PathLike:
        """Writes the table as Rust source for a firmware to ``include!``.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write.
        name : str
            The Rust constant's name. Default ``"controller"``.
        dtype, mode, W, V, tree_copies, leaves, allow_partial
            As in ``to_bytes``.

        Returns
        -------
        path
            The file written.
        """
        blob = self.to_bytes(
            dtype=dtype, mode=mode, W=W, V=V, tree_copies=tree_copies, leaves=leaves, allow_partial=allow_partial
        )
        return _write_rust(path, blob, name)


class MpqpSolution(Native, native=_suspctl.MpqpSolution):
    """The explicit solution of an mpQP, made by ``suspctl.solve_mpqp``."""

    __slots__ = ()

    def evaluate(self, th: npt.ArrayLike) -> Tuple[int, Optional[F64]]:
        """The region and optimiser at one parameter.

        Parameters
        ----------
        th : (d,) array_like
            The parameter, of the box's length (finite).

        Returns
        -------
        region : int
            The first region holding ``th``, 1-based as everywhere in suspctl; 0 if none does.
        z : ndarray or None
            The optimiser there, None outside.
        """
        return self._native.evaluate(th=th)

    regions = forward(
        "regions", "Regions as a list of dicts: ``active``, ``A``, ``b``, ``K``, ``k``, ``centre``, ``radius``."
    )
    report = forward("report", "The search report (``suspctl.MpqpReport``).")

    def _summary(self) -> str:
        return f"regions={self.report.regions}, partial={self.report.partial!r}"


class TableController(Native, native=_suspctl.TableController):
    """A controller over a validated table, made by ``suspctl.load_table``.

    ``step(y)`` runs one sample of the exact on-line code a firmware runs
    (observer, lookup, saturation, damper rule); ``run(Y)`` many;
    ``reset``, ``x_hat``, ``header`` and ``to_bytes`` inspect it. The table
    is validated once, when it is loaded.
    """

    __slots__ = ()

    def __copy__(self) -> "TableController":
        raise TypeError("a TableController holds a running state: suspctl.load_table(t.to_bytes()) gives a fresh one")

    def __deepcopy__(self, memo: Dict[int, Any]) -> "TableController":
        return self.__copy__()

    def step(self, y: npt.ArrayLike) -> Tuple[float, float, int, int, float]:
        """One sample of the on-line code.

        Parameters
        ----------
        y : (p,) array_like
            The table's ``p`` measurements (``header.sensors``; the paper's
            deflection measurement and body velocity as the model's ``C x``).

        Returns
        -------
        f : float
            Damping coefficient commanded, N s/m.
        u_target : float
            The law's force before the damper rule, N.
        region : int
            1-based; 0 outside every region.
        status : int
            0 ok, 1 outside every region, 2 measurement fault (a non-finite
            ``y``: the fail-safe), 3 estimator reset.
        current : float
            Valve current commanded, A, by a table that holds its damper's
            valve map: the current at which the map gives the damper force
            the target asks at the estimated deflection and rate (the
            hardest current at zero rate, the map's fail-safe current in
            the fail-safe cases). 0.0 without a map: the table commands the
            coefficient ``f``.
        """
        return self._native.step(y=y)

    def run(self, Y: npt.ArrayLike) -> TableRun:
        """Steps through the rows of ``Y`` from the current state.

        Parameters
        ----------
        Y : (N, p) array_like
            A measurement per row, as in ``step``.

        Returns
        -------
        TableRun
            Arrays ``f``, ``u_target``, ``region``, ``status``, ``current``, as in ``step``.
        """
        return self._native.run(Y=Y)

    def reset(self, *, x_hat: Optional[npt.ArrayLike] = None) -> None:
        """Sets the estimate and forgets the command in force.

        Parameters
        ----------
        x_hat : (n,) array_like, optional
            The estimate (finite, state units). Default: zero.
        """
        self._native.reset(x_hat=x_hat)

    def _summary(self) -> str:
        h = self.header
        return f"law={h.law!r}, dtype={h.dtype!r}, order={h.order}, regions={h.regions}, bytes={h.bytes}"

    x_hat = forward("x_hat", "The current state estimate (n,), state units.")
    header = forward("header", "The header's fields (``suspctl.TableHeader``).")

    def to_bytes(self) -> bytes:
        """The table bytes.

        Returns
        -------
        bytes
            The table, as loaded.
        """
        return self._native.to_bytes()

    def evaluate(self, x: npt.ArrayLike) -> Tuple[float, int]:
        """The table's law at state ``x``, without the observer, by the exact on-line code.

        An explicit-MPC table that stores one half of an odd law
        (``header.mirror_axis`` = j) reports, for ``x[j] < 0``, the stored
        region of ``-x``.

        Parameters
        ----------
        x : (n,) array_like
            State, in the model's units.

        Returns
        -------
        u : float
            Force before the damper rule, N.
        region : int
            1-based; 0 outside every region (the fallback).
        """
        return self._native.evaluate(x=x)

    def latency(self, X: npt.ArrayLike, *, repeats: int = 21) -> float:
        """Median time of one law lookup (``evaluate``) over the rows of ``X``.

        ``repeats`` timed passes over every row in Rust (no Python in the
        loop); the median pass divided by the row count. Indicative: the
        criterion benchmarks give the project's latency figures.

        Parameters
        ----------
        X : (k, n) array_like
            States, 1 to 100,000 rows.
        repeats : int
            Timed passes, 1 to 10,001. Default ``21``.

        Returns
        -------
        float
            ns per lookup.
        """
        return self._native.latency(X=X, repeats=repeats)


class RideController(_Designed, native=_suspctl.RideController):
    """A clipped LQR designed for the road, made by ``suspctl.design_ride``.

    ``K`` acts on the ride state ``[x_s - x_w, v_s, x_w - r, v_w]``
    (``QuarterCar4Ride``); ``L`` is the road's Kalman observer; the table
    (``to_bytes``) reads only ``y`` and runs on ``QuarterCar4``.
    """

    __slots__ = ()

    def _summary(self) -> str:
        r = self.report
        return f"frequency_weighting={r.frequency_weighting}, road_holding={r.road_holding:g}, sensors={r.sensors}"

    K = forward(
        "K", "Gain row ``K`` (1 x n: 4, or 8 with the Wk filter), ``u = -K x`` in ride coordinates, N per state unit."
    )
    L = forward("L", "Observer gain ``L`` (n x p, a column per sensor), filter form.")
    model = forward("model", "The car (``QuarterCar4Ride``) it was designed on.")
    law = forward(
        "law",
        "The state-feedback law on the ride state (a ``ClippedLqr``, for ``simulate`` on\n"
        "``QuarterCar4Ride``); an error for a Wk-weighted design, which runs as its table.",
    )
    report = forward("report", "The design (``suspctl.RideReport``).")

    def evaluate(self, x: npt.ArrayLike) -> Tuple[float, int]:
        """The law at ride state ``x`` (unweighted designs).

        Parameters
        ----------
        x : (4,) array_like
            Ride state (m, m/s).

        Returns
        -------
        u : float
            ``-K x``, N (unsaturated).
        region : int
            Always 0: a clipped LQR has no regions.
        """
        return self._native.evaluate(x=x)
