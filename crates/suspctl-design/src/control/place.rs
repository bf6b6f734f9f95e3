//! Single-input pole placement.

use super::linalg::{complex, null_vector, shifted, Domain, C64};
use super::structure::uncontrollable_mode;
use crate::{check, DesignError, Result};
use nalgebra::{DMatrix, DVector};

/// Most refinement steps of a pole's null vector; each gains the digits its
/// conditioning (the distance of `(A, b)` from uncontrollability) leaves, so
/// few are needed.
const MAX_REFINE: usize = 10;

/// Single-input pole placement: `K` (1 x n) with `eig(A - B K) = poles`.
///
/// Method: each pole `lambda` fixes its closed-loop eigenvector up to scale
/// (the formulation of Kautsky, Nichols and Van Dooren, "Robust pole
/// assignment in linear state feedback", Int. J. Control 41(5), 1985, which
/// scipy's `place_poles` uses): with `[g; s]` the null vector of
/// `[A - lambda I, -b]`, `(A - b K) g = lambda g` exactly when `K g = s`
/// (`s = 0`, `g` an eigenvector of `A`, when `lambda` is an eigenvalue of
/// `A`). One such equation per real pole and the real and imaginary parts of
/// one per complex pair make the n x n linear system for `K`.
///
/// Accuracy: in plain `f64` the rounding errors of every step, the
/// eigenvectors' solves and the gain's, are amplified by the condition
/// number of the closed-loop eigenvector matrix, which close poles make
/// large. So each null vector is refined to about twice the working
/// precision by mixed-precision iterative refinement (Moler, "Iterative
/// refinement in floating point", J. ACM 14(2), 1967; Higham, "Accuracy and
/// Stability of Numerical Algorithms", 2nd ed., SIAM 2002, ch. 12): the SVD's
/// vector, then corrections from an `f64` LU with residuals computed by the
/// compensated dot product Dot2 (Ogita, Rump and Oishi, "Accurate sum and
/// dot product", SIAM J. Sci. Comput. 26(6), 2005), the vector carried as
/// unevaluated sums of two `f64`; and the n x n system is solved by Gaussian
/// elimination with partial pivoting in double-double arithmetic (Dekker, "A
/// floating-point technique for extending the available precision", Numer.
/// Math. 18, 1971). `K` is then accurate to about its own rounding unless
/// that condition number approaches `1 / f64::EPSILON`, so the closed-loop
/// eigenvalues are about as close to the poles as rounding the exact gain
/// to `f64` leaves them.
///
/// Errors for a `B` with more than one column, a pole count other than n,
/// non-conjugate or repeated poles, and uncontrollable `(A, B)`.
pub fn place(a: &DMatrix<f64>, b: &DMatrix<f64>, poles: &[C64]) -> Result<DMatrix<f64>> {
    let n = check::square("A", a)?;
    check::shape("B", b, n, 1, "single input: one column, rows like A")?;
    if poles.len() != n {
        return Err(DesignError::PoleRequest(format!(
            "{} poles requested for a system of order {n}",
            poles.len()
        )));
    }
    if poles.iter().any(|p| !p.re.is_finite() || !p.im.is_finite()) {
        return Err(DesignError::NonFinite { name: "poles" });
    }
    let scale = poles
        .iter()
        .map(|p| p.norm())
        .fold(a.norm(), f64::max)
        .max(1.0);
    for (i, p) in poles.iter().enumerate() {
        if poles[i + 1..]
            .iter()
            .any(|q| (p - q).norm() <= 1e-8 * scale)
        {
            return Err(DesignError::PoleRequest(format!(
                "pole {p:.6} is repeated; a single input can only place distinct poles with this method"
            )));
        }
        if p.im != 0.0 && !poles.iter().any(|q| (q - p.conj()).norm() <= 1e-12 * scale) {
            return Err(DesignError::PoleRequest(format!(
                "pole {p:.6} has no complex-conjugate partner"
            )));
        }
    }
    if let Some(l) = uncontrollable_mode(a, b, Domain::Continuous, false)? {
        return Err(DesignError::PoleRequest(format!(
            "(A, B) is not controllable: the mode at {l:.6} cannot be moved"
        )));
    }
    // Row i of `g` and entry i of `s`: the equation K g_i = s_i.
    let (mut g, mut s) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for p in poles {
        if p.im < 0.0 {
            continue; // its partner with positive imaginary part gives both equations
        }
        let z = pole_equation(a, b, *p)?;
        g.push(z[..n].iter().map(|c| c.re).collect::<Vec<_>>());
        s.push(z[n].re);
        if p.im != 0.0 {
            g.push(z[..n].iter().map(|c| c.im).collect());
            s.push(z[n].im);
        }
    }
    let k = solve_dd(g, s)?;
    Ok(DMatrix::from_row_slice(1, n, &k))
}

