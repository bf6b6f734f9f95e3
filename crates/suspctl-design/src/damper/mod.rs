//! The dampers a car can carry: the paper's ideal one, a valve damper with
//! a measured force map and a lag, and (as a plant only) an MR damper.
//!
//! Every damper takes the command an ECU gives: the ideal damper a
//! coefficient `f` (N s/m), a valve a current (A). [`DamperModel::realise`] is
//! the damper rule for each: the command that gives a target force.

pub mod spencer;

use crate::export::ValveGrid;
use crate::{DesignError, Result};
use std::sync::Arc;
use suspctl_core::{Error as CoreError, Input, ValveMap};

/// The damper a car carries.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum DamperModel {
    /// The paper's: its coefficient changes the instant it is commanded,
    /// anywhere in `[f_min, f_max]`, and its force is exactly `f v`.
    #[default]
    Ideal,
    /// A valve damper ([`ValveDamper`]).
    Valve(Arc<ValveDamper>),
    /// An MR damper ([`MrDamper`]): a plant only, the damper no design assumes.
    Mr(Arc<MrDamper>),
}

/// A damper's options as a caller gives them; each `None` takes its
/// default: the paper's `[f_min, f_max]` ([`crate::Params::default`]),
/// [`ValveDamper::DEFAULT_TAU`], no dead time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DamperOptions {
    /// Smallest low-velocity damping, N s/m.
    pub f_min: Option<f64>,
    /// Largest low-velocity damping, N s/m.
    pub f_max: Option<f64>,
    /// The valve's time constant, s.
    pub tau: Option<f64>,
    /// The valve's dead time, whole road sub-samples.
    pub dead_time: Option<usize>,
}

impl DamperOptions {
    /// The time constant, s.
    pub fn tau(&self) -> f64 {
        self.tau.unwrap_or(ValveDamper::DEFAULT_TAU)
    }
    /// The dead time, road sub-samples.
    pub fn dead_time(&self) -> usize {
        self.dead_time.unwrap_or(0)
    }
    /// The damping range `(f_min, f_max)`, N s/m.
    pub fn range(&self) -> (f64, f64) {
        let p = crate::Params::default();
        (self.f_min.unwrap_or(p.f_min), self.f_max.unwrap_or(p.f_max))
    }
    /// The shipped map ([`ValveDamper::cdc`]) with these options.
    pub fn cdc(&self) -> Result<ValveDamper> {
        let (lo, hi) = self.range();
        ValveDamper::cdc(lo, hi, self.tau())?.with_lag(self.tau(), self.dead_time())
    }
    /// The linear map ([`ValveDamper::linear`]) with these options.
    pub fn linear(&self) -> Result<ValveDamper> {
        let (lo, hi) = self.range();
        ValveDamper::linear(lo, hi, self.tau())?.with_lag(self.tau(), self.dead_time())
    }
    /// The MR damper scaled to these options' range behind `ecu` (the shipped map by default).
    pub fn mr(&self, ecu: Option<ValveDamper>) -> Result<MrDamper> {
        let (lo, hi) = self.range();
        let ecu = match ecu {
            Some(e) => e,
            None => self.cdc()?,
        };
        MrDamper::for_car(lo, hi, ecu)
    }
}

/// The Spencer et al. MR damper ([`spencer::SpencerMr`]) behind an ECU that
/// believes in a valve map: the ECU inverts `ecu` to a current as for a
/// valve, and the coil driver maps that current's place in `ecu`'s range
/// linearly to a voltage, the softest current to 0 V and the hardest to
/// `voltage_max`. The model's own voltage filter is its lag.
#[derive(Debug, Clone, PartialEq)]
pub struct MrDamper {
    /// The damper.
    pub mr: spencer::SpencerMr,
    /// The map the ECU inverts and whose current range the driver spans.
    pub ecu: ValveDamper,
    /// The simulator's largest RK4 step, s ([`MR_STEP`] by default).
    pub step: f64,
}

impl MrDamper {
    /// The paper's MR damper scaled to a car's `[f_min, f_max]` (N s/m,
    /// [`spencer::SpencerMr::for_car`]) behind `ecu`.
    pub fn for_car(f_min: f64, f_max: f64, ecu: ValveDamper) -> Result<Self> {
        Ok(Self {
            mr: spencer::SpencerMr::for_car(f_min, f_max)?,
            ecu,
            step: MR_STEP,
        })
    }
    /// The coil voltage (V) the driver gives for `current` (A).
    pub fn voltage(&self, current: f64) -> f64 {
        self.voltage_on(current, &self.ecu.map())
    }
    /// [`MrDamper::voltage`] with `ecu`'s map already read (the simulator's steps).
    pub fn voltage_on(&self, current: f64, map: &ValveMap<'_, f64>) -> f64 {
        let (soft, hard) = (map.softest(), map.hardest());
        (self.mr.voltage_max * (current - soft) / (hard - soft)).clamp(0.0, self.mr.voltage_max)
    }
}

