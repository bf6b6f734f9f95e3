//! Closed-loop simulation of a model under any control law, or under the
//! on-line controller of a table (the exact code a firmware runs).

use crate::laws::{Action, ControlLaw};
use crate::{check, DesignError, Model, Result};
use nalgebra::{DMatrix, DVector};
use suspctl_core::Mode;

/// A simulated trajectory over `steps` samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Sample times, s (`steps + 1`).
    pub t: Vec<f64>,
    /// States at the sample times (`steps + 1` rows of n).
    pub x: Vec<Vec<f64>>,
    /// The law's target force per sample, N (for coefficient laws: the force
    /// that coefficient gives at the sample start).
    pub u_target: Vec<f64>,
    /// Force applied at the start of each sample, N (semiactive: spring plus damper).
    pub u_applied: Vec<f64>,
    /// Damping coefficient per sample, N s/m; `None` in active mode.
    pub f: Option<Vec<f64>>,
    /// Region per sample, 1-based; `suspctl_core::OUTSIDE` (0) outside every
    /// region, in a table's fail-safe, and for laws without regions.
    pub region: Vec<usize>,
}

impl Trajectory {
    /// Validates the inputs every simulation shares and returns the empty record.
    fn begin(model: &dyn Model, x0: &[f64], steps: usize, mode: Mode) -> Result<Self> {
        let n = model.order();
        model.params().validate()?;
        if x0.len() != n {
            return Err(DesignError::Shape { name: "x0", expected: format!("{n} states"), found: (x0.len(), 1) });
        }
        check::finite("x0", &DMatrix::from_column_slice(n, 1, x0))?;
        if steps == 0 || steps > 10_000_000 {
            return Err(DesignError::Invalid { name: "steps", reason: format!("must be in 1..=10000000, got {steps}") });
        }
        Ok(Self {
            t: (0..=steps).map(|k| k as f64 * model.params().sample_time).collect(),
            x: vec![x0.to_vec()],
            u_target: Vec::with_capacity(steps),
            u_applied: Vec::with_capacity(steps),
            f: (mode != Mode::Active).then(|| Vec::with_capacity(steps)),
            region: Vec::with_capacity(steps),
        })
    }

    /// Appends sample `k`; a non-finite next state is divergence.
    fn record(&mut self, k: usize, target: f64, applied: f64, region: usize, x: &DVector<f64>) -> Result<()> {
        if !x.iter().all(|v| v.is_finite()) {
            return Err(DesignError::NoConvergence(format!("simulation diverged at step {k}")));
        }
        self.u_target.push(target);
        self.u_applied.push(applied);
        self.region.push(region);
        self.x.push(x.as_slice().to_vec());
        Ok(())
    }
}

/// One sample of the plant: the saturated force `u_sat` (active) or the
/// damper at coefficient `f` (semiactive modes); returns the force applied
/// at the sample start and the next state.
fn advance(model: &dyn Model, g: &DMatrix<f64>, h: &DMatrix<f64>, x: &DVector<f64>, mode: Mode, u_sat: f64, f: Option<f64>) -> Result<(f64, DVector<f64>)> {
    let Some(f) = f.filter(|_| mode.is_semiactive()) else {
        return Ok((u_sat, g * x + h * u_sat));
    };
    let (d, v) = model.deflection(x.as_slice());
    let u = model.params().damper()?.force(f, d, v)?;
    let next = if mode == Mode::Semiactive { (model.passive_a(f) * model.params().sample_time).exp() * x } else { g * x + h * u };
    Ok((u, next))
}

/// Simulates the on-line controller of a table (the exact bytes a firmware
/// runs) on `model`: each sample it measures `y = C x` (the model's `C`,
/// noise-free), steps the controller from a zero estimate, and applies its
/// command. The table's mode decides both what it commands and how the
/// plant realises it.
pub fn simulate_table(model: &dyn Model, ctl: &suspctl_core::Controller<'_, f64>, x0: &[f64], steps: usize) -> Result<Trajectory> {
    if ctl.header().n != model.order() {
        return Err(DesignError::Invalid { name: "table", reason: format!("made for {} states, the model has {}", ctl.header().n, model.order()) });
    }
    let mode = ctl.header().mode;
    let mut tr = Trajectory::begin(model, x0, steps, mode)?;
    let (g, h) = model.discretize()?;
    let c = model.c();
    let mut x = DVector::from_column_slice(x0);
    let mut st = suspctl_core::State::<f64>::default();
    for k in 0..steps {
        let y = &c * &x;
        let cmd = ctl.step(&mut st, [y[0], y[1]]);
        if let Some(fs) = tr.f.as_mut() {
            fs.push(cmd.f);
        }
        let (u, next) = advance(model, &g, &h, &x, mode, cmd.u_target, Some(cmd.f))?;
        x = next;
        tr.record(k, cmd.u_target, u, cmd.region, &x)?;
    }
    Ok(tr)
}

/// Simulates `law` on `model` from `x0` for `steps` samples of the model's
/// period; `mode` (default [`Mode::Semiactive`]) decides how the plant
/// realises the law's demand.
pub fn simulate(model: &dyn Model, law: &dyn ControlLaw, x0: &[f64], steps: usize, mode: Mode) -> Result<Trajectory> {
    let p = *model.params();
    let mut tr = Trajectory::begin(model, x0, steps, mode)?;
    let damper = p.damper()?;
    let (g, h) = model.discretize()?;
    let mut x = DVector::from_column_slice(x0);
    for k in 0..steps {
        let demand = law.demand(x.as_slice())?;
        let (d, v) = model.deflection(x.as_slice());
        let target = match demand.action {
            Action::Force(u) => u,
            Action::Coefficient(f) => {
                if !(p.f_min..=p.f_max).contains(&f) {
                    return Err(DesignError::Invalid {
                        name: "f (passive law)",
                        reason: format!("{f} N s/m is outside [f_min, f_max] = [{}, {}]", p.f_min, p.f_max),
                    });
                }
                damper.force(f, d, v)?
            }
        };
        if !target.is_finite() {
            return Err(DesignError::NoConvergence(format!(
                "simulation diverged at step {k}: the law returned a non-finite force"
            )));
        }
        let u_sat = target.clamp(-p.u_max, p.u_max);
        let f = match (mode, demand.action) {
            (Mode::Active, _) => None,
            (_, Action::Coefficient(f)) => Some(f),
            (_, Action::Force(_)) => Some(damper.coefficient(u_sat, d, v)?),
        };
        if let (Some(fs), Some(f)) = (tr.f.as_mut(), f) {
            fs.push(f);
        }
        let (u_applied, x_next) = advance(model, &g, &h, &x, mode, u_sat, f)?;
        x = x_next;
        tr.record(k, target, u_applied, demand.region, &x)?;
    }
    Ok(tr)
}
