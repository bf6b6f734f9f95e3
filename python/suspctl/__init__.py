"""suspctl: constrained optimal control of semiactive vehicle suspensions.

Design the paper's switching controllers offline (OGS, dVSC and explicit
MPC by an exact mpQP solver), study them in closed loop and on roads beside
the semiactive laws in cars today (``suspctl.ride``), and export all three
to a no_std Rust core that runs in an ECU. Units are SI throughout: m, m/s, N, N/m,
N s/m, s. Regions are numbered from 1; region 0 means no region chose the
force. Every ``mode=`` defaults to ``"semiactive"``.
"""

from ._control import (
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
    zoh,
)
from ._controllers import (
    DvscController,
    EmpcController,
    MpqpSolution,
    OgsController,
    RideController,
    TableController,
)
from ._design import design_dvsc, design_ogs, design_ride, search_r1
from ._empc import design_empc, design_itoc, progress_bar, solve_mpqp
from ._models import ClippedLqr, Passive, QuarterCar2, QuarterCar4, QuarterCar4Ride, SemiactiveLaw
from ._records import (
    DvscReport,
    EmpcReport,
    ItocReport,
    MergeReport,
    MpqpReport,
    OgsReport,
    OnlineReport,
    Record,
    RideMetrics,
    RideReport,
    TableHeader,
    Verification,
)
from ._sim import MODES, Road, Simulation, simulate
from ._suspctl import (
    DimensionError,
    InvalidInputError,
    NonFiniteError,
    NotStabilisableError,
    NumericalError,
    PoleRequestError,
)
from ._tables import load_table, simulate_table
from .ride import (
    bump,
    compare,
    frequency_response,
    iso8608_road,
    pothole,
    ride_metrics,
    state_space,
    step_road,
    sweep,
    wk_weighting,
)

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
    "QuarterCar4Ride",
    "SemiactiveLaw",
    "Simulation",
    "Road",
    "Record",
    "OgsReport",
    "DvscReport",
    "MpqpReport",
    "EmpcReport",
    "ItocReport",
    "Verification",
    "MergeReport",
    "OnlineReport",
    "TableHeader",
    "RideReport",
    "RideMetrics",
    "RideController",
    "TableController",
    "bump",
    "zoh",
    "compare",
    "ctrb",
    "damper_coefficient",
    "damper_force",
    "design_dvsc",
    "design_empc",
    "design_itoc",
    "design_ogs",
    "design_ride",
    "dlqr",
    "dlyap",
    "frequency_response",
    "is_controllable",
    "is_observable",
    "is_stabilisable",
    "iso8608_road",
    "load_table",
    "lyap",
    "obsv",
    "place",
    "pothole",
    "progress_bar",
    "ride_metrics",
    "search_r1",
    "simulate",
    "simulate_table",
    "solve_mpqp",
    "state_space",
    "step_road",
    "sweep",
    "wk_weighting",
]
__version__ = "0.1.0"
