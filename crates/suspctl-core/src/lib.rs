//! On-line part of suspctl: everything a suspension ECU runs every sample.
//!
//! `#![no_std]`, no heap, no `unsafe`, generic over `f32` and `f64`.
//! The design side (`suspctl-design`) computes gains and regions offline;
//! this crate only evaluates them.
//!
//! Units are SI throughout: m, m/s, N, N s/m.
//!
//! Every item has one path: the root for the on-line API ([`Controller`],
//! [`Damper`], the laws, [`Mode`]), [`table`] for the byte format.
//!
//! Regions are numbered from 1; [`OUTSIDE`] (0) means no region chose the
//! force (outside every region, a fail-safe, or a law without regions).
#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std as _;

mod controller;
mod damper;
mod error;
mod law;
mod mode;
mod pwa;
mod real;
pub mod table;
mod valve;

pub use controller::{Command, Controller, Law, State, StepStatus};
pub use damper::{spring_damper_force, Damper};
pub use error::{Error, Fault, Input};
pub use law::{EllipsoidLaw, Evaluation, PolytopeLaw, Status, OUTSIDE};
pub use mode::Mode;
pub use pwa::{Indices, PwaLaw, Regions, Tree};
pub use real::Real;
pub use valve::ValveMap;
