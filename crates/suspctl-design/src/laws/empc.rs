//! Explicit MPC (paper §4), to come: the finite-horizon constrained LQ
//! problem of a model condensed into a multi-parametric QP in the state,
//! solved by [`crate::mpqp`], and the resulting piecewise-affine law with a
//! point-location tree (table kind 3 in `suspctl_core::table`). This module
//! is the place for the suspension-specific half: horizon, weights, input
//! bound, state box, terminal set and the condensing.
