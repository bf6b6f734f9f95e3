//! The finite-horizon problem condensed into an mpQP in `x_0`: the
//! prediction matrices, the cost, the stacked constraints and the
//! terminal set.

use super::{EmpcSettings, StageConstraints, Terminal};
use crate::geometry::{max_output_admissible, MoasSettings, Polytope};
use crate::mpqp::Mpqp;
use crate::{check, DesignError, Model, Result};
use nalgebra::{DMatrix, DVector};

/// The condensed problem and what is needed to read its solution.
#[derive(Debug, Clone)]
pub struct Condensed {
    /// The mpQP in `th = x_0`, `z = (u_0, .., u_{N-1})` in N.
    pub problem: Mpqp,
    /// Terminal cost `P` (DARE solution).
    pub p: DMatrix<f64>,
    /// Rows of the terminal set `T x_N <= t` (empty for `Terminal::None`).
    pub terminal_rows: usize,
}

/// Smallest half width of the state box, model units: below it the
/// parameter set has no interior the mpQP's tolerances (1e-9) resolve.
pub const MIN_HALF_WIDTH: f64 = 1e-6;

/// Errors, naming `state_box`, unless it has `n` finite half widths of at
/// least [`MIN_HALF_WIDTH`].
pub(super) fn check_state_box(state_box: &[f64], n: usize) -> Result<()> {
    if state_box.len() == n
        && state_box
            .iter()
            .all(|v| v.is_finite() && *v >= MIN_HALF_WIDTH)
    {
        return Ok(());
    }
    Err(DesignError::Invalid {
        name: "state_box",
        reason: format!(
            "need {n} finite half widths of at least {MIN_HALF_WIDTH}, got {state_box:?}"
        ),
    })
}

/// Condenses the MPC problem of `model` into an mpQP (`x_k = G^k x_0 +
/// sum_j G^(k-1-j) H u_j`): `H = 2 (S_u' Qbar S_u + Rbar)`, `F = 2 S_u'
/// Qbar S_x`, `f = 0`, with the constraints stacked as `A U <= b + B x_0`.
pub fn condense(model: &dyn Model, s: &EmpcSettings) -> Result<Condensed> {
    let n = model.order();
    let nn = s.horizon;
    check_settings(s, n)?;
    let (g, h) = model.discretize()?;
    let u_max = model.params().u_max;
    let lqr = s.lqr(&g, &h)?;
    let p = lqr.s.clone();
    let pred = Prediction::new(&g, &h, nn);
    let (hq, fq) = cost(&pred, s, &p);
    let mut rows = Rows::default();
    rows.input_bounds(nn, n, u_max);
    rows.state_box(&pred, &s.state_box);
    if let Some(st) = &s.stage {
        rows.stage(&pred, st)?;
    }
    let mut terminal_rows = 0;
    if s.terminal == Terminal::LqrInvariant {
        let set = terminal_set(&g, &h, &lqr.k, u_max, &s.state_box)?;
        terminal_rows = set.rows();
        rows.terminal(&pred, &set);
    }
    let (a, b, b_th) = rows.into_matrices(nn, n);
    // The parameter x_0 ranges over the state box.
    let hi: Vec<f64> = s.state_box.clone();
    let lo: Vec<f64> = hi.iter().map(|v| -v).collect();
    let problem = Mpqp::new(
        hq,
        DVector::zeros(nn),
        fq,
        a,
        b,
        b_th,
        Polytope::from_box(&lo, &hi)?,
    )?;
    Ok(Condensed {
        problem,
        p,
        terminal_rows,
    })
}

/// Errors, naming the setting, unless the horizon is 1..=100, `Q` n x n
/// and PSD, `R > 0`, the state box valid and the cross weight n x 1.
fn check_settings(s: &EmpcSettings, n: usize) -> Result<()> {
    let nn = s.horizon;
    if nn == 0 || nn > 100 {
        return Err(DesignError::Invalid {
            name: "horizon",
            reason: format!("must be in 1..=100 samples, got {nn}"),
        });
    }
    check::shape("Q", &s.q, n, n, "like the model's state")?;
    check::definite("Q", &s.q, false)?;
    check::positive("R", s.r)?;
    check_state_box(&s.state_box, n)?;
    if let Some(c) = &s.cross {
        check::shape("N (cross weight)", c, n, 1, "n x 1, like the model's state")?;
    }
    Ok(())
}