impl DamperModel {
    /// The map an ECU inverts to command this damper (a valve's own; an MR
    /// damper's `ecu`); `None` for the ideal damper, commanded by coefficient.
    pub fn ecu_map(&self) -> Option<&ValveDamper> {
        match self {
            DamperModel::Ideal => None,
            DamperModel::Valve(v) => Some(v),
            DamperModel::Mr(m) => Some(&m.ecu),
        }
    }
    /// The valve damper, if this is one (not an MR damper's ECU map).
    pub fn valve_only(&self) -> Option<&ValveDamper> {
        match self {
            DamperModel::Valve(v) => Some(v),
            _ => None,
        }
    }
    /// The valve damper, or an error saying that `what` needs one.
    pub fn require_valve(&self, what: &str) -> Result<&ValveDamper> {
        self.valve_only().ok_or_else(|| DesignError::Invalid {
            name: "damper",
            reason: format!(
                "{what} needs a valve damper, this is the {} one",
                self.name()
            ),
        })
    }
    /// Its name in reports: `ideal`, `valve` or `mr`.
    pub fn name(&self) -> &'static str {
        match self {
            DamperModel::Ideal => "ideal",
            DamperModel::Valve(_) => "valve",
            DamperModel::Mr(_) => "mr",
        }
    }
}

/// A valve damper: a static force map `F(v, i)` (see [`ValveMap`]), a
/// first-order lag of time constant `tau` between the commanded and the
/// acting current, a dead time of whole road sub-samples before a command
/// starts to act, and the fail-safe current.
///
/// The lag acts on the current (the valve's setting): the valve's spool or
/// field follows its coil current with the electrical and hydraulic time
/// constant, while the force follows the rod velocity through the orifice
/// at once; a lag on the force would delay the passive response too.
#[derive(Debug, Clone, PartialEq)]
pub struct ValveDamper {
    grid: ValveGrid,
    tau: f64,
    dead_time: usize,
    step: f64,
}

/// The rod speed at which the shipped map ([`ValveDamper::cdc`]) turns digressive, m/s.
pub const CDC_KNEE: f64 = 0.5;
/// The shipped map's current range `(hardest, softest)`, A.
pub const CDC_CURRENTS: (f64, f64) = (0.2, 1.6);

/// Largest integration step of a valve damper's plant by default, s: a
/// small fraction of the wheel hop's period and of the fastest mode a
/// hard damper gives the wheel.
pub const VALVE_STEP: f64 = 2.5e-4;
/// Largest integration step of the MR damper's plant by default, s: below
/// the inverse rate constant of its hysteretic state at a road's rod rates.
pub const MR_STEP: f64 = 2.0e-5;

impl ValveDamper {
    /// Default time constant of the valve's lag, s: a production valve's
    /// (`ARCHITECTURE.md`'s dampers section gives the sources).
    pub const DEFAULT_TAU: f64 = 0.010;
    /// Largest dead time, road sub-samples.
    pub const MAX_DEAD_TIME: usize = 1000;

