//! The constrained infinite-horizon LQR (ITOC) over a set `X0` of initial
//! states: the finite-horizon problem without terminal constraint, with
//! the DARE terminal cost, solved for growing N until on every region
//! (within `X0`) the optimal `x_N` lies in the maximal admissible set
//! `O_inf` of the unconstrained LQR loop. There the LQR law is optimal and
//! feasible for ever, so the finite solution is the infinite-horizon one
//! (Chmielewski & Manousiouthakis 1996; Grieder, Borrelli, Torrisi &
//! Morari 2004).
//!
//! `X0` is the state box intersected with the controllable set, taken as
//! the states that reach `O_inf` within `N0` steps (the feasible set of the
//! `lqr_invariant` problem at the starting horizon `N0`): every such state
//! is controllable, and without a bound on `X0` the states on the edge of
//! the N-step feasible set would never pass (they stay in the box for N
//! steps, not for ever).
//!
//! The check is exact: `x_N = (G^N + Gamma K) x + Gamma k` is affine on a
//! region, so `t' x_N <= t_0` holds on its part in `X0` iff the LP maximum
//! of `t' (G^N + Gamma K) x` over the region intersected with `X0` (an LP
//! over states and the inputs that make them feasible at N0) is at most
//! `t_0 - t' Gamma k` (1e-9 slack, unit-norm rows).

use super::{design_empc, terminal_set, Empc, EmpcSettings, Terminal};
use crate::geometry::Polytope;
use crate::mpqp::{max_each, Mpqp, Progress};
use crate::{DesignError, Model, Result};
use nalgebra::{DMatrix, DVector};

/// How an ITOC design reached its horizon ([`Empc::itoc`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ItocReport {
    /// Per horizon tried: (N, regions, regions whose `x_N` can leave `O_inf`).
    pub tried: Vec<(usize, usize, usize)>,
    /// `None` when every region passed; else why the result is partial.
    pub partial: Option<String>,
}

/// Regions of `e` whose optimal `x_N` can leave `o_inf` (`T x <= t`) from
/// a state of `X0`, the feasible set of `x0` (the lqr_invariant mpQP at
/// N0). A row that holds on the whole region needs nothing more; the rest
/// are maximised over the joint set of (x in the region, inputs feasible
/// for `x0` from x), inputs scaled by `u_max` so both parts are O(1): one
/// LP per region and row, with no pairing of regions.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // negated so that a stalled LP (NaN) counts as escaping
fn escaping(model: &dyn Model, e: &Empc, o_inf: &Polytope, x0: &Mpqp, u_max: f64) -> Result<usize> {
    let n = model.order();
    let nn = e.settings().horizon;
    let (g, h) = model.discretize()?;
    let mut gn = DMatrix::identity(n, n);
    let mut gamma = DMatrix::zeros(n, nn);
    for j in (0..nn).rev() {
        // Column j of Gamma is G^(N-1-j) H.
        gamma.set_column(j, &(&gn * &h).column(0));
        gn = &g * &gn;
    }
    let (_, _, _, a, b, b_th) = x0.data();
    let (nz, box_rows) = (a.ncols(), x0.theta().rows());
    let mut ja = DMatrix::zeros(a.nrows() + box_rows, n + nz);
    ja.view_mut((0, 0), (a.nrows(), n)).copy_from(&(-b_th));
    ja.view_mut((0, n), (a.nrows(), nz)).copy_from(&(a * u_max));
    ja.view_mut((a.nrows(), 0), (box_rows, n))
        .copy_from(x0.theta().a());
    let jb = DVector::from_iterator(ja.nrows(), b.iter().chain(x0.theta().b().iter()).copied());
    let joint = Polytope::new(ja, jb)?;
    let mut count = 0;
    for r in &e.solution().regions {
        let lin = &gn + &gamma * &r.k_th;
        let off = &gamma * &r.k_0;
        let rows: Vec<(Vec<f64>, f64)> = (0..o_inf.rows())
            .map(|i| {
                let t = o_inf.a().row(i);
                (
                    (t * &lin).iter().copied().collect(),
                    o_inf.b()[i] - (t * &off)[0],
                )
            })
            .collect();
        let cs: Vec<Vec<f64>> = rows.iter().map(|r| r.0.clone()).collect();
        let alone = max_each(&[&r.polytope], &cs, r.centre.as_slice())
            .unwrap_or_else(|| vec![f64::NEG_INFINITY; cs.len()]);
        let open: Vec<usize> = (0..rows.len())
            .filter(|&i| !(alone[i] <= rows[i].1 + 1e-9))
            .collect();
        if open.is_empty() {
            continue;
        }
        let mut la = DMatrix::zeros(r.polytope.rows(), n + nz);
        la.view_mut((0, 0), (r.polytope.rows(), n))
            .copy_from(r.polytope.a());
        let lifted = Polytope::new(la, r.polytope.b().clone())?;
        let lift = |c: &[f64]| {
            c.iter()
                .copied()
                .chain(std::iter::repeat_n(0.0, nz))
                .collect::<Vec<f64>>()
        };
        let near = lift(r.centre.as_slice());
        let cs: Vec<Vec<f64>> = open.iter().map(|&i| lift(&rows[i].0)).collect();
        if let Some(v) = max_each(&[&lifted, &joint], &cs, &near) {
            count += usize::from(open.iter().zip(&v).any(|(&i, v)| !(*v <= rows[i].1 + 1e-9)));
        }
    }
    Ok(count)
}

