//! Control primitives: discretisation, Riccati, Lyapunov, pole placement,
//! controllability. Dense `f64`, sized for suspension models (n <= ~10).

use crate::check;
use crate::{DesignError, Result};
use nalgebra::{Complex, DMatrix, DVector};

/// Complex number type of eigenvalues and poles.
pub type C64 = Complex<f64>;

/// Which stability region a check refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Domain {
    /// Continuous time: stable means Re(lambda) < 0.
    Continuous,
    /// Discrete time: stable means |lambda| < 1.
    Discrete,
}

impl Domain {
    fn unstable(self, l: C64) -> bool {
        match self {
            Domain::Continuous => l.re >= 0.0,
            Domain::Discrete => l.norm() >= 1.0,
        }
    }
}

/// Iteration cap of nalgebra's SVD: its default
/// defaults iterate without bound; these matrices converge in far fewer.
const MAX_QR_ITER: usize = 10_000;

/// Eigenvalues of a square matrix: faer's Hessenberg-QR (LAPACK-grade
/// accuracy, bounded iterations).
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<C64>> {
    let m = faer::Mat::<f64>::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)]);
    m.eigenvalues().map_err(|e| DesignError::NoConvergence(format!("eigenvalues did not converge: {e:?}")))
}

/// Smallest eigenvalue of the symmetric part of `m` (symmetric QR, capped).
pub(crate) fn min_eig(m: &DMatrix<f64>) -> Result<f64> {
    let s = (m + m.transpose()) * 0.5;
    nalgebra::SymmetricEigen::try_new(s, f64::EPSILON, MAX_QR_ITER)
        .map(|e| e.eigenvalues.min())
        .ok_or_else(|| DesignError::NoConvergence("symmetric eigenvalues did not converge".into()))
}

/// Unit right null vector of a (nearly) singular square complex matrix:
/// the right singular vector of its smallest singular value.
fn null_vector(m: DMatrix<C64>) -> Result<DVector<C64>> {
    let svd = m
        .try_svd(false, true, f64::EPSILON, MAX_QR_ITER)
        .ok_or_else(|| DesignError::NoConvergence("SVD did not converge".into()))?;
    let imin = svd.singular_values.imin();
    let vt = svd.v_t.ok_or_else(|| DesignError::NoConvergence("SVD returned no V".into()))?;
    Ok(vt.row(imin).transpose().map(|z| z.conj()))
}

/// Smallest singular value of a complex matrix.
fn min_singular_value(m: DMatrix<C64>) -> Result<f64> {
    m.try_svd(false, false, f64::EPSILON, MAX_QR_ITER)
        .map(|s| s.singular_values.min())
        .ok_or_else(|| DesignError::NoConvergence("SVD did not converge".into()))
}

fn complex(a: &DMatrix<f64>) -> DMatrix<C64> {
    a.map(|v| C64::new(v, 0.0))
}

fn shifted(a: &DMatrix<f64>, l: C64) -> DMatrix<C64> {
    let mut m = complex(a);
    for i in 0..a.nrows() {
        m[(i, i)] -= l;
    }
    m
}

/// Exact zero-order-hold discretisation (paper eq. 27):
/// `G = exp(A T)`, `H = int_0^T exp(A s) ds B`, from one matrix exponential
/// of the augmented matrix `[[A, B], [0, 0]] T` (Van Loan), computed by
/// nalgebra's scaling-and-squaring Pade approximant.
///
/// `dt` is the sample period in s.
pub fn c2d(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = check::square("A", a)?;
    let m = check::rows("B", b, n, "rows like A")?;
    check::positive("dt", dt)?;
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = aug.exp();
    check::finite("exp([A B; 0 0] dt) (A*dt too large)", &e)?;
    Ok((e.view((0, 0), (n, n)).into_owned(), e.view((0, n), (n, m)).into_owned()))
}

/// Whether `(A, B)` has a mode that cannot be moved, by the PBH test:
/// returns the first eigenvalue `lambda` of `A` (in `domain`'s unstable
/// region if `only_unstable`) with `rank [A - lambda I, B] < n`, judged by the
/// smallest singular value against `1e-9 * max(1, ||[A B]||)`.
pub fn uncontrollable_mode(a: &DMatrix<f64>, b: &DMatrix<f64>, domain: Domain, only_unstable: bool) -> Result<Option<C64>> {
    let n = a.nrows();
    let m = b.ncols();
    let scale = a.norm().max(b.norm()).max(1.0);
    for l in eigenvalues(a)? {
        if only_unstable && !domain.unstable(l) {
            continue;
        }
        let mut pbh = DMatrix::<C64>::zeros(n, n + m);
        pbh.view_mut((0, 0), (n, n)).copy_from(&shifted(a, l));
        pbh.view_mut((0, n), (n, m)).copy_from(&complex(b));
        if min_singular_value(pbh)? <= 1e-9 * scale {
            return Ok(Some(l));
        }
    }
    Ok(None)
}

