//! Offline design side of suspctl (std, `f64`): the paper's quarter-car
//! models, exact discretisation, LQR, Lyapunov equations, pole placement,
//! controllability checks, and a closed-loop simulator for any control law.
//!
//! Units are SI throughout: m, m/s, N, N/m, N s/m, s.

mod check;
mod error;
pub mod export;
pub mod linalg;
pub mod model;
pub mod dvsc;
pub mod ogs;
pub mod polytope;
#[cfg(feature = "sdp")]
pub mod r1_search;
pub mod sim;

pub use error::{DesignError, Result};
pub use linalg::{c2d, ctrb, dare, dlqr, dlyap, eigenvalues, is_controllable, is_observable, is_stabilisable, lyap, obsv, place, Domain, Lqr, C64};
pub use export::{kalman_gain, rust_source, write_table, Float, LawTables};
pub use model::{Params, QuarterCar, QuarterCar2, QuarterCar4};
pub use dvsc::{design_dvsc, Dvsc, DvscSettings, DvscTime, SampledCheck};
pub use ogs::{box_vertices, design_ogs, Ogs, OgsSettings, RhoSpec};
#[cfg(feature = "sdp")]
pub use r1_search::{search_r1, R1Outcome, R1Search};
pub use polytope::{max_output_admissible, LpMax, MoasSettings, Polytope};
pub use sim::{simulate, simulate_table, Action, ClippedLqr, ControlLaw, Demand, Mode, Passive, Trajectory};
