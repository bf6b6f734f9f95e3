"""suspctl: constrained optimal control of semiactive vehicle suspensions.

Design the paper's switching controllers offline (OGS, dVSC and explicit
MPC by an exact mpQP solver), study them in closed loop, and export OGS and
dVSC to a no_std Rust core that runs in an ECU (eMPC tables are to come). Units are SI throughout: m, m/s, N, N/m,
N s/m, s. Regions are numbered from 1; region 0 means no region chose the
force. Every ``mode=`` defaults to ``"semiactive"``.
"""

from ._suspctl import (
    ClippedLqr,
    DvscController,
    EmpcController,
    MpqpSolution,
    OgsController,
    DimensionError,
    InvalidInputError,
    NonFiniteError,
    NotStabilisableError,
    NumericalError,
    Passive,
    PoleRequestError,
    QuarterCar2,
    QuarterCar4,
    TableController,
    c2d,
    ctrb,
    damper_coefficient,
    damper_force,
    dlqr,
    dlyap,
    is_controllable,
    is_observable,
    is_stabilisable,
    lyap,
    obsv,
    place,
)
from ._design import design_dvsc, design_ogs, search_r1
from ._empc import design_empc, design_itoc, progress_bar, solve_mpqp
from ._sim import MODES, Simulation, simulate
from ._tables import load_table, simulate_table

__all__ = [
    "MODES",
    "ClippedLqr",
    "DvscController",
    "EmpcController",
    "MpqpSolution",
    "OgsController",
    "DimensionError",
    "InvalidInputError",
    "NonFiniteError",
    "NotStabilisableError",
    "NumericalError",
    "Passive",
    "PoleRequestError",
    "QuarterCar2",
    "QuarterCar4",
    "Simulation",
    "TableController",
    "c2d",
    "ctrb",
    "damper_coefficient",
    "damper_force",
    "design_dvsc",
    "design_empc",
    "design_itoc",
    "design_ogs",
    "dlqr",
    "dlyap",
    "is_controllable",
    "is_observable",
    "is_stabilisable",
    "load_table",
    "lyap",
    "obsv",
    "place",
    "progress_bar",
    "search_r1",
    "simulate",
    "simulate_table",
    "solve_mpqp",
]
__version__ = "0.1.0"
