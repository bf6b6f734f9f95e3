"""Results that are records: typed, read-only, and still read like the dicts they were.

Each is a frozen dataclass whose fields are the result's names; it is also a
read-only ``Mapping``, so ``r.regions``, ``r["regions"]``, ``dict(r)`` and
``{**r}`` all work, and it prints with its class and fields. The native
module builds them by name (``crates/suspctl-py/src/records.rs``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Iterator, List, Optional, Tuple

import numpy as np


class Record(Mapping):
    """Base of the result records: a dataclass read as a read-only mapping of its fields."""

    def __getitem__(self, key: str) -> Any:
        if key not in self._names():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __len__(self) -> int:
        return len(self._names())

    @classmethod
    def _names(cls) -> Tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))  # type: ignore[arg-type]


def record(cls: type) -> type:
    """A frozen dataclass compared as a mapping (``==`` against a dict works as before)."""
    return dataclass(frozen=True, eq=False)(cls)


@record
class OgsReport(Record):
    """The design report of an OGS controller.

    Attributes
    ----------
    regions : int
        Regions (subcontrollers).
    rows : list of int
        Facet rows of each region.
    horizons : list of int
        The maximal admissible set's horizon of each region, samples.
    nested : list of bool
        Whether each region lies in the next.
    u_max : float
        Force bound, N.
    """

    regions: int
    rows: List[int]
    horizons: List[int]
    nested: List[bool]
    u_max: float


@record
class DvscReport(Record):
    """The design report of a dVSC controller.

    Attributes
    ----------
    time : str
        ``"continuous"`` or ``"discrete"``: the time of the design's Lyapunov conditions.
    nesting_min_eig : list of float
        Smallest eigenvalue of each consecutive nesting condition (> 0: nested).
    nested : bool
        Every ellipsoid lies in the next.
    sampled_spectral_radius : list of float
        Spectral radius of each subcontroller's sampled closed loop.
    sampled_lyapunov_increase : list of float
        Largest increase of each subcontroller's Lyapunov function over a sample.
    sampled_ok : list of bool
        Whether each subcontroller's Lyapunov function decreases at the sample period.
    u_max : float
        Force bound, N.
    """

    time: str
    nesting_min_eig: List[float]
    nested: bool
    sampled_spectral_radius: List[float]
    sampled_lyapunov_increase: List[float]
    sampled_ok: List[bool]
    u_max: float


@record
class MpqpReport(Record):
    """The report of an mpQP solution (``solve_mpqp``).

    Attributes
    ----------
    regions : int
        Critical regions found.
    candidates : int
        Active sets examined.
    licq_failures : int
        Candidates whose active rows were linearly dependent.
    lower_dimensional : int
        Candidates whose region has no interior.
    empty : int
        Candidates whose region is empty.
    lps : int
        Linear programs solved.
    repairs : int
        Holes found by sampling and seeded again.
    redundant_constraints : int
        Constraints dropped before the search.
    neighbour_pairs : int
        Neighbouring region pairs checked for overlap.
    overlaps : int
        Pairs sharing a full-dimensional piece.
    overlap_conflicts : int
        Of those, pairs whose optimisers differ there.
    seconds : float
        Search time, s.
    partial : str or None
        None, or why the search stopped early (a bound).
    """

    regions: int
    candidates: int
    licq_failures: int
    lower_dimensional: int
    empty: int
    lps: int
    repairs: int
    redundant_constraints: int
    neighbour_pairs: int
    overlaps: int
    overlap_conflicts: int
    seconds: float
    partial: Optional[str]


@record
class EmpcReport(MpqpReport):
    """The design report of an explicit MPC controller: its mpQP's, then the problem's.

    Attributes
    ----------
    regions, candidates, licq_failures, lower_dimensional, empty, lps, repairs : int
        As in :class:`MpqpReport`.
    redundant_constraints, neighbour_pairs, overlaps, overlap_conflicts : int
        As in :class:`MpqpReport`.
    seconds : float
        Search time, s.
    partial : str or None
        None, or why the search stopped early.
    offline_seconds : float
        The whole design's time (condensing, search), s.
    horizon : int
        Horizon N, samples.
    terminal : str
        ``"none"`` or ``"lqr_invariant"``.
    terminal_rows : int
        Rows of the terminal set.
    constraints : int
        Constraints of the condensed mpQP.
    u_max : float
        Force bound, N.
    """

    offline_seconds: float
    horizon: int
    terminal: str
    terminal_rows: int
    constraints: int
    u_max: float


@record
class ItocReport(EmpcReport):
    """The design report of an ITOC controller: an :class:`EmpcReport` and the horizons tried.

    Attributes
    ----------
    regions, candidates, licq_failures, lower_dimensional, empty, lps, repairs : int
        As in :class:`MpqpReport`.
    redundant_constraints, neighbour_pairs, overlaps, overlap_conflicts : int
        As in :class:`MpqpReport`.
    seconds : float
        Search time, s.
    partial : str or None
        None, or why the search stopped early.
    offline_seconds : float
        The whole design's time, every horizon tried, s.
    horizon : int
        The horizon that held, samples.
    terminal : str
        ``"none"``.
    terminal_rows, constraints : int
        As in :class:`EmpcReport`.
    u_max : float
        Force bound, N.
    itoc_tried : list of tuple
        ``(N, regions, regions escaping X0)`` of each horizon tried.
    """

    itoc_tried: List[Tuple[int, int, int]]


@record
class Verification(Record):
    """An explicit MPC partition checked against direct QP solutions (``EmpcController.verify``).

    Attributes
    ----------
    samples : int
        Seeded feasible states checked.
    max_error : float
        Largest first-move difference from the direct QP, N.
    uncovered : int
        States in no region.
    conflicts : int
        States claimed by two regions with different laws.
    """

    samples: int
    max_error: float
    uncovered: int
    conflicts: int


@record
class MergeReport(Record):
    """The first-move law's merging (``EmpcController.merge``).

    Attributes
    ----------
    regions_before, regions_after : int
        Regions before and after merging equal laws.
    seconds : float
        Merging time, s.
    """

    regions_before: int
    regions_after: int
    seconds: float


@record
class OnlineReport(Record):
    """The on-line form of an explicit MPC controller (``EmpcController.online``).

    Attributes
    ----------
    regions_before, regions_after : int
        Regions before and after merging.
    table_regions : int
        Regions the table stores (one half of an odd law).
    mirror_axis : int or None
        The axis ``j`` of the stored half ``x[j] >= 0``, or None.
    hyperplanes : int
        Hyperplanes in the shared pool.
    tree_nodes, tree_leaves, tree_depth : int
        The search tree's size and depth.
    max_leaf, leaf_entries : int
        Most entries of a leaf, and entries in all.
    tree_copies : int
        Leaf entries allowed per region.
    leaves : str
        ``"candidates"`` or ``"law"``.
    hot_regions : int
        Regions tried before the walk.
    worst_rows : int
        Most rows a lookup checks.
    merge_seconds, tree_seconds : float
        Merging and tree-building time, s.
    """

    regions_before: int
    regions_after: int
    table_regions: int
    mirror_axis: Optional[int]
    hyperplanes: int
    tree_nodes: int
    tree_leaves: int
    tree_depth: int
    max_leaf: int
    leaf_entries: int
    tree_copies: int
    leaves: str
    hot_regions: int
    worst_rows: int
    merge_seconds: float
    tree_seconds: float


@record
class TableHeader(Record):
    """A table's header (``TableController.header``).

    Attributes
    ----------
    dtype : str
        ``"f32"`` or ``"f64"``.
    law : str
        ``"polytopes"``, ``"ellipsoids"`` or ``"piecewise_affine"``.
    order : int
        States n.
    mode : str
        How the target force is realised.
    sensors : list of str
        What each entry of ``y`` is.
    regions, rows : int
        Regions, and facet rows (row references in a piecewise-affine table).
    nested : bool
        Regions verified nested at design time.
    tree_nodes, tree_leaves : int
        The search tree's size (piecewise affine; else 0).
    hot_regions, hot_rows : int
        Regions tried before the walk, and their rows.
    hyperplanes : int
        Hyperplanes in the pool.
    index_bytes : int
        2 or 4.
    mirror_axis : int or None
        The odd law's stored half is ``x[j] >= 0``; None if every region is stored.
    law_leaves : bool
        Each leaf holds one law and checks only feasible-set facets.
    bytes : int
        The table's size, bytes.
    """

    dtype: str
    law: str
    order: int
    mode: str
    sensors: List[str]
    regions: int
    rows: int
    nested: bool
    tree_nodes: int
    tree_leaves: int
    hot_regions: int
    hot_rows: int
    hyperplanes: int
    index_bytes: int
    mirror_axis: Optional[int]
    law_leaves: bool
    bytes: int


@record
class RideReport(Record):
    """The design report of a ride design (``design_ride``): its weights, model and observer.

    Attributes
    ----------
    method : str
        The design method.
    road_holding, travel, force : float
        Weights of the tyre load (per N^2), the travel (per m^2) and the force (per N^2) against comfort.
    road_class : str
        ISO 8608 class of the design road.
    speed : float
        Design speed, m/s.
    road_velocity_intensity : float
        Two-sided PSD of the road's vertical velocity (white at the design speed), m^2/s.
    sensors : list of str
        The measurements the observer reads.
    frequency_weighting : bool
        Whether comfort is Wk-weighted.
    order : int
        States of the design model.
    G, H, C : ndarray
        The design model's discretisation and measurement rows.
    D : list of float
        Each measurement's force feedthrough, per N.
    Q, N : ndarray
        Sampled state and cross weights.
    R : float
        Sampled force weight, per N^2.
    W, V : ndarray
        Process and measurement noise covariances of the observer.
    closed_loop_moduli : list of float
        Moduli of the closed loop's eigenvalues.
    """

    method: str
    road_holding: float
    travel: float
    force: float
    road_class: str
    speed: float
    road_velocity_intensity: float
    sensors: List[str]
    frequency_weighting: bool
    order: int
    G: np.ndarray
    H: np.ndarray
    C: np.ndarray
    D: List[float]
    Q: np.ndarray
    N: np.ndarray
    R: float
    W: np.ndarray
    V: np.ndarray
    closed_loop_moduli: List[float]


@record
class RideMetrics(Record):
    """Comfort and road-holding metrics of a run (``ride_metrics``).

    Attributes
    ----------
    weighted_rms_acceleration : float
        ISO 2631-1 Wk-weighted RMS body acceleration, m/s^2.
    rms_acceleration : float
        Unweighted RMS body acceleration, m/s^2.
    rms_travel, peak_travel : float
        Suspension deflection, m.
    mean_damper_power : float
        Power the damper absorbs, ``f v^2``, W (in active mode the actuator's, negative when it feeds energy in).
    samples : int
        Road samples read.
    end_stop_hits : int
        Samples of the whole run at which an end stop acted.
    peak_end_stop_force : float
        Largest end-stop force of the whole run, N.
    rms_tyre_load, peak_tyre_load : float or None
        Dynamic tyre force, N (None for the 2nd-order model: no tyre).
    tyre_load_ratio : float or None
        RMS dynamic over static tyre load.
    lift_off : bool or None
        The tyre force would be tensile at some sample.
    fraction_f_min, fraction_f_max : float or None
        Share of controller samples at the damper's bounds (None in active mode).
    """

    weighted_rms_acceleration: float
    rms_acceleration: float
    rms_travel: float
    peak_travel: float
    mean_damper_power: float
    samples: int
    end_stop_hits: int
    peak_end_stop_force: float
    rms_tyre_load: Optional[float]
    peak_tyre_load: Optional[float]
    tyre_load_ratio: Optional[float]
    lift_off: Optional[bool]
    fraction_f_min: Optional[float]
    fraction_f_max: Optional[float]


@record
class TableRun(Record):
    """A table stepped through measurements (``TableController.run``).

    Attributes
    ----------
    f : (N,) ndarray
        Damping coefficient commanded per sample, N s/m.
    u_target : (N,) ndarray
        The law's force before the damper rule, N.
    region : (N,) int ndarray
        Region per sample, 1-based; 0 outside every region.
    status : (N,) int ndarray
        0 ok, 1 outside every region, 2 measurement fault, 3 estimator reset.
    current : (N,) ndarray
        Valve current commanded per sample, A (a table holding its damper's
        valve map; 0.0 without one).
    """

    f: np.ndarray
    u_target: np.ndarray
    region: np.ndarray
    status: np.ndarray
    current: np.ndarray


@record
class R1Search(Record):
    """The outcome of ``search_r1``.

    Attributes
    ----------
    R1 : (n, n) ndarray or None
        The shape of ``G_1`` found (pass it to ``design_dvsc``), or None.
    rounds : int
        SDP rounds taken.
    reason : str or None
        None when found, else why not.
    """

    R1: Optional[np.ndarray]
    rounds: int
    reason: Optional[str]


@record
class MpqpProblem(Record):
    """An explicit MPC's condensed mpQP, to hand the same problem to another solver.

    ``min 1/2 z'Hz + (F x + f)'z s.t. A z <= b + B x`` (z the inputs, N),
    over the state box ``theta_A x <= theta_b``.

    Attributes
    ----------
    H : (nz, nz) ndarray
    f : list of float
    F : (nz, n) ndarray
    A : (m, nz) ndarray
    b : list of float
    B : (m, n) ndarray
    theta_A : (2n, n) ndarray
        The state box's rows (unit norm).
    theta_b : list of float
        Its offsets (m, m/s).
    """

    H: np.ndarray
    f: List[float]
    F: np.ndarray
    A: np.ndarray
    b: List[float]
    B: np.ndarray
    theta_A: np.ndarray
    theta_b: List[float]


@record
class CriticalRegion(Record):
    """A critical region of an mpQP (``EmpcController.regions``, ``MpqpSolution.regions``).

    Attributes
    ----------
    active : list of int
        The active constraints (0-based rows of ``A z <= b + B th``).
    A : (k, n) ndarray
        Facet rows of the region ``A th <= b`` (unit norm).
    b : list of float
        Facet offsets.
    K : (nz, n) ndarray
        Optimiser gain: ``z = K th + k`` (for explicit MPC the whole input sequence, N).
    k : list of float
        Optimiser offset.
    centre : list of float
        Centre of the largest ball inside the region.
    radius : float
        That ball's radius (units of ``th``).
    """

    active: List[int]
    A: np.ndarray
    b: List[float]
    K: np.ndarray
    k: List[float]
    centre: List[float]
    radius: float
