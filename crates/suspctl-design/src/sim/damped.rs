//! The plant with a damper that is not ideal: a valve's force map behind
//! its lag and dead time, or the MR damper's hysteresis, integrated by
//! fixed-step RK4 between road samples (the ideal damper keeps the exact
//! discretisation of `sim`).

use crate::damper::spencer::SpencerState;
use crate::damper::{DamperModel, MrDamper, ValveDamper};
use crate::{Model, RoadInput};
use nalgebra::DVector;
use std::collections::VecDeque;
use suspctl_core::ValveMap;

/// A non-ideal damper while it runs, with the car's matrices.
pub(super) struct Damped<'m> {
    model: &'m dyn Model,
    kind: Kind<'m>,
    /// The map the ECU inverts (a valve's own, the MR damper's ECU map), read once.
    map: ValveMap<'m, f64>,
    a: nalgebra::DMatrix<f64>,
    b: DVector<f64>,
    e: Option<(RoadInput, DVector<f64>)>,
    cd: Vec<f64>,
    cv: Vec<f64>,
    /// The acting current, A (a valve).
    acting: f64,
    /// Commands on their way through the dead time, A, one per road sub-sample.
    queue: VecDeque<f64>,
    /// The MR damper's internal state.
    mr: SpencerState,
}

enum Kind<'m> {
    Valve(&'m ValveDamper),
    Mr(&'m MrDamper),
}

impl<'m> Damped<'m> {
    /// The running damper of `model`'s car, starting soft (as the ideal
    /// damper starts at `f_min`); `None` for the ideal damper.
    pub(super) fn new(model: &'m dyn Model) -> Option<Self> {
        let kind = match model.damper() {
            DamperModel::Ideal => return None,
            DamperModel::Valve(v) => Kind::Valve(v),
            DamperModel::Mr(m) => Kind::Mr(m),
        };
        let (cd, cv) = model.deflection_rows();
        let map = model.damper().ecu_map()?.map();
        let soft = map.softest();
        let dead = match kind {
            Kind::Valve(v) => v.dead_time(),
            Kind::Mr(_) => 0,
        };
        Some(Self {
            model,
            kind,
            map,
            a: model.a(),
            b: model.b().column(0).into_owned(),
            e: model.road_input().map(|e| {
                let col = e.e().column(0).into_owned();
                (e, col)
            }),
            cd: cd.iter().copied().collect(),
            cv: cv.iter().copied().collect(),
            acting: soft,
            queue: std::iter::repeat_n(soft, dead).collect(),
            mr: SpencerState::default(),
        })
    }

    /// The current (A) an ECU commands for damper force `fd` (N, the force
    /// the damper resists with) at rod rate `v` (m/s): the damper's map inverted.
    pub(super) fn current_for(&self, fd: f64, v: f64) -> f64 {
        self.map
            .current(fd, v, suspctl_core::Damper::<f64>::DEFAULT_RATE_TOLERANCE)
    }

    /// The current (A) that realises coefficient `f` (N s/m) at rod rate
    /// `v` (m/s): the force `f v` inverted at `v`, as the ECU of a
    /// coefficient law does; where the rate is too small to invert, at the
    /// map's smallest positive velocity (a coefficient still names a setting).
    pub(super) fn current_for_coefficient(&self, f: f64, v: f64) -> f64 {
        let tol = suspctl_core::Damper::<f64>::DEFAULT_RATE_TOLERANCE;
        let v = if v.abs() > tol {
            v
        } else {
            self.map
                .velocities()
                .iter()
                .copied()
                .find(|&u| u > tol)
                .unwrap_or(1.0)
        };
        self.current_for(f * v, v)
    }

    /// The suspension force on the body (N: spring, damper and end stops) at `x` now.
    pub(super) fn force_now(&self, x: &DVector<f64>) -> f64 {
        self.force(x.as_slice(), self.acting, &self.mr).0
    }

    /// The force on the body at state `x` with acting current `i` (a valve)
    /// or MR state `s` commanded at voltage `volts`: `(force N, MR rates)`.
    fn force_at(&self, x: &[f64], i: f64, s: &SpencerState, volts: f64) -> (f64, SpencerState) {
        let dot = |r: &[f64]| r.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        let (d, v) = (dot(&self.cd), dot(&self.cv));
        let p = self.model.params();
        let (fd, rates) = match self.kind {
            Kind::Valve(_) => (self.map.force(v, i), SpencerState::default()),
            Kind::Mr(m) => {
                let (rates, f) = m.mr.rates(s, d, v, volts);
                // The preload at rest is carried by the static ride height, as a gas spring's is.
                let rest = m.mr.force_scale * m.mr.params.k1 * (0.0 - m.mr.params.x0);
                (f - rest, rates)
            }
        };
        (-p.spring_stiffness * d - fd + p.end_stop_force(d), rates)
    }

    fn force(&self, x: &[f64], i: f64, s: &SpencerState) -> (f64, SpencerState) {
        let volts = match self.kind {
            Kind::Mr(m) => m.voltage_on(i, &self.map),
            Kind::Valve(_) => 0.0,
        };
        self.force_at(x, i, s, volts)
    }

    /// One controller period from `x` with `current` (A) held: the road's
    /// samples of the period (`r`, `sub + 1` of them, m; `None` for a flat
    /// road), each sub-sample integrated by RK4; returns the force at each
    /// sub-sample's start (N) and the state after it.
    fn period(
        &mut self,
        x: &DVector<f64>,
        current: f64,
        r: Option<&[f64]>,
        period: f64,
    ) -> (Vec<f64>, Vec<DVector<f64>>) {
        let sub = r.map_or(1, |r| r.len() - 1);
        let dt = period / sub as f64;
        let (mut forces, mut states) = (Vec::with_capacity(sub), Vec::with_capacity(sub));
        let mut x = x.clone();
        for j in 0..sub {
            // The command that acts in this sub-sample, after the dead time.
            self.queue.push_back(current);
            let command = self.queue.pop_front().unwrap_or(current);
            forces.push(self.force_now(&x));
            let road = r.map(|r| (r[j], r[j + 1]));
            x = self.sub_sample(&x, command, road, dt);
            states.push(x.clone());
        }
        (forces, states)
    }

    /// Period `k` of `plant` from `x` with `current` (A) held, as
    /// [`super::advance`] gives it: the force at the period's start, the
    /// next state, and on a road its sub-samples.
    pub(super) fn advance(
        &mut self,
        plant: &super::Plant<'_>,
        k: usize,
        x: &DVector<f64>,
        current: f64,
    ) -> (f64, DVector<f64>, super::Fine) {
        let r = plant
            .road
            .as_ref()
            .map(|rd| &rd.r[k * rd.sub..=(k + 1) * rd.sub]);
        let (forces, states) = self.period(x, current, r, self.model.params().sample_time);
        let next = states[states.len() - 1].clone();
        (forces[0], next, r.map(|_| (forces, states)))
    }

    /// The road's input `w` at time `t` into a sub-sample of length `dt`
    /// from road `(r0, r1)` (m, linear in between).
    fn road_at(&self, road: Option<(f64, f64)>, t: f64, dt: f64) -> f64 {
        match (road, &self.e) {
            (Some((r0, r1)), Some((RoadInput::Displacement(_), _))) => r0 + (r1 - r0) * t / dt,
            (Some((r0, r1)), Some((RoadInput::Velocity(_), _))) => (r1 - r0) / dt,
            _ => 0.0,
        }
    }

    /// One road sub-sample of `dt` (s) with `command` (A) acting: RK4 steps
    /// of at most the damper's step; a valve's current follows its lag
    /// exactly (`i(t) = c + (i_0 - c) exp(-t / tau)`).
    fn sub_sample(
        &mut self,
        x: &DVector<f64>,
        command: f64,
        road: Option<(f64, f64)>,
        dt: f64,
    ) -> DVector<f64> {
        let (step, tau) = match self.kind {
            Kind::Valve(v) => (v.step(), v.tau()),
            Kind::Mr(m) => (m.step, 0.0),
        };
        let m = (dt / step).ceil().max(1.0) as usize;
        let h = dt / m as f64;
        let i0 = self.acting;
        let current = |t: f64| {
            if tau > 0.0 {
                command + (i0 - command) * (-t / tau).exp()
            } else {
                command
            }
        };
        let n = x.len();
        // The state with the MR damper's three appended.
        let mut s = DVector::from_fn(n + 3, |k, _| if k < n { x[k] } else { 0.0 });
        s[n] = self.mr.z;
        s[n + 1] = self.mr.y;
        s[n + 2] = self.mr.u;
        let rates = |t: f64, s: &DVector<f64>| {
            let mr = SpencerState {
                z: s[n],
                y: s[n + 1],
                u: s[n + 2],
            };
            let xs = &s.as_slice()[..n];
            let (u, dmr) = self.force(xs, current(t), &mr);
            let mut dx = &self.a * s.rows(0, n) + &self.b * u;
            if let Some((_, e)) = &self.e {
                dx += e * self.road_at(road, t, dt);
            }
            DVector::from_fn(n + 3, |k, _| match k {
                k if k < n => dx[k],
                k if k == n => dmr.z,
                k if k == n + 1 => dmr.y,
                _ => dmr.u,
            })
        };
        for k in 0..m {
            let t = k as f64 * h;
            let k1 = rates(t, &s);
            let k2 = rates(t + h / 2.0, &(&s + &k1 * (h / 2.0)));
            let k3 = rates(t + h / 2.0, &(&s + &k2 * (h / 2.0)));
            let k4 = rates(t + h, &(&s + &k3 * h));
            s += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        self.acting = current(dt);
        self.mr = SpencerState {
            z: s[n],
            y: s[n + 1],
            u: s[n + 2],
        };
        s.rows(0, n).into_owned()
    }
}