    /// A valve damper from its map's grid: `velocities` (m/s, strictly
    /// increasing, both signs), `currents` (A, strictly increasing),
    /// `forces` (N, a row per velocity: `forces[r][c] = F(v_r, i_c)`), the
    /// `fail_safe` current (A), the lag's `tau` (s, >= 0; 0 is no lag) and
    /// the `dead_time` (whole road sub-samples). A bad map is refused
    /// naming its row and column.
    pub fn new(
        velocities: Vec<f64>,
        currents: Vec<f64>,
        forces: &[Vec<f64>],
        fail_safe: f64,
        tau: f64,
        dead_time: usize,
    ) -> Result<Self> {
        let nc = currents.len();
        if forces.len() != velocities.len() {
            return Err(DesignError::Shape {
                name: "valve map forces",
                expected: format!("a row per velocity ({})", velocities.len()),
                found: (forces.len(), forces.first().map_or(0, Vec::len)),
            });
        }
        if let Some(r) = forces.iter().position(|row| row.len() != nc) {
            return Err(DesignError::Invalid {
                name: "valve map forces",
                reason: format!(
                    "row {r} has {} forces, expected one per current ({nc})",
                    forces[r].len()
                ),
            });
        }
        if dead_time > Self::MAX_DEAD_TIME {
            return Err(DesignError::Invalid {
                name: "dead_time",
                reason: format!(
                    "at most {} road sub-samples, got {dead_time}",
                    Self::MAX_DEAD_TIME
                ),
            });
        }
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(DesignError::Invalid {
                name: "tau",
                reason: format!("the valve's time constant must be finite and >= 0 s, got {tau}"),
            });
        }
        let forces = forces.concat();
        named_check(&velocities, &currents, &forces, fail_safe)?;
        Ok(Self {
            grid: ValveGrid::new(velocities, currents, forces, fail_safe)?,
            tau,
            dead_time,
            step: VALVE_STEP,
        })
    }

    /// The map as the core reads it.
    pub fn map(&self) -> ValveMap<'_, f64> {
        self.grid.map()
    }

    /// The map as a table holds it.
    pub fn grid(&self) -> &ValveGrid {
        &self.grid
    }

    /// The lag's time constant, s.
    pub fn tau(&self) -> f64 {
        self.tau
    }
    /// The simulator's largest RK4 step with this damper, s.
    pub fn step(&self) -> f64 {
        self.step
    }
    /// The same damper simulated with RK4 steps of at most `step` (s, > 0).
    pub fn with_step(&self, step: f64) -> Result<Self> {
        if !(step.is_finite() && step > 0.0) {
            return Err(DesignError::Invalid {
                name: "step",
                reason: format!("must be finite and > 0 s, got {step}"),
            });
        }
        Ok(Self {
            step,
            ..self.clone()
        })
    }
    /// The dead time, whole road sub-samples.
    pub fn dead_time(&self) -> usize {
        self.dead_time
    }
    /// The map's rows (a row of forces per velocity), N.
    pub fn rows(&self) -> Vec<Vec<f64>> {
        let map = self.map();
        map.forces()
            .chunks(map.currents().len())
            .map(<[f64]>::to_vec)
            .collect()
    }
    /// The same damper with another lag and dead time.
    pub fn with_lag(&self, tau: f64, dead_time: usize) -> Result<Self> {
        let map = self.map();
        Self::new(
            map.velocities().to_vec(),
            map.currents().to_vec(),
            &self.rows(),
            map.fail_safe(),
            tau,
            dead_time,
        )
    }

    /// A map linear in the velocity, `F = c(i) v` with `c` from `f_min`
    /// (N s/m) at 0 A to `f_max` at 1 A: the ideal damper behind a valve's
    /// lag (`tau`, s), for studying the lag alone.
    pub fn linear(f_min: f64, f_max: f64, tau: f64) -> Result<Self> {
        let row = |v: f64| vec![f_min * v, f_max * v];
        Self::new(
            vec![-1.0, 0.0, 1.0],
            vec![0.0, 1.0],
            &[row(-1.0), row(0.0), row(1.0)],
            1.0,
            tau,
            0,
        )
    }

    /// The shipped map: a CDC-type valve, hard at low current, digressive
    /// and asymmetric, whose odd part is `c(i) v` up to the knee, `c`
    /// spanning `[f_min, f_max]` (N s/m: the paper's range keeps the figures
    /// comparable), with lag `tau` (s).
    ///
    /// Its shape comes from a passenger-car front damper's passive curve
    /// (Volvo XC90, DYNA4 data; `ARCHITECTURE.md`'s dampers section):
    /// rebound is stiffer than compression by that curve's ratio at its
    /// lowest velocity, and beyond the knee [`CDC_KNEE`] each side's slope
    /// falls to that curve's between its first two points (compression
    /// blowing off). The knee sits above nearly all the rod speeds of a
    /// class C road at highway speed, so a ride there meets the paper's
    /// damper. The valve scales the shape from `f_max` at its lowest
    /// current down to `f_min` at its highest, geometrically over eight
    /// currents. Fail-safe: the hardest current (the ideal damper's
    /// fail-safe is `f_max` too).
    pub fn cdc(f_min: f64, f_max: f64, tau: f64) -> Result<Self> {
        // (velocity m/s, rebound force N, compression force N) of the passive curve.
        const CURVE: [(f64, f64, f64); 2] = [(0.132, 902.0, 557.0), (0.528, 2178.0, 744.0)];
        let ((v0, r0, c0), (v1, r1, c1)) = (CURVE[0], CURVE[1]);
        // Each side's low-velocity slope over their mean, and its slope past the knee over its own.
        let (kr, kc) = (2.0 * r0 / (r0 + c0), 2.0 * c0 / (r0 + c0));
        let (pr, pc) = (
            (r1 - r0) / (v1 - v0) / (r0 / v0),
            (c1 - c0) / (v1 - v0) / (c0 / v0),
        );
        let shape = |v: f64| {
            let (k, p) = if v >= 0.0 { (kr, pr) } else { (-kc, pc) };
            let s = v.abs();
            k * (s.min(CDC_KNEE) + p * (s - CDC_KNEE).max(0.0))
        };
        let (lo, hi) = CDC_CURRENTS;
        let currents: Vec<f64> = (0..8)
            .map(|j| lo + (hi - lo) * f64::from(j) / 7.0)
            .collect();
        let coefficient = |i: f64| f_max * (f_min / f_max).powf((i - lo) / (hi - lo));
        let top = 3.0 * CDC_KNEE;
        let velocities = vec![-top, -CDC_KNEE, 0.0, CDC_KNEE, top];
        let rows: Vec<Vec<f64>> = velocities
            .iter()
            .map(|&v| {
                currents
                    .iter()
                    .map(|&i| coefficient(i) * shape(v))
                    .collect()
            })
            .collect();
        Self::new(velocities, currents, &rows, lo, tau, 0)
    }

    /// A valve damper from CSV text: a header naming the columns with
    /// their units, `velocity (m/s)`, `current (A)`, `force (N)`, then one
    /// row per grid point in any order, every (velocity, current) pair of
    /// the grid once.
    pub fn from_csv(text: &str, fail_safe: f64, tau: f64, dead_time: usize) -> Result<Self> {
        let (velocities, currents, rows) = grid_from_csv(text)?;
        Self::new(velocities, currents, &rows, fail_safe, tau, dead_time)
    }
}