/// The prediction matrices of `x_k = S_x(k) x_0 + S_u(k) U` over the horizon.
struct Prediction {
    /// `G^k`, `k = 0..=N`.
    powers: Vec<DMatrix<f64>>,
    /// The input matrix `H` (n x 1).
    h: DMatrix<f64>,
    /// Horizon N.
    horizon: usize,
}

impl Prediction {
    /// The powers `G^0 .. G^N` the blocks are made of.
    fn new(g: &DMatrix<f64>, h: &DMatrix<f64>, horizon: usize) -> Self {
        let n = g.nrows();
        let mut powers = vec![DMatrix::identity(n, n)];
        for k in 1..=horizon {
            powers.push(g * &powers[k - 1]);
        }
        Self {
            powers,
            h: h.clone(),
            horizon,
        }
    }

    /// States n.
    fn states(&self) -> usize {
        self.h.nrows()
    }

    /// `S_x(k) = G^k` (n x n).
    fn sx(&self, k: usize) -> &DMatrix<f64> {
        &self.powers[k]
    }

    /// `S_u(k)` (n x N): column `j < k` is `G^(k-1-j) H`, the rest zero.
    fn su(&self, k: usize) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.states(), self.horizon);
        for j in 0..k {
            m.set_column(j, &(&self.powers[k - 1 - j] * &self.h).column(0));
        }
        m
    }
}

/// The cost's `H = 2 (S_u' Qbar S_u + Rbar)` and `F = 2 S_u' Qbar S_x`
/// (with the cross terms, if any), `Qbar` weighting `x_N` by `P`.
fn cost(pred: &Prediction, s: &EmpcSettings, p: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, nn) = (pred.states(), pred.horizon);
    let mut hq = DMatrix::from_diagonal_element(nn, nn, s.r);
    let mut fq = DMatrix::zeros(nn, n);
    for k in 1..=nn {
        let w = if k == nn { p } else { &s.q };
        let (a, b) = (pred.su(k), pred.sx(k));
        hq += a.transpose() * w * &a;
        fq += a.transpose() * w * b;
    }
    if let Some(c) = &s.cross {
        add_cross_terms(pred, c, &mut hq, &mut fq);
    }
    // H = 2 (Su' Qbar Su + Rbar), symmetrised against rounding.
    let hq = &hq + hq.transpose();
    let fq = fq * 2.0;
    (hq, fq)
}

/// Adds the cross terms `x_k' N u_k` (k < N; `x_0 = th`) to the halves of
/// `U' H U / 2` and of `U' F th` that [`cost`] builds.
fn add_cross_terms(
    pred: &Prediction,
    c: &DMatrix<f64>,
    hq: &mut DMatrix<f64>,
    fq: &mut DMatrix<f64>,
) {
    let (n, nn) = (pred.states(), pred.horizon);
    for k in 0..nn {
        let (a, b) = (pred.su(k), pred.sx(k));
        let ak = a.transpose() * c; // nn x 1: the row e_k' scaled by x_k's U part
        for j in 0..nn {
            hq[(j, k)] += ak[j];
            hq[(k, j)] += ak[j];
        }
        let bk = c.transpose() * b; // 1 x n
        for i in 0..n {
            fq[(k, i)] += bk[i];
        }
    }
}

/// The constraints as rows of `A U <= b + B x_0`, stacked in the order added.
#[derive(Default)]
struct Rows {
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    b_th: Vec<Vec<f64>>,
}

impl Rows {
    fn add(&mut self, a: Vec<f64>, b: f64, b_th: Vec<f64>) {
        self.a.push(a);
        self.b.push(b);
        self.b_th.push(b_th);
    }

