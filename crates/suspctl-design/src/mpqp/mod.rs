//! Multi-parametric quadratic programming, to come: the exact explicit
//! solution of `min 1/2 z'Hz + (F th + f)'z s.t. A z <= b + B th` over a
//! polytope of parameters `th`, as critical regions with affine optimisers.
//!
//! This wing is free of suspension types (it depends only on
//! [`crate::geometry`] and [`crate::solver`]) so that it can become a crate
//! of its own; the MPC formulation that feeds it lives in
//! [`crate::laws::empc`].
