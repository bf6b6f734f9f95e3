//! H-polytopes `{x : A x <= b}` and the LPs on them (Clarabel), and the
//! maximal output admissible set of Gilbert & Tan (1991).

use crate::{DesignError, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::{DMatrix, DVector};

/// Absolute slack, after row normalisation, below which an LP bound counts
/// as satisfied: a little above Clarabel's default feasibility tolerance (1e-8).
pub const LP_TOL: f64 = 1e-7;

/// A convex polytope (possibly unbounded polyhedron) `{x : A x <= b}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Polytope {
    /// Facet normals, one row per inequality.
    pub a: DMatrix<f64>,
    /// Facet offsets.
    pub b: DVector<f64>,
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

/// Maximises `c' x` subject to `A x <= b` with Clarabel.
pub fn lp_max(c: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>) -> Result<LpMax> {
    let n = c.len();
    let p = CscMatrix::<f64>::zeros((n, n));
    let q: Vec<f64> = c.iter().map(|v| -v).collect();
    let am = CscMatrix::from(a.row_iter().map(|r| r.iter().copied().collect::<Vec<_>>()).collect::<Vec<_>>().iter().map(|r| r.as_slice()));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
        .map_err(|e| DesignError::NoConvergence(format!("Clarabel settings: {e:?}")))?;
    let cones = [NonnegativeConeT(a.nrows())];
    let mut solver = DefaultSolver::new(&p, &q, &am, b.as_slice(), &cones, settings)
        .map_err(|e| DesignError::NoConvergence(format!("Clarabel setup: {e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(LpMax::Optimal(-sol.obj_val, DVector::from_column_slice(&sol.x))),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Ok(LpMax::Infeasible),
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Ok(LpMax::Unbounded),
        s => Err(DesignError::NoConvergence(format!("LP not solved: Clarabel status {s:?}"))),
    }
}

impl Polytope {
    /// `{x : A x <= b}`; rows are scaled to unit norm so that tolerances are
    /// distances. Errors on mismatched sizes, non-finite entries, zero rows.
    pub fn new(a: DMatrix<f64>, b: DVector<f64>) -> Result<Self> {
        if a.nrows() != b.len() || a.ncols() == 0 {
            return Err(DesignError::Shape { name: "A (polytope)", expected: format!("{}xn with n >= 1, rows like b", b.len()), found: a.shape() });
        }
        crate::check::finite("A (polytope)", &a)?;
        if b.iter().any(|v| !v.is_finite()) {
            return Err(DesignError::NonFinite { name: "b (polytope)" });
        }
        let mut a = a;
        let mut b = b;
        for i in 0..a.nrows() {
            let nrm = a.row(i).norm();
            if nrm == 0.0 {
                return Err(DesignError::Invalid { name: "A (polytope)", reason: format!("row {i} is zero") });
            }
            a.row_mut(i).unscale_mut(nrm);
            b[i] /= nrm;
        }
        Ok(Self { a, b })
    }

    /// The box `lo <= x <= hi`.
    pub fn from_box(lo: &[f64], hi: &[f64]) -> Result<Self> {
        let n = lo.len();
        if hi.len() != n || n == 0 {
            return Err(DesignError::Shape { name: "box bounds", expected: "lo and hi of equal non-zero length".into(), found: (lo.len(), hi.len()) });
        }
        let mut a = DMatrix::zeros(2 * n, n);
        let mut b = DVector::zeros(2 * n);
        for i in 0..n {
            a[(2 * i, i)] = 1.0;
            b[2 * i] = hi[i];
            a[(2 * i + 1, i)] = -1.0;
            b[2 * i + 1] = -lo[i];
        }
        Self::new(a, b)
    }

    /// Space dimension n.
    pub fn dim(&self) -> usize {
        self.a.ncols()
    }

    /// Number of inequalities.
    pub fn rows(&self) -> usize {
        self.a.nrows()
    }

    /// Whether `x` satisfies every inequality within `tol` (distance).
    pub fn contains_point(&self, x: &[f64], tol: f64) -> bool {
        let x = DVector::from_column_slice(x);
        (&self.a * x - &self.b).iter().all(|&s| s <= tol)
    }

    /// Maximum of `c' x` over the polytope.
    pub fn maximize(&self, c: &DVector<f64>) -> Result<LpMax> {
        lp_max(c, &self.a, &self.b)
    }

    /// Chebyshev ball `(centre, radius)`: the largest ball inside. `None` if
    /// the polytope is empty; radius capped at `cap` for unbounded sets.
    pub fn chebyshev(&self, cap: f64) -> Result<Option<(DVector<f64>, f64)>> {
        let n = self.dim();
        // Variables (x, r): a_i x + r ||a_i|| <= b_i (||a_i|| = 1), r <= cap.
        let mut a = DMatrix::zeros(self.rows() + 1, n + 1);
        a.view_mut((0, 0), (self.rows(), n)).copy_from(&self.a);
        a.view_mut((0, n), (self.rows(), 1)).fill(1.0);
        a[(self.rows(), n)] = 1.0;
        let b = DVector::from_iterator(self.rows() + 1, self.b.iter().copied().chain([cap]));
        let mut c = DVector::zeros(n + 1);
        c[n] = 1.0;
        match lp_max(&c, &a, &b)? {
            LpMax::Optimal(r, x) if r > 0.0 => Ok(Some((x.rows(0, n).into_owned(), r))),
            LpMax::Optimal(..) | LpMax::Infeasible => Ok(None),
            LpMax::Unbounded => Err(DesignError::NoConvergence("Chebyshev LP unbounded despite the radius cap".into())),
        }
    }

    /// Whether the polytope has no interior (empty or flat), to `LP_TOL`.
    pub fn is_empty(&self) -> Result<bool> {
        Ok(self.chebyshev(1.0)?.is_none_or(|(_, r)| r <= LP_TOL))
    }

    /// Whether `other` lies inside `self` (every facet of `self` bounds `other`).
    pub fn contains(&self, other: &Polytope) -> Result<bool> {
        for i in 0..self.rows() {
            match other.maximize(&self.a.row(i).transpose())? {
                LpMax::Optimal(v, _) if v <= self.b[i] + LP_TOL => {}
                LpMax::Infeasible => return Ok(true),
                _ => return Ok(false),
            }
        }
        Ok(true)
    }

    /// The intersection (rows stacked; call [`Polytope::minimal`] to prune).
    pub fn intersect(&self, other: &Polytope) -> Result<Polytope> {
        if other.dim() != self.dim() {
            return Err(DesignError::Shape { name: "other (polytope)", expected: format!("dimension {}", self.dim()), found: (other.rows(), other.dim()) });
        }
        let mut a = DMatrix::zeros(self.rows() + other.rows(), self.dim());
        a.view_mut((0, 0), (self.rows(), self.dim())).copy_from(&self.a);
        a.view_mut((self.rows(), 0), (other.rows(), self.dim())).copy_from(&other.a);
        let b = DVector::from_iterator(a.nrows(), self.b.iter().chain(other.b.iter()).copied());
        Ok(Polytope { a, b })
    }

    /// The same set without redundant inequalities: row `i` is dropped when
    /// maximising `a_i' x` over the kept rows (with row `i` relaxed by 1)
    /// stays within `LP_TOL` of `b_i`.
    pub fn minimal(&self) -> Result<Polytope> {
        let mut keep: Vec<usize> = (0..self.rows()).collect();
        let mut i = 0;
        while i < keep.len() {
            let row = keep[i];
            let others = keep.clone();
            let a = self.a.select_rows(&others);
            let mut b = DVector::from_iterator(others.len(), others.iter().map(|&j| self.b[j]));
            b[i] += 1.0;
            match lp_max(&self.a.row(row).transpose(), &a, &b)? {
                LpMax::Optimal(v, _) if v <= self.b[row] + LP_TOL => {
                    keep.remove(i);
                }
                LpMax::Infeasible => return Ok(Polytope { a: DMatrix::zeros(0, self.dim()), b: DVector::zeros(0) }),
                _ => i += 1,
            }
        }
        Ok(Polytope { a: self.a.select_rows(&keep), b: DVector::from_iterator(keep.len(), keep.iter().map(|&j| self.b[j])) })
    }

    /// The cut through the polytope with coordinates `fixed` (index, value)
    /// held, as a polytope in the remaining coordinates (in order).
    pub fn cut(&self, fixed: &[(usize, f64)]) -> Result<Polytope> {
        let n = self.dim();
        if fixed.iter().any(|&(i, v)| i >= n || !v.is_finite()) {
            return Err(DesignError::Invalid { name: "fixed", reason: format!("indices must be < {n} and values finite") });
        }
        let free: Vec<usize> = (0..n).filter(|i| !fixed.iter().any(|f| f.0 == *i)).collect();
        let a = self.a.select_columns(&free);
        let b = DVector::from_iterator(self.rows(), (0..self.rows()).map(|r| self.b[r] - fixed.iter().map(|&(i, v)| self.a[(r, i)] * v).sum::<f64>()));
        // Rows that vanish in the cut are either always true or make it empty.
        let live: Vec<usize> = (0..a.nrows()).filter(|&r| a.row(r).norm() > 1e-12).collect();
        if (0..a.nrows()).any(|r| !live.contains(&r) && b[r] < -LP_TOL) {
            return Ok(Polytope { a: DMatrix::zeros(0, free.len()), b: DVector::zeros(0) });
        }
        Polytope::new(a.select_rows(&live), DVector::from_iterator(live.len(), live.iter().map(|&r| b[r])))
    }

    /// Vertices of a bounded 2-D polytope in counter-clockwise order (for plots).
    pub fn vertices_2d(&self) -> Result<Vec<[f64; 2]>> {
        if self.dim() != 2 {
            return Err(DesignError::Invalid { name: "polytope", reason: format!("vertices_2d needs dimension 2, got {}", self.dim()) });
        }
        let p = self.minimal()?;
        let mut v: Vec<[f64; 2]> = Vec::new();
        for i in 0..p.rows() {
            for j in i + 1..p.rows() {
                let m = nalgebra::Matrix2::new(p.a[(i, 0)], p.a[(i, 1)], p.a[(j, 0)], p.a[(j, 1)]);
                if let Some(x) = m.try_inverse().map(|inv| inv * nalgebra::Vector2::new(p.b[i], p.b[j])) {
                    if p.contains_point(&[x[0], x[1]], 1e-9) && !v.iter().any(|w| (w[0] - x[0]).hypot(w[1] - x[1]) < 1e-12) {
                        v.push([x[0], x[1]]);
                    }
                }
            }
        }
        let cx = v.iter().map(|p| p[0]).sum::<f64>() / v.len().max(1) as f64;
        let cy = v.iter().map(|p| p[1]).sum::<f64>() / v.len().max(1) as f64;
        v.sort_by(|p, q| (p[1] - cy).atan2(p[0] - cx).total_cmp(&(q[1] - cy).atan2(q[0] - cx)));
        Ok(v)
    }
}

/// Settings of [`max_output_admissible`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoasSettings {
    /// Slack (after row normalisation) within which a new constraint counts
    /// as implied. Default [`LP_TOL`].
    pub tol: f64,
    /// Largest horizon `t` tried before giving up with an error. Default 2000.
    pub max_steps: usize,
}

impl Default for MoasSettings {
    fn default() -> Self {
        Self { tol: LP_TOL, max_steps: 2000 }
    }
}

/// The maximal output admissible set `O = {x : C A^t x <= d for all t >= 0}`
/// of `x+ = A x` (Gilbert & Tan 1991), irredundant, with the horizon `t*` at
/// which it was finitely determined: constraints up to `t*` are added until
/// every row of `C A^(t*+1)` is implied (one LP per row).
///
/// Needs `d > 0` (the origin strictly admissible) and a Schur-stable `A`
/// (both checked), which make the set finitely determined; if the horizon
/// still exceeds `max_steps` a `NoConvergence` error says so.
pub fn max_output_admissible(a: &DMatrix<f64>, c: &DMatrix<f64>, d: &DVector<f64>, settings: MoasSettings) -> Result<(Polytope, usize)> {
    let n = crate::check::square("A", a)?;
    if c.ncols() != n || c.nrows() != d.len() || c.nrows() == 0 {
        return Err(DesignError::Shape { name: "C", expected: format!("px{n} with p = len(d)"), found: c.shape() });
    }
    if d.iter().any(|&v| !(v > 0.0 && v.is_finite())) {
        return Err(DesignError::Invalid { name: "d", reason: "every bound must be finite and > 0 (origin strictly admissible)".into() });
    }
    let rho = crate::linalg::spectral_radius(a)?;
    if rho >= 1.0 {
        return Err(DesignError::Invalid { name: "A", reason: format!("must be Schur stable for a finitely determined set (spectral radius {rho:.6})") });
    }
    let mut set = Polytope::new(c.clone(), d.clone())?;
    let mut cat = c * a;
    for t in 1..=settings.max_steps {
        let next = Polytope::new(cat.clone(), d.clone())?;
        let mut implied = true;
        for i in 0..next.rows() {
            match set.maximize(&next.a.row(i).transpose())? {
                LpMax::Optimal(v, _) if v <= next.b[i] + settings.tol => {}
                LpMax::Infeasible => return Err(DesignError::Invalid { name: "d", reason: "the constraint set is empty".into() }),
                _ => {
                    implied = false;
                    break;
                }
            }
        }
        if implied {
            return Ok((set.minimal()?, t - 1));
        }
        set = set.intersect(&next)?;
        if t % 25 == 0 {
            set = set.minimal()?; // keep the LPs small on long horizons
        }
        cat = &cat * a;
    }
    Err(DesignError::NoConvergence(format!(
        "maximal output admissible set not finitely determined within {} steps (is the loop stable?)",
        settings.max_steps
    )))
}
