//! H-polytopes `{x : A x <= b}` with unit-norm rows, and the LPs on them.

use crate::solver::{lp_max, LpMax};
use crate::{DesignError, Result};
use nalgebra::{DMatrix, DVector};

/// Absolute slack, after row normalisation, below which an LP bound counts
/// as satisfied: a little above Clarabel's default feasibility tolerance (1e-8).
pub const LP_TOL: f64 = 1e-7;

/// A convex polytope (possibly unbounded polyhedron) `{x : A x <= b}`.
///
/// Invariant: every row of `A` has unit Euclidean norm, so slacks and
/// tolerances are distances. The fields are private to keep it.
#[derive(Debug, Clone, PartialEq)]
pub struct Polytope {
    a: DMatrix<f64>,
    b: DVector<f64>,
}

impl Polytope {
    /// `{x : A x <= b}`; rows are scaled to unit norm so that tolerances are
    /// distances. Errors on mismatched sizes, non-finite entries, zero rows.
    pub fn new(a: DMatrix<f64>, b: DVector<f64>) -> Result<Self> {
        if a.nrows() != b.len() || a.ncols() == 0 {
            return Err(DesignError::Shape {
                name: "A (polytope)",
                expected: format!("{}xn with n >= 1, rows like b", b.len()),
                found: a.shape(),
            });
        }
        crate::check::finite("A (polytope)", &a)?;
        if b.iter().any(|v| !v.is_finite()) {
            return Err(DesignError::NonFinite {
                name: "b (polytope)",
            });
        }
        let mut a = a;
        let mut b = b;
        for i in 0..a.nrows() {
            let nrm = a.row(i).norm();
            if nrm == 0.0 {
                return Err(DesignError::Invalid {
                    name: "A (polytope)",
                    reason: format!("row {i} is zero"),
                });
            }
            a.row_mut(i).unscale_mut(nrm);
            b[i] /= nrm;
        }
        Ok(Self { a, b })
    }

    /// The empty set in n dimensions, as the two rows `x_1 <= -1`, `-x_1 <= -1`
    /// (no rows at all would be the whole space).
    fn empty_set(n: usize) -> Self {
        let mut a = DMatrix::zeros(2, n);
        a[(0, 0)] = 1.0;
        a[(1, 0)] = -1.0;
        Polytope {
            a,
            b: DVector::from_element(2, -1.0),
        }
    }

    /// `{x : A x <= b}` from rows already of unit norm (not checked again).
    pub(crate) fn from_unit_rows(a: DMatrix<f64>, b: DVector<f64>) -> Self {
        debug_assert!((0..a.nrows()).all(|i| (a.row(i).norm() - 1.0).abs() < 1e-9));
        Polytope { a, b }
    }

