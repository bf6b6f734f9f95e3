//! Geometry: H-polytopes with unit-norm rows (containment, redundancy
//! removal, Chebyshev balls, cuts, 2-D vertices) and the maximal output
//! admissible set of a linear loop. LPs go through [`crate::solver`].

mod moas;
mod polytope;

pub use moas::{max_output_admissible, MoasSettings};
pub use polytope::{Polytope, LP_TOL};
