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
//! of `t' (G^N + Gamma K) x` over the region intersected with each region
//! of `X0` is at most `t_0 - t' Gamma k` (1e-9 slack, unit-norm rows).

use super::{design_empc, terminal_set, Empc, EmpcSettings, Terminal};
use crate::mpqp::{max_over, Progress};
use crate::{DesignError, Model, Result};
use nalgebra::DMatrix;

/// The infinite-horizon controller and how it was reached.
#[derive(Debug, Clone)]
pub struct Itoc {
    /// The finite-horizon controller at the horizon that sufficed (or the last tried).
    pub empc: Empc,
    /// Per horizon tried: (N, regions, regions whose `x_N` can leave `O_inf`).
    pub tried: Vec<(usize, usize, usize)>,
    /// `None` when every region passed; else why the result is partial.
    pub partial: Option<String>,
}

impl Itoc {
    /// The horizon that sufficed (the last tried if partial).
    pub fn horizon(&self) -> usize {
        self.empc.settings().horizon
    }
}

/// Regions of `e` whose optimal `x_N` can leave `o_inf` (`T x <= t`) from
/// a state of `x0` (the union of its regions).
fn escaping(model: &dyn Model, e: &Empc, o_inf: &crate::geometry::Polytope, x0: &Empc) -> Result<usize> {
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
    let mut count = 0;
    for r in &e.solution().regions {
        let lin = &gn + &gamma * &r.k_th;
        let off = &gamma * &r.k_0;
        let leaves = x0.solution().regions.iter().any(|q| {
            (0..o_inf.rows()).any(|i| {
                let t = o_inf.a().row(i);
                let c: Vec<f64> = (t * &lin).iter().copied().collect();
                let bound = o_inf.b()[i] - (t * &off)[0];
                max_over(&[&r.polytope, &q.polytope], &c, r.centre.as_slice()).is_some_and(|v| !(v <= bound + 1e-9))
            })
        });
        count += usize::from(leaves);
    }
    Ok(count)
}

/// Grows the horizon from `settings.horizon` = `N0` (terminal constraint
/// none) up to `max_horizon` until from every state of `X0` (module note)
/// the optimal `x_N` stays in `O_inf`; a bound reached gives the last
/// controller marked partial.
pub fn design_itoc(model: &dyn Model, settings: &EmpcSettings, max_horizon: usize, progress: &mut dyn FnMut(&Progress)) -> Result<Itoc> {
    if settings.horizon == 0 || max_horizon < settings.horizon {
        return Err(DesignError::Invalid { name: "max_horizon", reason: format!("must be at least the starting horizon {}", settings.horizon) });
    }
    let (g, h) = model.discretize()?;
    let o_inf = terminal_set(&g, &h, &settings.q, &DMatrix::from_element(1, 1, settings.r), model.params().u_max, &settings.state_box)?;
    let x0 = design_empc(model, &EmpcSettings { terminal: Terminal::LqrInvariant, ..settings.clone() }, progress)?;
    let mut tried = Vec::new();
    let mut s = EmpcSettings { terminal: Terminal::None, ..settings.clone() };
    loop {
        let e = design_empc(model, &s, progress)?;
        if let Some(why) = &e.solution().report.partial {
            return Ok(Itoc { empc: e.clone(), tried, partial: Some(format!("the mpQP at N = {} is partial: {why}", s.horizon)) });
        }
        let bad = escaping(model, &e, &o_inf, &x0)?;
        tried.push((s.horizon, e.solution().regions.len(), bad));
        if bad == 0 {
            return Ok(Itoc { empc: e, tried, partial: None });
        }
        if s.horizon >= max_horizon {
            return Ok(Itoc { empc: e, tried, partial: Some(format!("{bad} regions still leave O_inf at max_horizon = {max_horizon}")) });
        }
        s.horizon += 1;
    }
}