/// The core's one check of a map, naming the row and column of a bad force.
fn named_check(velocities: &[f64], currents: &[f64], forces: &[f64], fail_safe: f64) -> Result<()> {
    let nc = currents.len();
    let named = |e: CoreError| match e {
        CoreError::Entry(Input::ValveForces, k, why) => DesignError::Invalid {
            name: "valve map forces",
            reason: format!(
                "row {} (v = {} m/s), column {} (i = {} A) {}",
                k / nc,
                velocities[k / nc],
                k % nc,
                currents[k % nc],
                why.reason()
            ),
        },
        CoreError::Entry(input, k, why) => DesignError::Invalid {
            name: input.name(),
            reason: format!("entry {k} {}", why.reason()),
        },
        e => DesignError::Invalid {
            name: "valve map",
            reason: e.to_string(),
        },
    };
    ValveMap::new(velocities, currents, forces, fail_safe).map_err(named)?;
    Ok(())
}

/// The header a map's CSV must have, in this order.
pub const CSV_HEADER: [&str; 3] = ["velocity (m/s)", "current (A)", "force (N)"];

/// A map's grid: velocities (m/s), currents (A), a row of forces (N) per velocity.
type Grid = (Vec<f64>, Vec<f64>, Vec<Vec<f64>>);

/// A map's grid from CSV text (see [`ValveDamper::from_csv`]); errors name the line.
fn grid_from_csv(text: &str) -> Result<Grid> {
    let bad = |reason: String| DesignError::Invalid {
        name: "valve map CSV",
        reason,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
    if header.iter().collect::<Vec<_>>() != CSV_HEADER {
        return Err(bad(format!(
            "the header must be {CSV_HEADER:?} (units in brackets), got {:?}",
            header.iter().collect::<Vec<_>>()
        )));
    }
    let mut points = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let line = k + 2;
        let record = record.map_err(|e| bad(format!("line {line}: {e}")))?;
        let value = |j: usize| -> Result<f64> {
            match record[j].parse::<f64>() {
                // A NaN force is the map check's to name; an axis value must be a number.
                Ok(x) if x.is_finite() || j == 2 => Ok(x),
                _ => Err(bad(format!(
                    "line {line}: {} {:?} is not a finite number",
                    CSV_HEADER[j], &record[j]
                ))),
            }
        };
        points.push((value(0)?, value(1)?, value(2)?, line));
    }
    let axis = |j: usize| {
        let mut a: Vec<f64> = points
            .iter()
            .map(|p| if j == 0 { p.0 } else { p.1 })
            .collect();
        a.sort_by(f64::total_cmp);
        a.dedup();
        a
    };
    let (velocities, currents) = (axis(0), axis(1));
    let mut rows = vec![vec![f64::NAN; currents.len()]; velocities.len()];
    let mut seen = vec![vec![false; currents.len()]; velocities.len()];
    for &(v, i, f, line) in &points {
        let (r, c) = (
            velocities.partition_point(|&a| a < v),
            currents.partition_point(|&a| a < i),
        );
        if std::mem::replace(&mut seen[r][c], true) {
            return Err(bad(format!(
                "line {line}: the point v = {v} m/s, i = {i} A is given twice"
            )));
        }
        rows[r][c] = f;
    }
    for (r, row) in seen.iter().enumerate() {
        if let Some(c) = row.iter().position(|s| !s) {
            return Err(bad(format!(
                "the grid has no force at v = {} m/s, i = {} A",
                velocities[r], currents[c]
            )));
        }
    }
    Ok((velocities, currents, rows))
}