/// Grows the horizon from `settings.horizon` = `N0` (terminal constraint
/// none) up to `max_horizon` until from every state of `X0` (module note)
/// the optimal `x_N` stays in `O_inf`: the controller at the horizon that
/// sufficed, with how it got there ([`Empc::itoc`]); a bound reached gives
/// the last controller tried, marked partial ([`Empc::partial`]).
pub fn design_itoc(
    model: &dyn Model,
    settings: &EmpcSettings,
    max_horizon: usize,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Empc> {
    if settings.horizon == 0 || max_horizon < settings.horizon {
        return Err(DesignError::Invalid {
            name: "max_horizon",
            reason: format!(
                "must be at least the starting horizon N0 = {}",
                settings.horizon
            ),
        });
    }
    super::check_state_box(&settings.state_box, model.order())?;
    let (g, h) = model.discretize()?;
    let o_inf = terminal_set(
        &g,
        &h,
        &settings.lqr(&g, &h)?.k,
        model.params().u_max,
        &settings.state_box,
    )?;
    let x0 = design_empc(
        model,
        &EmpcSettings {
            terminal: Terminal::LqrInvariant,
            ..settings.clone()
        },
        progress,
    )?;
    let mut tried = Vec::new();
    let mut s = EmpcSettings {
        terminal: Terminal::None,
        ..settings.clone()
    };
    loop {
        let e = design_empc(model, &s, progress)?;
        if let Some(why) = &e.solution().report.partial {
            let partial = Some(format!("the mpQP at N = {} is partial: {why}", s.horizon));
            return Ok(e.with_itoc(ItocReport { tried, partial }));
        }
        let bad = escaping(
            model,
            &e,
            &o_inf,
            &x0.condensed().problem,
            model.params().u_max,
        )?;
        tried.push((s.horizon, e.solution().regions.len(), bad));
        if bad == 0 {
            return Ok(e.with_itoc(ItocReport {
                tried,
                partial: None,
            }));
        }
        if s.horizon >= max_horizon {
            let partial = Some(format!(
                "{bad} regions still leave O_inf at max_horizon = {max_horizon}"
            ));
            return Ok(e.with_itoc(ItocReport { tried, partial }));
        }
        s.horizon += 1;
    }
}
