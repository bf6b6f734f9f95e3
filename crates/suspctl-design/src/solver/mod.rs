//! The one door to Clarabel: every LP, QP and SDP of the design crate goes
//! through one function (`solve`), with one settings builder and one status map that
//! tells bad problem data (a bug here: [`DesignError::SolverSetup`]) from
//! non-convergence ([`DesignError::NoConvergence`]) from an infeasible or
//! unbounded problem (an [`Outcome`] the caller decides on).

use crate::{DesignError, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

/// Cone constraints `b - A x` in the given cones (Clarabel's form).
pub(crate) type Cone = SupportedConeT<f64>;

/// What a conic solve ended in.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Solved (Clarabel's `Solved` or `AlmostSolved`): primal `x`, duals `z`
    /// of the cone rows, objective value.
    Solved {
        /// Primal solution.
        x: Vec<f64>,
        /// Dual solution, one per cone row.
        z: Vec<f64>,
        /// Objective `1/2 x' P x + q' x`.
        objective: f64,
    },
    /// The constraints admit no point.
    Infeasible,
    /// The objective is unbounded below.
    Unbounded,
}

/// Settings shared by every solve: Clarabel's defaults (feasibility and gap
/// tolerances 1e-8) with no printing and an iteration cap.
fn settings(max_iter: u32) -> Result<DefaultSettings<f64>> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(max_iter)
        .build()
        .map_err(|e| DesignError::SolverSetup(format!("Clarabel settings: {e:?}")))
}

/// A dense matrix in Clarabel's compressed-column form.
pub(crate) fn csc(m: &DMatrix<f64>) -> CscMatrix<f64> {
    let rows: Vec<Vec<f64>> = m.row_iter().map(|r| r.iter().copied().collect()).collect();
    if rows.is_empty() {
        return CscMatrix::zeros((0, m.ncols()));
    }
    CscMatrix::from(rows.iter().map(Vec::as_slice))
}

/// Minimises `1/2 x' P x + q' x` subject to `b - A x` in `cones`
/// (`P` upper triangular or full symmetric), at most `max_iter` iterations.
/// `what` names the problem in errors.
pub(crate) fn solve(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[Cone],
    max_iter: u32,
    what: &str,
) -> Result<Outcome> {
    let mut solver = DefaultSolver::new(p, q, a, b, cones, settings(max_iter)?).map_err(|e| {
        DesignError::SolverSetup(format!("{what}: Clarabel rejected the problem data: {e:?}"))
    })?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Outcome::Solved {
            x: sol.x.clone(),
            z: sol.z.clone(),
            objective: sol.obj_val,
        }),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Ok(Outcome::Infeasible)
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Ok(Outcome::Unbounded),
        s => Err(DesignError::NoConvergence(format!(
            "{what} not solved: Clarabel status {s:?} after {} iterations",
            sol.iterations
        ))),
    }
}

/// The outcome of maximising `c' x` over a polyhedron.
#[derive(Debug, Clone, PartialEq)]
pub enum LpMax {
    /// Attained at `x` with value `c' x`.
    Optimal(f64, DVector<f64>),
    /// The polyhedron is empty.
    Infeasible,
    /// `c' x` is unbounded above.
    Unbounded,
}

/// Maximises `c' x` subject to `A x <= b`.
pub fn lp_max(c: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>) -> Result<LpMax> {
    let n = c.len();
    let q: Vec<f64> = c.iter().map(|v| -v).collect();
    let out = solve(
        &CscMatrix::zeros((n, n)),
        &q,
        &csc(a),
        b.as_slice(),
        &[NonnegativeConeT(a.nrows())],
        200,
        "LP",
    )?;
    Ok(match out {
        Outcome::Solved { x, objective, .. } => LpMax::Optimal(-objective, DVector::from_vec(x)),
        Outcome::Infeasible => LpMax::Infeasible,
        Outcome::Unbounded => LpMax::Unbounded,
    })
}

/// Minimises `1/2 z' H z + f' z` subject to `A z <= b` (`H` symmetric
/// positive semidefinite): a direct QP, e.g. to check an explicit law.
/// Returns the [`Outcome`] with `z` the constraint multipliers.
pub fn qp(
    h: &DMatrix<f64>,
    f: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
) -> Result<Outcome> {
    let n = crate::check::square("H", h)?;
    crate::check::shape(
        "f",
        &DMatrix::from_column_slice(f.len(), 1, f.as_slice()),
        n,
        1,
        "one entry per variable",
    )?;
    crate::check::shape("A", a, a.nrows(), n, "one column per variable")?;
    crate::check::shape(
        "b",
        &DMatrix::from_column_slice(b.len(), 1, b.as_slice()),
        a.nrows(),
        1,
        "one entry per row of A",
    )?;
    let upper = DMatrix::from_fn(n, n, |i, j| {
        if i <= j {
            0.5 * (h[(i, j)] + h[(j, i)])
        } else {
            0.0
        }
    });
    solve(
        &csc(&upper),
        f.as_slice(),
        &csc(a),
        b.as_slice(),
        &[NonnegativeConeT(a.nrows())],
        200,
        "QP",
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{dmatrix, dvector};

    #[test]
    fn qp_matches_the_closed_form_of_a_clipped_quadratic() {
        // min 1/2 (z - 3)^2 s.t. z <= 1: z = 1, multiplier 2.
        let out = qp(
            &dmatrix![1.0],
            &dvector![-3.0],
            &dmatrix![1.0],
            &dvector![1.0],
        )
        .unwrap();
        let Outcome::Solved { x, z, .. } = out else {
            panic!("{out:?}")
        };
        assert!(
            (x[0] - 1.0).abs() < 1e-7 && (z[0] - 2.0).abs() < 1e-6,
            "{x:?} {z:?}"
        );
    }

    #[test]
    fn statuses_are_told_apart() {
        let a = dmatrix![1.0; -1.0];
        assert_eq!(
            lp_max(&dvector![1.0], &a, &dvector![-1.0, -1.0]).unwrap(),
            LpMax::Infeasible
        );
        assert_eq!(
            lp_max(&dvector![1.0], &dmatrix![-1.0], &dvector![0.0]).unwrap(),
            LpMax::Unbounded
        );
        let e = qp(&dmatrix![1.0], &dvector![0.0, 1.0], &a, &dvector![1.0, 1.0]).unwrap_err();
        assert!(matches!(e, DesignError::Shape { name: "f", .. }), "{e}");
    }
}