/// Controllability matrix `[B, A B, ..., A^(n-1) B]`.
pub fn ctrb(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = check::square("A", a)?;
    let m = check::rows("B", b, n, "rows like A")?;
    let mut c = DMatrix::zeros(n, n * m);
    let mut blk = b.clone();
    for k in 0..n {
        c.view_mut((0, k * m), (n, m)).copy_from(&blk);
        blk = a * blk;
    }
    Ok(c)
}

/// Observability matrix `[C; C A; ...; C A^(n-1)]`.
pub fn obsv(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    check::square("A", a)?;
    if c.ncols() != a.nrows() {
        return Err(DesignError::Shape { name: "C", expected: format!("px{} (columns like A)", a.nrows()), found: c.shape() });
    }
    Ok(ctrb(&a.transpose(), &c.transpose())?.transpose())
}

/// Whether `(A, B)` is controllable (PBH test, see [`uncontrollable_mode`];
/// better conditioned than the rank of [`ctrb`]).
pub fn is_controllable(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<bool> {
    let n = check::square("A", a)?;
    check::rows("B", b, n, "rows like A")?;
    Ok(uncontrollable_mode(a, b, Domain::Continuous, false)?.is_none())
}

/// Whether `(A, C)` is observable (PBH test on the dual pair).
pub fn is_observable(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<bool> {
    let n = check::square("A", a)?;
    if c.ncols() != n || c.nrows() == 0 {
        return Err(DesignError::Shape { name: "C", expected: format!("px{n} (columns like A)"), found: c.shape() });
    }
    check::finite("C", c)?;
    is_controllable(&a.transpose(), &c.transpose())
}

/// Whether every mode of `(A, B)` that is not stable in `domain` is controllable.
pub fn is_stabilisable(a: &DMatrix<f64>, b: &DMatrix<f64>, domain: Domain) -> Result<bool> {
    let n = check::square("A", a)?;
    check::rows("B", b, n, "rows like A")?;
    Ok(uncontrollable_mode(a, b, domain, true)?.is_none())
}

/// Stabilising solution `S` of the discrete algebraic Riccati equation
/// `S = A' S A - A' S B (R + B' S B)^-1 B' S A + Q`.
///
/// Method: the structure-preserving doubling algorithm (Chu, Fan, Lin 2005),
/// quadratically convergent and free of eigenvector computations; checked
/// afterwards by its relative residual and by the closed-loop spectral radius.
/// Requires `Q = Q' >= 0`, `R = R' > 0`, `(A, B)` stabilisable and `(Q, A)`
/// detectable (both PBH-tested first).
pub fn dare(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = check::square("A", a)?;
    let m = check::rows("B", b, n, "rows like A")?;
    check::shape("Q", q, n, n, "like A")?;
    check::shape("R", r, m, m, "one row and column per input")?;
    check::definite("Q", q, false)?;
    check::definite("R", r, true)?;
    if let Some(l) = uncontrollable_mode(a, b, Domain::Discrete, true)? {
        return Err(DesignError::NotStabilisable(format!(
            "(A, B) is not stabilisable: the mode at {l:.6} (|lambda| >= 1) is uncontrollable"
        )));
    }
    if let Some(l) = uncontrollable_mode(&a.transpose(), q, Domain::Discrete, true)? {
        return Err(DesignError::NotStabilisable(format!(
            "(Q, A) is not detectable: the mode at {l:.6} (|lambda| >= 1) is not weighted by Q"
        )));
    }
    let chol = r.clone().cholesky().ok_or(DesignError::Invalid { name: "R", reason: "must be positive definite".into() })?;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut ak = a.clone();
    let mut gk = b * chol.solve(&b.transpose());
    let mut hk = q.clone();
    const MAX_ITER: usize = 200;
    let mut converged = false;
    for _ in 0..MAX_ITER {
        let lu = (&eye + &gk * &hk).lu();
        let (Some(wa), Some(wg)) = (lu.solve(&ak), lu.solve(&gk)) else {
            return Err(DesignError::Singular("DARE doubling: I + G H became singular".into()));
        };
        let h_next = symmetrise(&(&hk + ak.transpose() * &hk * &wa));
        let g_next = symmetrise(&(&gk + &ak * &wg * ak.transpose()));
        ak = &ak * &wa;
        let step = (&h_next - &hk).norm();
        hk = h_next;
        gk = g_next;
        check::finite("DARE iterate (diverged)", &hk)?;
        if step <= 1e-15 * hk.norm().max(f64::MIN_POSITIVE) || ak.norm() <= 1e-300 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(DesignError::NoConvergence(format!("DARE doubling did not converge in {MAX_ITER} iterations")));
    }
    let s = hk;
    let k = lqr_gain(a, b, r, &s)?;
    let rho = spectral_radius(&(a - b * &k))?;
    if rho >= 1.0 {
        return Err(DesignError::NotStabilisable(format!("DARE solution does not stabilise: closed-loop spectral radius {rho}")));
    }
    // Relative to the size of the equation's terms, which is what rounding scales with.
    let res = riccati_residual(a, b, q, r, &s);
    let terms = a.norm().powi(2) * s.norm() + s.norm() + q.norm();
    if res > 1e-10 * terms.max(1e-300) {
        return Err(DesignError::NoConvergence(format!("DARE residual {res:.3e} too large relative to its terms ({terms:.3e})")));
    }
    Ok(s)
}

/// `K = (R + B' S B)^-1 B' S A`.
fn lqr_gain(a: &DMatrix<f64>, b: &DMatrix<f64>, r: &DMatrix<f64>, s: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let bts = b.transpose() * s;
    (r + &bts * b)
        .cholesky()
        .map(|c| c.solve(&(bts * a)))
        .ok_or(DesignError::Singular("R + B' S B is not positive definite".into()))
}

/// Frobenius norm of `A' S A - S - A' S B (R + B' S B)^-1 B' S A + Q`.
pub fn riccati_residual(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>, s: &DMatrix<f64>) -> f64 {
    let bts_a = b.transpose() * s * a;
    let mid = (r + b.transpose() * s * b).lu().solve(&bts_a).unwrap_or_else(|| DMatrix::from_element(b.ncols(), a.ncols(), f64::NAN));
    (a.transpose() * s * a - s - bts_a.transpose() * mid + q).norm()
}

fn symmetrise(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Largest eigenvalue modulus.
pub fn spectral_radius(a: &DMatrix<f64>) -> Result<f64> {
    Ok(eigenvalues(a)?.iter().map(|l| l.norm()).fold(0.0, f64::max))
}

/// Discrete LQR result for `u = -K x`.
#[derive(Debug, Clone)]
pub struct Lqr {
    /// State feedback gain `K` (m x n), N per state unit.
    pub k: DMatrix<f64>,
    /// Stabilising Riccati solution `S` (n x n).
    pub s: DMatrix<f64>,
    /// Closed-loop eigenvalues of `G - H K`.
    pub e: Vec<C64>,
}

/// Discrete LQR for `x+ = G x + H u`, cost `sum x' Q x + u' R u`
/// (errors name the arguments `G`, `H`, `Q`, `R`):
/// `K = (R + H' S H)^-1 H' S G` with `S` from [`dare`].
pub fn dlqr(g: &DMatrix<f64>, h: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Lqr> {
    let s = dare(g, h, q, r).map_err(|e| e.renamed("A", "G").renamed("B", "H"))?;
    let k = lqr_gain(g, h, r, &s)?;
    let e = eigenvalues(&(g - h * &k))?;
    Ok(Lqr { k, s, e })
}

/// Solves the continuous Lyapunov equation `A X + X A' + Q = 0`.
///
/// Method: the Kronecker form `(I (x) A + A (x) I) vec X = -vec Q` solved by
/// LU with full pivoting: backward stable and exact in structure, O(n^6),
/// meant for n <= ~10. Errors when `lambda_i + lambda_j = 0` for some pair of
/// eigenvalues of `A` (no unique solution).
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = check::square("A", a)?;
    check::shape("Q", q, n, n, "like A")?;
    let eig = eigenvalues(a)?;
    let scale = a.norm().max(1.0);
    for (i, li) in eig.iter().enumerate() {
        for lj in &eig[i..] {
            if (li + lj).norm() <= 1e-10 * scale {
                return Err(DesignError::Singular(format!(
                    "lyap: A has eigenvalues {li:.6} and {lj:.6} summing to 0, so A X + X A' + Q = 0 has no unique solution"
                )));
            }
        }
    }
    let mut op = DMatrix::zeros(n * n, n * n);
    for j in 0..n {
        for i in 0..n {
            for k in 0..n {
                op[(i + j * n, k + j * n)] += a[(i, k)];
                op[(i + j * n, i + k * n)] += a[(j, k)];
            }
        }
    }
    solve_vec(op, q, n, "lyap")
}

/// Solves the discrete Lyapunov equation `A X A' - X + Q = 0`.
///
/// Method: the Kronecker form `(A (x) A - I) vec X = -vec Q` by LU with full
/// pivoting (as [`lyap`]). Errors when `lambda_i lambda_j = 1` for some pair
/// of eigenvalues of `A`.
pub fn dlyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = check::square("A", a)?;
    check::shape("Q", q, n, n, "like A")?;
    let eig = eigenvalues(a)?;
    for (i, li) in eig.iter().enumerate() {
        for lj in &eig[i..] {
            if (C64::new(1.0, 0.0) - li * lj).norm() <= 1e-10 {
                return Err(DesignError::Singular(format!(
                    "dlyap: A has eigenvalues {li:.6} and {lj:.6} with product 1, so A X A' - X + Q = 0 has no unique solution"
                )));
            }
        }
    }
    let mut op = -DMatrix::<f64>::identity(n * n, n * n);
    for j in 0..n {
        for i in 0..n {
            for l in 0..n {
                for k in 0..n {
                    op[(i + j * n, k + l * n)] += a[(j, l)] * a[(i, k)];
                }
            }
        }
    }
    solve_vec(op, q, n, "dlyap")
}

/// Solves `op vec X = -vec Q` and reshapes; symmetric `Q` gives symmetric `X`.
fn solve_vec(op: DMatrix<f64>, q: &DMatrix<f64>, n: usize, what: &str) -> Result<DMatrix<f64>> {
    let rhs = DVector::from_iterator(n * n, q.iter().map(|v| -v));
    let x = op
        .full_piv_lu()
        .solve(&rhs)
        .ok_or_else(|| DesignError::Singular(format!("{what}: the Kronecker operator is singular")))?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    check::finite("Lyapunov solution (operator nearly singular)", &x)?;
    let sym = (q - q.transpose()).amax() <= 1e-14 * q.amax();
    Ok(if sym { symmetrise(&x) } else { x })
}

/// Single-input pole placement: `K` (1 x n) with `eig(A - B K) = poles`.
///
/// Method: for each requested pole `lambda` the closed-loop eigenvector `v`
/// and `s = K v` span the null space of `[A - lambda I, -B]`, taken from its
/// SVD (so poles at eigenvalues of `A` are fine); then `K V = S` is solved by
/// LU with real and imaginary parts for complex pairs, and refined by up to
/// three Newton steps on the eigenvalue sensitivities. Errors for a `B` with
/// more than one column, a pole count other than n, non-conjugate or
/// repeated poles, and uncontrollable `(A, B)`.
pub fn place(a: &DMatrix<f64>, b: &DMatrix<f64>, poles: &[C64]) -> Result<DMatrix<f64>> {
    let n = check::square("A", a)?;
    check::shape("B", b, n, 1, "single input: one column, rows like A")?;
    if poles.len() != n {
        return Err(DesignError::PoleRequest(format!("{} poles requested for a system of order {n}", poles.len())));
    }
    if poles.iter().any(|p| !p.re.is_finite() || !p.im.is_finite()) {
        return Err(DesignError::NonFinite { name: "poles" });
    }
    let scale = poles.iter().map(|p| p.norm()).fold(a.norm(), f64::max).max(1.0);
    for (i, p) in poles.iter().enumerate() {
        if poles[i + 1..].iter().any(|q| (p - q).norm() <= 1e-8 * scale) {
            return Err(DesignError::PoleRequest(format!(
                "pole {p:.6} is repeated; a single input can only place distinct poles with this method"
            )));
        }
        if p.im != 0.0 && !poles.iter().any(|q| (q - p.conj()).norm() <= 1e-12 * scale) {
            return Err(DesignError::PoleRequest(format!("pole {p:.6} has no complex-conjugate partner")));
        }
    }
    if let Some(l) = uncontrollable_mode(a, b, Domain::Continuous, false)? {
        return Err(DesignError::PoleRequest(format!("(A, B) is not controllable: the mode at {l:.6} cannot be moved")));
    }
    let mut v = DMatrix::<f64>::zeros(n, n);
    let mut s = DMatrix::<f64>::zeros(1, n);
    let mut col = 0;
    for p in poles {
        if p.im < 0.0 {
            continue; // its partner with positive imaginary part fills both columns
        }
        let (vec, sk) = closed_loop_eigenvector(a, b, *p)?;
        if p.im == 0.0 {
            v.set_column(col, &vec.map(|z| z.re));
            s[col] = sk.re;
            col += 1;
        } else {
            v.set_column(col, &vec.map(|z| z.re));
            v.set_column(col + 1, &vec.map(|z| z.im));
            s[col] = sk.re;
            s[col + 1] = sk.im;
            col += 2;
        }
    }
    let kt = v
        .transpose()
        .full_piv_lu()
        .solve(&s.transpose())
        .ok_or_else(|| DesignError::Singular("place: closed-loop eigenvectors are linearly dependent".into()))?;
    refine_placement(a, b, kt.transpose(), poles)
}

/// Newton steps on `eig(A - b K) = poles` with the first-order eigenvalue
/// sensitivity `d lambda_i = -(w_i' b)(dK v_i) / (w_i' v_i)`; a step is kept
/// only if it lowers the largest pole error, so this never makes `K` worse.
fn refine_placement(a: &DMatrix<f64>, b: &DMatrix<f64>, k: DMatrix<f64>, poles: &[C64]) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let mut best = (pole_error(&(a - b * &k), poles)?, k);
    for _ in 0..3 {
        let acl = a - b * &best.1;
        let mut jac = DMatrix::<f64>::zeros(2 * n, n);
        let mut rhs = DVector::<f64>::zeros(2 * n);
        for (i, (&target, mu)) in poles.iter().zip(matched_eigenvalues(&acl, poles)?).enumerate() {
            let v = null_vector(shifted(&acl, mu))?;
            let w = null_vector(shifted(&acl, mu).adjoint())?;
            let wb: C64 = w.iter().zip(b.iter()).map(|(wi, bi)| wi.conj() * bi).sum();
            let wv: C64 = w.iter().zip(v.iter()).map(|(wi, vi)| wi.conj() * vi).sum();
            let coef = -wb / wv;
            for j in 0..n {
                let d = coef * v[j];
                jac[(2 * i, j)] = d.re;
                jac[(2 * i + 1, j)] = d.im;
            }
            rhs[2 * i] = (target - mu).re;
            rhs[2 * i + 1] = (target - mu).im;
        }
        let Some(svd) = jac.try_svd(true, true, f64::EPSILON, MAX_QR_ITER) else { break };
        let Ok(dk) = svd.solve(&rhs, 1e-14) else { break };
        let k_new = &best.1 + DMatrix::from_row_slice(1, n, dk.as_slice());
        let err_new = pole_error(&(a - b * &k_new), poles)?;
        // Also stops on NaN: a step is kept only when it is a strict improvement.
        if err_new.partial_cmp(&best.0) != Some(std::cmp::Ordering::Less) {
            break;
        }
        best = (err_new, k_new);
    }
    Ok(best.1)
}

/// Eigenvalues of `m` in the order of `targets`, each matched greedily to the nearest target.
fn matched_eigenvalues(m: &DMatrix<f64>, targets: &[C64]) -> Result<Vec<C64>> {
    let mut got = eigenvalues(m)?;
    Ok(targets
        .iter()
        .map(|t| {
            let i = (0..got.len()).min_by(|&x, &y| (got[x] - t).norm().total_cmp(&(got[y] - t).norm())).unwrap_or(0);
            got.swap_remove(i)
        })
        .collect())
}

/// Largest relative distance between the eigenvalues of `m` and `targets`.
fn pole_error(m: &DMatrix<f64>, targets: &[C64]) -> Result<f64> {
    Ok(matched_eigenvalues(m, targets)?.iter().zip(targets).map(|(g, t)| (g - t).norm() / t.norm().max(1.0)).fold(0.0, f64::max))
}

/// Null vector `(v, s)` of `[A - p I, -b]`, phase-normalised so a real `p`
/// gives a real `v`.
fn closed_loop_eigenvector(a: &DMatrix<f64>, b: &DMatrix<f64>, p: C64) -> Result<(DVector<C64>, C64)> {
    let n = a.nrows();
    // Square (n+1) x (n+1) with a zero last row, so the thin SVD holds the null vector.
    let mut m = DMatrix::<C64>::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n)).copy_from(&shifted(a, p));
    m.view_mut((0, n), (n, 1)).copy_from(&complex(&-b));
    let null = null_vector(m)?;
    let big = null.iter().copied().max_by(|x, y| x.norm().total_cmp(&y.norm())).unwrap_or(C64::new(1.0, 0.0));
    let null = null.map(|z| z * big.norm() / big);
    Ok((null.rows(0, n).into_owned(), null[n]))
}
