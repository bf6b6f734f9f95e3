//! On-line part of suspctl: everything a suspension ECU runs every sample.
//!
//! `#![no_std]`, no heap, no `unsafe`, generic over `f32` and `f64`.
//! The design side (`suspctl-design`) computes gains and regions offline;
//! this crate only evaluates them.
//!
//! Units are SI throughout: m, m/s, N, N s/m.
#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std as _;

pub mod controller;
pub mod damper;
mod error;
pub mod law;
mod real;
pub mod table;

pub use damper::{Damper, Suspension};
pub use error::{Error, Input};
pub use controller::{Command, Controller, Law, State, StepStatus};
pub use law::{EllipsoidLaw, Evaluation, PolytopeLaw, Status};
pub use table::{DamperMode, LawKind, TableError};
pub use real::Real;