/// The unit null vector `[g; s]` of `[A - p I, -b]`, refined to about twice
/// the working precision: the SVD's null vector `z0` (made real for a real
/// pole), then refinement of the square system `[A - p I, -b; z0^H] z =
/// e_(n+1)`, which `(A, b)` controllable keeps nonsingular. The residual
/// takes `A` and `p` apart: `A - p I` rounded would be another problem.
fn pole_equation(a: &DMatrix<f64>, b: &DMatrix<f64>, p: C64) -> Result<Vec<CDd>> {
    let n = a.nrows();
    let mut m = DMatrix::<C64>::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n)).copy_from(&shifted(a, p));
    m.view_mut((0, n), (n, 1)).copy_from(&(-complex(b)));
    // The zero last row makes the SVD's V hold the null vector.
    let mut z0 = null_vector(m.clone())?;
    if p.im == 0.0 {
        // A real pole's null vector is real up to the SVD's phase; take it off.
        let big = z0
            .iter()
            .copied()
            .max_by(|x, y| x.norm().total_cmp(&y.norm()))
            .unwrap_or(C64::new(1.0, 0.0));
        z0 = z0.map(|z| C64::new((z * big.norm() / big).re, 0.0));
    }
    for j in 0..=n {
        m[(n, j)] = z0[j].conj();
    }
    let lu = m.clone().lu();
    // The unshifted rows, for the residual.
    m.view_mut((0, 0), (n, n)).copy_from(&complex(a));
    let mut z: Vec<CDd> = z0.iter().map(|&c| CDd::from(c)).collect();
    let mut last = f64::INFINITY;
    for _ in 0..MAX_REFINE {
        let r = DVector::from_iterator(
            n + 1,
            (0..=n).map(|i| {
                let row = (0..=n).map(|j| (m[(i, j)], z[j]));
                if i < n {
                    residual_c(row.chain(std::iter::once((-p, z[i]))), C64::new(0.0, 0.0))
                } else {
                    residual_c(row, C64::new(1.0, 0.0))
                }
            }),
        );
        let d = lu.solve(&r).ok_or_else(|| {
            DesignError::Singular(format!(
                "place: the eigenvector equation of pole {p:.6} is singular"
            ))
        })?;
        let size = d.norm();
        if size.is_nan() || size >= 0.5 * last {
            break; // not contracting (or not finite): keep the iterate
        }
        for (zi, di) in z.iter_mut().zip(d.iter()) {
            zi.add(*di);
        }
        if size <= f64::EPSILON * f64::EPSILON {
            break; // z is unit: converged to the resolution of two f64
        }
        last = size;
    }
    Ok(z)
}

/// `K` with `K g_i = s_i` for every row `i`: Gaussian elimination with
/// partial pivoting in double-double arithmetic, rounded to `f64` at the end.
fn solve_dd(mut g: Vec<Vec<Dd>>, mut s: Vec<Dd>) -> Result<Vec<f64>> {
    let n = s.len();
    let singular =
        || DesignError::Singular("place: closed-loop eigenvectors are linearly dependent".into());
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| g[i][c].hi.abs().total_cmp(&g[j][c].hi.abs()))
            .unwrap_or(c);
        let pivot_size = g[p][c].hi.abs();
        if pivot_size == 0.0 || !pivot_size.is_finite() {
            return Err(singular());
        }
        g.swap(c, p);
        s.swap(c, p);
        let (pivot, sc) = (g[c].clone(), s[c]);
        for r in c + 1..n {
            let f = g[r][c] / pivot[c];
            for j in c + 1..n {
                g[r][j] = g[r][j] - f * pivot[j];
            }
            s[r] = s[r] - f * sc;
        }
    }
    let mut k = vec![Dd::default(); n];
    for c in (0..n).rev() {
        let t = (c + 1..n).fold(s[c], |t, j| t - g[c][j] * k[j]);
        k[c] = t / g[c][c];
    }
    if k.iter().any(|v| !v.hi.is_finite()) {
        return Err(singular());
    }
    Ok(k.iter().map(|v| v.hi).collect())
}