    /// The input bound `|u_k| <= u_max`, `k < N`.
    fn input_bounds(&mut self, nn: usize, n: usize, u_max: f64) {
        for k in 0..nn {
            for sign in [1.0, -1.0] {
                let mut a = vec![0.0; nn];
                a[k] = sign;
                self.add(a, u_max, vec![0.0; n]);
            }
        }
    }

    /// The state box on `x_1 .. x_N` (n half widths, [`check_settings`]).
    fn state_box(&mut self, pred: &Prediction, state_box: &[f64]) {
        for k in 1..=pred.horizon {
            let (a, b) = (pred.su(k), pred.sx(k));
            for (i, &half_width) in state_box.iter().enumerate() {
                for sign in [1.0, -1.0] {
                    self.add(
                        a.row(i).iter().map(|v| sign * v).collect(),
                        half_width,
                        b.row(i).iter().map(|v| -sign * v).collect(),
                    );
                }
            }
        }
    }

    /// The stage constraints `E x_k + L u_k <= M`, `k < N`, once their
    /// shapes are checked.
    fn stage(&mut self, pred: &Prediction, st: &StageConstraints) -> Result<()> {
        let n = pred.states();
        let rows = st.e.nrows();
        check::shape(
            "E",
            &st.e,
            rows,
            n,
            "stage constraints, one column per state",
        )?;
        check::shape(
            "L",
            &st.l,
            rows,
            1,
            "stage constraints, one column (the force)",
        )?;
        check::shape(
            "M",
            &DMatrix::from_column_slice(st.m.len(), 1, st.m.as_slice()),
            rows,
            1,
            "one bound per row of E",
        )?;
        for k in 0..pred.horizon {
            let (a, b) = (pred.su(k), pred.sx(k));
            for i in 0..rows {
                // E (Sx_k x0 + Su_k U) + L u_k <= M.
                let mut row: Vec<f64> = (st.e.row(i) * &a).iter().copied().collect();
                row[k] += st.l[(i, 0)];
                self.add(row, st.m[i], (-(st.e.row(i) * b)).iter().copied().collect());
            }
        }
        Ok(())
    }

    /// The terminal rows: `x_N` in `set` (`T x <= t`).
    fn terminal(&mut self, pred: &Prediction, set: &Polytope) {
        let (a, b) = (pred.su(pred.horizon), pred.sx(pred.horizon));
        for i in 0..set.rows() {
            let t = set.a().row(i);
            self.add(
                (t * &a).iter().copied().collect(),
                set.b()[i],
                (-(t * b)).iter().copied().collect(),
            );
        }
    }

    /// `(A, b, B)` of the stack, for N inputs and n states.
    fn into_matrices(self, nn: usize, n: usize) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>) {
        let m = self.b.len();
        let a = DMatrix::from_row_iterator(m, nn, self.a.into_iter().flatten());
        let b_th = DMatrix::from_row_iterator(m, n, self.b_th.into_iter().flatten());
        (a, DVector::from_vec(self.b), b_th)
    }
}

/// The maximal admissible set of `x+ = (G - H K) x` under `|K x| <= u_max`
/// and the state box, `K` (1 x n) the LQR gain of the stage cost ([`EmpcSettings::lqr`]).
pub fn terminal_set(
    g: &DMatrix<f64>,
    h: &DMatrix<f64>,
    k: &DMatrix<f64>,
    u_max: f64,
    state_box: &[f64],
) -> Result<Polytope> {
    let n = g.nrows();
    let acl = g - h * k;
    let mut c = DMatrix::zeros(2 + 2 * n, n);
    let mut d = DVector::zeros(2 + 2 * n);
    c.row_mut(0).copy_from(&k.row(0));
    c.row_mut(1).copy_from(&(-k.row(0)));
    d[0] = u_max;
    d[1] = u_max;
    for i in 0..n {
        c[(2 + 2 * i, i)] = 1.0;
        c[(3 + 2 * i, i)] = -1.0;
        d[2 + 2 * i] = state_box[i];
        d[3 + 2 * i] = state_box[i];
    }
    Ok(max_output_admissible(&acl, &c, &d, MoasSettings::default())?.0)
}