    /// The box `lo <= x <= hi`.
    pub fn from_box(lo: &[f64], hi: &[f64]) -> Result<Self> {
        let n = lo.len();
        if hi.len() != n || n == 0 {
            return Err(DesignError::Shape {
                name: "box bounds",
                expected: "lo and hi of equal non-zero length".into(),
                found: (lo.len(), hi.len()),
            });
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

    /// Facet normals, one unit-norm row per inequality.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// Facet offsets (distances from the origin along the normals).
    pub fn b(&self) -> &DVector<f64> {
        &self.b
    }

    /// Space dimension n.
    pub fn dim(&self) -> usize {
        self.a.ncols()
    }

    /// Number of inequalities.
    pub fn rows(&self) -> usize {
        self.a.nrows()
    }

    /// The rows `x` fails, lazily: `a' x <= b` does not hold, no tolerance
    /// (a NaN fails), as the on-line core tests them.
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // negated so that a NaN fails
    pub fn violated<'a>(&'a self, x: &'a [f64]) -> impl Iterator<Item = usize> + 'a {
        (0..self.rows()).filter(move |&r| {
            !(self.a.row(r).iter().zip(x).map(|(a, v)| a * v).sum::<f64>() <= self.b[r])
        })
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

    /// The bounding box `(lo, hi)` by 2n LPs; `None` if it is unbounded or
    /// the polytope empty.
    pub fn bounding_box(&self) -> Result<Option<(Vec<f64>, Vec<f64>)>> {
        let n = self.dim();
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            for (sign, out) in [(1.0, &mut hi), (-1.0, &mut lo)] {
                let mut e = DVector::zeros(n);
                e[i] = sign;
                match self.maximize(&e)? {
                    LpMax::Optimal(v, _) => out[i] = sign * v,
                    LpMax::Infeasible | LpMax::Unbounded => return Ok(None),
                }
            }
        }
        Ok(Some((lo, hi)))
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
            LpMax::Unbounded => Err(DesignError::NoConvergence(
                "Chebyshev LP unbounded despite the radius cap".into(),
            )),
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
            return Err(DesignError::Shape {
                name: "other (polytope)",
                expected: format!("dimension {}", self.dim()),
                found: (other.rows(), other.dim()),
            });
        }
        let mut a = DMatrix::zeros(self.rows() + other.rows(), self.dim());
        a.view_mut((0, 0), (self.rows(), self.dim()))
            .copy_from(&self.a);
        a.view_mut((self.rows(), 0), (other.rows(), self.dim()))
            .copy_from(&other.a);
        let b = DVector::from_iterator(a.nrows(), self.b.iter().chain(other.b.iter()).copied());
        Ok(Polytope { a, b })
    }

    /// The same set without redundant inequalities: row `i` is dropped when
    /// maximising `a_i' x` over the kept rows (with row `i` relaxed by 1)
    /// stays within `LP_TOL` of `b_i`.
    pub fn minimal(&self) -> Result<Polytope> {
        // A row that the bounding box (2n LPs) cannot reach is redundant, no
        // LP of its own: on a terminal set most rows are (profiled: the LPs
        // here were most of `terminal_set`).
        let mut keep: Vec<usize> = (0..self.rows()).collect();
        if let Some((lo, hi)) = self.bounding_box()? {
            let reach = |r: usize| {
                (0..self.dim())
                    .map(|c| (self.a[(r, c)] * lo[c]).max(self.a[(r, c)] * hi[c]))
                    .sum::<f64>()
            };
            keep.retain(|&r| reach(r) >= self.b[r] - LP_TOL);
        }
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
                LpMax::Infeasible => return Ok(Polytope::empty_set(self.dim())),
                _ => i += 1,
            }
        }
        Ok(Polytope {
            a: self.a.select_rows(&keep),
            b: DVector::from_iterator(keep.len(), keep.iter().map(|&j| self.b[j])),
        })
    }

    /// The cut through the polytope with coordinates `fixed` (index, value)
    /// held, as a polytope in the remaining coordinates (in order).
    pub fn cut(&self, fixed: &[(usize, f64)]) -> Result<Polytope> {
        let n = self.dim();
        if fixed.iter().any(|&(i, v)| i >= n || !v.is_finite()) {
            return Err(DesignError::Invalid {
                name: "fixed",
                reason: format!("indices must be < {n} and values finite"),
            });
        }
        let free: Vec<usize> = (0..n)
            .filter(|i| !fixed.iter().any(|f| f.0 == *i))
            .collect();
        let a = self.a.select_columns(&free);
        let b = DVector::from_iterator(
            self.rows(),
            (0..self.rows())
                .map(|r| self.b[r] - fixed.iter().map(|&(i, v)| self.a[(r, i)] * v).sum::<f64>()),
        );
        // Rows that vanish in the cut are either always true or make it empty.
        let live: Vec<usize> = (0..a.nrows())
            .filter(|&r| a.row(r).norm() > 1e-12)
            .collect();
        if (0..a.nrows()).any(|r| !live.contains(&r) && b[r] < -LP_TOL) {
            return Ok(Polytope::empty_set(free.len()));
        }
        Polytope::new(
            a.select_rows(&live),
            DVector::from_iterator(live.len(), live.iter().map(|&r| b[r])),
        )
    }

    /// Vertices of a bounded 2-D polytope in counter-clockwise order (for
    /// plots); none if it is empty or has no area. A square is clipped by
    /// each half-plane in turn (no LP, so empty and degenerate cuts need no
    /// special case), then each vertex is solved again from its two lines.
    pub fn vertices_2d(&self) -> Result<Vec<[f64; 2]>> {
        if self.dim() != 2 {
            return Err(DesignError::Invalid {
                name: "polytope",
                reason: format!("vertices_2d needs dimension 2, got {}", self.dim()),
            });
        }
        // Rows are unit-norm, so a bounded set lies well inside this square;
        // its sides are lines m..m+4 after the m rows.
        let (m, l) = (self.rows(), 1e4 * (1.0 + self.b.amax()));
        let line = |k: usize| -> ([f64; 2], f64) {
            match k.checked_sub(m) {
                None => ([self.a[(k, 0)], self.a[(k, 1)]], self.b[k]),
                Some(s) => ([[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]][s], l),
            }
        };
        // Each vertex with the line of the edge that leaves it.
        let mut v: Vec<([f64; 2], usize)> = vec![
            ([-l, -l], m),
            ([l, -l], m + 1),
            ([l, l], m + 2),
            ([-l, l], m + 3),
        ];
        for r in 0..m {
            let (a, b) = line(r);
            let slack = |p: &[f64; 2]| b - a[0] * p[0] - a[1] * p[1];
            let mut out = Vec::with_capacity(v.len() + 1);
            for (i, &(p, e)) in v.iter().enumerate() {
                let q = v[(i + 1) % v.len()].0;
                let (sp, sq) = (slack(&p), slack(&q));
                let cross = || {
                    let t = sp / (sp - sq);
                    [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]
                };
                match (sp >= 0.0, sq >= 0.0) {
                    (true, true) => out.push((p, e)),
                    (true, false) => out.extend([(p, e), (cross(), r)]),
                    (false, true) => out.push((cross(), e)),
                    (false, false) => {}
                }
            }
            v = out;
            if v.len() < 3 {
                return Ok(Vec::new());
            }
        }
        if v.iter().any(|&(_, e)| e >= m) {
            return Err(DesignError::Invalid {
                name: "polytope",
                reason: "vertices_2d needs a bounded polytope".into(),
            });
        }
        let mut pts: Vec<[f64; 2]> = (0..v.len())
            .map(|i| {
                let ((a, b), (c, d)) = (line(v[(i + v.len() - 1) % v.len()].1), line(v[i].1));
                let det = a[0] * c[1] - a[1] * c[0];
                // Parallel lines (a repeated row) keep the clipped point.
                if det.abs() < 1e-9 {
                    v[i].0
                } else {
                    [(b * c[1] - a[1] * d) / det, (a[0] * d - b * c[0]) / det]
                }
            })
            .collect();
        let scale = 1.0
            + pts
                .iter()
                .map(|p| p[0].abs().max(p[1].abs()))
                .fold(0.0, f64::max);
        pts.dedup_by(|p, q| (p[0] - q[0]).hypot(p[1] - q[1]) <= 1e-12 * scale);
        while pts.len() > 1
            && (pts[0][0] - pts[pts.len() - 1][0]).hypot(pts[0][1] - pts[pts.len() - 1][1])
                <= 1e-12 * scale
        {
            pts.pop();
        }
        let area: f64 = (0..pts.len())
            .map(|i| {
                pts[i][0] * pts[(i + 1) % pts.len()][1] - pts[(i + 1) % pts.len()][0] * pts[i][1]
            })
            .sum();
        Ok(if pts.len() < 3 || area <= 0.0 {
            Vec::new()
        } else {
            pts
        })
    }
}
