//! The crate's error type: small, `Copy`, and printable without allocation.

use core::fmt;

/// Which input of an on-line call was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// Target (active) force `u`, N.
    TargetForce,
    /// Suspension deflection, m.
    Deflection,
    /// Suspension deflection rate, m/s.
    DeflectionRate,
    /// Damping coefficient `f`, N s/m.
    Coefficient,
    /// Spring stiffness `lambda_s`, N/m.
    SpringStiffness,
    /// Lower damping bound `f_min`, N s/m.
    FMin,
    /// Upper damping bound `f_max`, N s/m.
    FMax,
    /// Zero-rate tolerance, m/s.
    RateTolerance,
    /// Force bound `u_max`, N.
    UMax,
    /// The state vector `x`.
    State,
    /// Region facet normals (rows of `H`).
    Facets,
    /// Region facet offsets (`h`).
    Offsets,
    /// Per-region start indices into the facets.
    RegionStarts,
    /// Per-region feedback gains `k`.
    Gains,
    /// Ellipsoid shape matrices `R_p`.
    Shapes,
    /// Ellipsoid levels `c_p`.
    Levels,
    /// Per-region force offsets `c_i` of a piecewise-affine law, N.
    AffineOffsets,
    /// The fallback law `(k_f, c_f)` of a piecewise-affine law.
    Fallback,
    /// The search tree of a piecewise-affine law (nodes, children, leaves).
    Tree,
    /// The hyperplane pool of a piecewise-affine law (normals and offsets).
    Hyperplanes,
    /// The row references of a piecewise-affine law's regions.
    Rows,
    /// The mirror axis of an odd piecewise-affine law.
    Mirror,
    /// The written-out rows of a piecewise-affine law's hot regions.
    HotRows,
    /// A valve map's rod velocities, m/s.
    ValveVelocities,
    /// A valve map's currents, A.
    ValveCurrents,
    /// A valve map's forces, N (row-major, a row per velocity).
    ValveForces,
    /// A valve damper's fail-safe current, A.
    FailSafeCurrent,
}

impl Input {
    /// The input's name as it appears in the API.
    pub const fn name(self) -> &'static str {
        match self {
            Input::TargetForce => "u (target force, N)",
            Input::Deflection => "deflection (m)",
            Input::DeflectionRate => "rate (deflection rate, m/s)",
            Input::Coefficient => "f (damping coefficient, N s/m)",
            Input::SpringStiffness => "spring_stiffness (N/m)",
            Input::FMin => "f_min (N s/m)",
            Input::FMax => "f_max (N s/m)",
            Input::RateTolerance => "rate_tolerance (m/s)",
            Input::UMax => "u_max (N)",
            Input::State => "x (state)",
            Input::Facets => "facets (H rows)",
            Input::Offsets => "offsets (h)",
            Input::RegionStarts => "region starts",
            Input::Gains => "gains (k, N per state unit)",
            Input::Shapes => "shapes (R_p)",
            Input::Levels => "levels (c_p)",
            Input::AffineOffsets => "affine offsets (c_i, N)",
            Input::Fallback => "fallback law (k_f, c_f)",
            Input::Tree => "search tree",
            Input::Hyperplanes => "hyperplanes (a, b)",
            Input::Rows => "region rows (hyperplane references)",
            Input::Mirror => "mirror axis",
            Input::HotRows => "hot-region rows (the pool's rows written out)",
            Input::ValveVelocities => "valve map velocities (m/s)",
            Input::ValveCurrents => "valve map currents (A)",
            Input::ValveForces => "valve map forces (N)",
            Input::FailSafeCurrent => "fail-safe current (A, within the map's currents)",
        }
    }
}

/// An on-line call was given input it cannot use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error {
    /// The input is NaN or infinite.
    NonFinite(Input),
    /// The input is negative where it must not be.
    Negative(Input),
    /// `f_min` exceeds `f_max`.
    BoundsReversed,
    /// The input has the wrong length for the law's dimensions.
    Length(Input),
    /// The input is structurally inconsistent (e.g. region starts not increasing).
    Inconsistent(Input),
    /// The law has no regions.
    NoRegions,
    /// Entry `k` (0-based, row-major for a grid) of the input is refused, and why.
    Entry(Input, usize, Fault),
}

/// Why an entry of a grid was refused ([`Error::Entry`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// NaN or infinite.
    NonFinite,
    /// Not above the entry before it on an axis that must increase.
    OutOfOrder,
    /// A damper force against the rod's motion (`F v < 0`).
    AgainstMotion,
    /// The force changes with the current the other way from the map's other entries.
    NotMonotone,
}

impl Fault {
    /// What the fault means, for messages.
    pub const fn reason(self) -> &'static str {
        match self {
            Fault::NonFinite => "is not finite",
            Fault::OutOfOrder => "is not above the entry before it (the axis must increase)",
            Fault::AgainstMotion => {
                "pushes with the motion (a damper's force has the sign of the velocity)"
            }
            Fault::NotMonotone => "changes with the current the other way from the rest of the map",
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonFinite(i) => write!(f, "{} is not finite", i.name()),
            Error::Negative(i) => write!(f, "{} must be >= 0", i.name()),
            Error::BoundsReversed => write!(f, "f_min must not exceed f_max"),
            Error::Length(i) => write!(f, "{} has the wrong length", i.name()),
            Error::Inconsistent(i) => write!(f, "{} is inconsistent", i.name()),
            Error::NoRegions => write!(f, "a switching law needs at least one region"),
            Error::Entry(i, k, why) => write!(f, "{} entry {k} {}", i.name(), why.reason()),
        }
    }
}

impl core::error::Error for Error {}