/// `target - sum c z` over the `(c, z)` pairs, from Dot2 over the real and
/// imaginary parts.
fn residual_c(terms: impl Iterator<Item = (C64, CDd)> + Clone, target: C64) -> C64 {
    let re = dot2(
        std::iter::once((target.re, 1.0)).chain(terms.clone().flat_map(|(c, z)| {
            [
                (-c.re, z.re.hi),
                (-c.re, z.re.lo),
                (c.im, z.im.hi),
                (c.im, z.im.lo),
            ]
        })),
    );
    let im = dot2(
        std::iter::once((target.im, 1.0)).chain(terms.flat_map(|(c, z)| {
            [
                (-c.re, z.im.hi),
                (-c.re, z.im.lo),
                (-c.im, z.re.hi),
                (-c.im, z.re.lo),
            ]
        })),
    );
    C64::new(re.hi, im.hi)
}

/// An unevaluated sum `hi + lo` of two `f64` with `|lo| <= ulp(hi) / 2`.
#[derive(Debug, Clone, Copy, Default)]
struct Dd {
    hi: f64,
    lo: f64,
}

impl Dd {
    fn new(x: f64) -> Self {
        Dd { hi: x, lo: 0.0 }
    }
}

impl std::ops::AddAssign<f64> for Dd {
    fn add_assign(&mut self, d: f64) {
        let (s, e) = two_sum(self.hi, d);
        (self.hi, self.lo) = fast_two_sum(s, e + self.lo);
    }
}

// Double-double arithmetic (Dekker 1971; the accurate addition and the
// division as in Hida, Li and Bailey's QD library).
impl std::ops::Add for Dd {
    type Output = Dd;
    fn add(self, o: Dd) -> Dd {
        let (s1, s2) = two_sum(self.hi, o.hi);
        let (t1, t2) = two_sum(self.lo, o.lo);
        let (s1, s2) = fast_two_sum(s1, s2 + t1);
        let (hi, lo) = fast_two_sum(s1, s2 + t2);
        Dd { hi, lo }
    }
}

impl std::ops::Neg for Dd {
    type Output = Dd;
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl std::ops::Sub for Dd {
    type Output = Dd;
    fn sub(self, o: Dd) -> Dd {
        self + -o
    }
}

impl std::ops::Mul for Dd {
    type Output = Dd;
    fn mul(self, o: Dd) -> Dd {
        let (p, e) = two_prod(self.hi, o.hi);
        let (hi, lo) = fast_two_sum(p, e + (self.hi * o.lo + self.lo * o.hi));
        Dd { hi, lo }
    }
}

impl std::ops::Div for Dd {
    type Output = Dd;
    fn div(self, o: Dd) -> Dd {
        let q1 = self.hi / o.hi;
        let r = self - o * Dd::new(q1);
        let q2 = r.hi / o.hi;
        let r = r - o * Dd::new(q2);
        let q3 = r.hi / o.hi;
        let (hi, lo) = fast_two_sum(q1, q2);
        let mut q = Dd { hi, lo };
        q += q3;
        q
    }
}

/// A complex number whose parts are [`Dd`].
#[derive(Debug, Clone, Copy, Default)]
struct CDd {
    re: Dd,
    im: Dd,
}

impl CDd {
    fn add(&mut self, d: C64) {
        self.re += d.re;
        self.im += d.im;
    }
}

impl From<C64> for CDd {
    fn from(c: C64) -> Self {
        CDd {
            re: Dd::new(c.re),
            im: Dd::new(c.im),
        }
    }
}

/// Knuth's TwoSum: `s + e == a + b` exactly, `s = fl(a + b)`.
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// Dekker's FastTwoSum, exact when `|a| >= |b|` (or `a` is zero).
fn fast_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

/// TwoProduct by fused multiply-add: `p + e == a * b` exactly.
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// Dot2 of Ogita, Rump and Oishi: `sum x y` as if computed in twice the
/// working precision, returned as `hi + lo`.
fn dot2(terms: impl IntoIterator<Item = (f64, f64)>) -> Dd {
    let (mut s, mut c) = (0.0, 0.0);
    for (x, y) in terms {
        let (p, e) = two_prod(x, y);
        let (t, f) = two_sum(s, p);
        s = t;
        c += e + f;
    }
    let (hi, lo) = two_sum(s, c);
    Dd { hi, lo }
}
