//! Designs for the road: the ride cost of a quarter car in ride coordinates
//! ([`crate::QuarterCar4Ride`]), sampled exactly, and a steady-state Kalman
//! observer whose process noise is the road's velocity (ISO 8608), so a
//! law regulates what a passenger feels and the tyre carries, not the
//! body's height above a fixed datum.
//!
//! Cost (continuous, per second): `a_s^2 + road_holding F_t^2 + travel d^2
//! + force u^2`, with `a_s` the body acceleration (m/s^2, `= u / M_s` in the
//! active model), `F_t` the dynamic tyre load (N), `d` the suspension
//! deflection (m) and `u` the suspension force (N). Its exact sampled form
//! under a held force has a state-force cross term ([`sampled_cost`]).

use super::ClippedLqr;
use crate::control::{dlqr_cross, sampled_cost, sampled_noise, Lqr, C64};
use crate::export::{
    write_sensed_table, Float, LawTables, DEFAULT_ACCELEROMETER_STD, DEFAULT_FORCE_STD,
    DEFAULT_MEASUREMENT_STD,
};
use crate::{check, DesignError, Model, QuarterCar4Ride, Result, RoadInput, Sensor};
use nalgebra::DMatrix;
use suspctl_core::Mode;

/// ISO 8608 road classes `A` to `H`: `G_d(n_0)` (m^3) of each, the
/// geometric mean of its band, `16e-6 * 4^i` (class A is `16e-6`, C `256e-6`).
pub const ISO8608_CLASSES: [(char, f64); 8] = [
    ('A', 16e-6),
    ('B', 64e-6),
    ('C', 256e-6),
    ('D', 1024e-6),
    ('E', 4096e-6),
    ('F', 16384e-6),
    ('G', 65536e-6),
    ('H', 262144e-6),
];
/// ISO 8608 reference spatial frequency `n_0`, cycles/m.
pub const ISO8608_N0: f64 = 0.1;

/// `G_d(n_0)` (m^3) of ISO 8608 class `class` (`'A'` to `'H'`).
pub fn iso8608_gd(class: char) -> Result<f64> {
    ISO8608_CLASSES
        .iter()
        .find(|(c, _)| *c == class)
        .map(|(_, g)| *g)
        .ok_or_else(|| DesignError::Invalid {
            name: "road_class",
            reason: format!("must be one of A to H (ISO 8608), got {class:?}"),
        })
}

/// The road velocity's intensity `q` (two-sided PSD, m^2/s) under a car at
/// `speed` (m/s) on a road of ISO 8608 `G_d(n_0) = gd` (m^3): the
/// displacement PSD `G_d(n_0) (n / n_0)^-2` in time is
/// `G_d n_0^2 v / f^2` per Hz, so the velocity's is the constant
/// `4 pi^2 G_d n_0^2 v` one-sided: white noise of `q = 2 pi^2 G_d n_0^2 v`.
pub fn road_velocity_intensity(gd: f64, speed: f64) -> Result<f64> {
    check::positive("G_d (road roughness, m^3)", gd)?;
    check::positive("speed (m/s)", speed)?;
    Ok(2.0 * core::f64::consts::PI.powi(2) * gd * ISO8608_N0.powi(2) * speed)
}

/// One second-order section `(b2 s^2 + b1 s + b0) / (s^2 + a1 s + w^2)` as
/// `(A, B, C, D)` with states scaled by `w` (`[w q, q']`), so their entries
/// stay of the size of `w`.
fn biquad(
    w: f64,
    a1: f64,
    (b2, b1, b0): (f64, f64, f64),
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, f64) {
    (
        DMatrix::from_row_slice(2, 2, &[0.0, w, -w, -a1]),
        DMatrix::from_column_slice(2, 1, &[0.0, 1.0]),
        DMatrix::from_row_slice(1, 2, &[b0 / w - b2 * w, b1 - b2 * a1]),
        b2,
    )
}

/// Coefficients of [`wk_filter`], `(a, b, c, d, e, g, k)`: the gain
/// `k (s^2 + 2 pi a s + (2 pi)^2 b) / ((s^2 + 2 pi c s + (2 pi)^2 d) (s^2 + 2 pi e s + (2 pi)^2 g))`
/// (a..g in Hz and Hz^2, k in 1/s^2) with the smallest largest relative error against
/// [`ISO2631_WK_TABLE`] over 0.5-80 Hz of any such 4-state fit found (`scripts/fit_wk.py`,
/// 5.5 %, equal ripple at the 23 centres).
pub const WK_FIT: [f64; 7] = [
    5.99818245, 11.2523867, 5.80625428, 25.5743639, 76.8968796, 1033.67401, 40234.5398,
];

/// ISO 2631-1 Wk for design, `(A_w, B_w, C_w)` (4 states, no feedthrough):
/// the rational fit [`WK_FIT`] of the whole weighting, band limits included,
/// to ISO 2631-1:1997 Table 3 (the exact Wk has 8 states, more than a
/// table holds beside the car's 4; a 5-state fit would reach 2.1 %).
pub fn wk_filter() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let tau = 2.0 * core::f64::consts::PI;
    let [a, b, c, d, e, g, k] = WK_FIT;
    // (s^2 + 2 pi a s + .. b) / (s^2 + 2 pi c s + .. d), then k / (s^2 + 2 pi e s + .. g).
    let (a_s, b_s, c_s, d_s) = biquad(tau * d.sqrt(), tau * c, (1.0, tau * a, tau * tau * b));
    let (a_t, b_t, c_t, _) = biquad(tau * g.sqrt(), tau * e, (0.0, 0.0, k));
    let mut a = DMatrix::zeros(4, 4);
    a.view_mut((0, 0), (2, 2)).copy_from(&a_s);
    a.view_mut((2, 2), (2, 2)).copy_from(&a_t);
    a.view_mut((2, 0), (2, 2)).copy_from(&(&b_t * &c_s));
    let mut b = DMatrix::zeros(4, 1);
    b.view_mut((0, 0), (2, 1)).copy_from(&b_s);
    b.view_mut((2, 0), (2, 1)).copy_from(&(&b_t * d_s));
    let mut c = DMatrix::zeros(1, 4);
    c.view_mut((0, 2), (1, 2)).copy_from(&c_t);
    (a, b, c)
}

/// ISO 2631-1:1997 Table 3: Wk (x 1000) at the one-third-octave centres
/// 0.5 to 80 Hz.
pub const ISO2631_WK_TABLE: [(f64, f64); 23] = [
    (0.5, 418.0),
    (0.63, 459.0),
    (0.8, 477.0),
    (1.0, 482.0),
    (1.25, 484.0),
    (1.6, 494.0),
    (2.0, 531.0),
    (2.5, 631.0),
    (3.15, 804.0),
    (4.0, 967.0),
    (5.0, 1039.0),
    (6.3, 1054.0),
    (8.0, 1036.0),
    (10.0, 988.0),
    (12.5, 902.0),
    (16.0, 768.0),
    (20.0, 636.0),
    (25.0, 513.0),
    (31.5, 405.0),
    (40.0, 314.0),
    (50.0, 246.0),
    (63.0, 186.0),
    (80.0, 132.0),
];

/// The largest relative error of [`wk_filter`]'s gain against
/// [`ISO2631_WK_TABLE`] over the centres in `[lo, hi]` Hz, and where (Hz).
pub fn wk_filter_error(lo: f64, hi: f64) -> (f64, f64) {
    let (a, b, c) = wk_filter();
    let mut worst = (0.0, lo);
    for &(f, k) in ISO2631_WK_TABLE
        .iter()
        .filter(|(f, _)| (lo..=hi).contains(f))
    {
        let s = C64::new(0.0, 2.0 * core::f64::consts::PI * f);
        let m = DMatrix::<C64>::from_fn(4, 4, |i, j| if i == j { s } else { C64::new(0.0, 0.0) })
            - a.map(|v| C64::new(v, 0.0));
        let x = m
            .lu()
            .solve(&b.map(|v| C64::new(v, 0.0)))
            .unwrap_or_else(|| DMatrix::zeros(4, 1));
        let gain = (c.map(|v| C64::new(v, 0.0)) * x)[0].norm();
        let err = (gain * 1000.0 / k - 1.0).abs();
        if err > worst.0 {
            worst = (err, f);
        }
    }
    worst
}

/// The model a ride law is designed on: the ride car, with [`wk_filter`]
/// of its body acceleration appended (4 more states, driven by the force
/// alone) when `shaped`, so the cost weighs the acceleration as ISO 2631-1
/// does. The filter states are the controller's own: a table holds them in
/// its observer, and `y` does not see them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RidePlant {
    /// The car in ride coordinates.
    pub car: QuarterCar4Ride,
    /// Whether the Wk filter is appended.
    pub shaped: bool,
}

impl RidePlant {
    /// The comfort output as `(row, feedthrough)`: the Wk-filtered body
    /// acceleration (m/s^2) `= row x + feedthrough u` if shaped, else the
    /// body acceleration `c_1 (A x + B u)`.
    pub fn comfort(&self) -> (DMatrix<f64>, f64) {
        let (a, b) = (self.car.a(), self.car.b());
        let c1 = self.car.c().rows(1, 1).into_owned();
        let (ax, au) = (&c1 * &a, (&c1 * &b)[0]);
        if !self.shaped {
            return (ax, au);
        }
        let (_, _, cw) = wk_filter();
        let mut row = DMatrix::zeros(1, 8);
        row.view_mut((0, 4), (1, 4)).copy_from(&cw);
        (row, 0.0)
    }

    fn widen(&self, m: DMatrix<f64>) -> DMatrix<f64> {
        let n = self.order();
        let mut out = DMatrix::zeros(m.nrows(), n);
        out.view_mut((0, 0), (m.nrows(), 4)).copy_from(&m);
        out
    }
}

impl Model for RidePlant {
    fn params(&self) -> &crate::Params {
        &self.car.params
    }
    fn order(&self) -> usize {
        if self.shaped {
            8
        } else {
            4
        }
    }
    fn a(&self) -> DMatrix<f64> {
        let a4 = self.car.a();
        if !self.shaped {
            return a4;
        }
        let (aw, bw, _) = wk_filter();
        let c1 = self.car.c().rows(1, 1).into_owned();
        let mut a = DMatrix::zeros(8, 8);
        a.view_mut((0, 0), (4, 4)).copy_from(&a4);
        a.view_mut((4, 4), (4, 4)).copy_from(&aw);
        a.view_mut((4, 0), (4, 4)).copy_from(&(&bw * (&c1 * &a4)));
        a
    }
    fn b(&self) -> DMatrix<f64> {
        let b4 = self.car.b();
        if !self.shaped {
            return b4;
        }
        let (_, bw, _) = wk_filter();
        let c1 = self.car.c().rows(1, 1).into_owned();
        let mut b = DMatrix::zeros(8, 1);
        b.view_mut((0, 0), (4, 1)).copy_from(&b4);
        b.view_mut((4, 0), (4, 1))
            .copy_from(&(&bw * (&c1 * &b4)[0]));
        b
    }
    fn c(&self) -> DMatrix<f64> {
        self.widen(self.car.c())
    }
    fn deflection_rows(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let (cd, cv) = self.car.deflection_rows();
        (self.widen(cd), self.widen(cv))
    }
    fn x0(&self) -> Vec<f64> {
        let mut x = self.car.x0();
        x.resize(self.order(), 0.0);
        x
    }
    fn road_input(&self) -> Option<RoadInput> {
        let e = self.car.road_input()?;
        Some(RoadInput::Velocity(
            self.widen(e.e().transpose()).transpose(),
        ))
    }
    fn tyre_load(&self) -> Option<(DMatrix<f64>, f64)> {
        self.car.tyre_load().map(|(l, g)| (self.widen(l), g))
    }
    fn wheel_velocity_row(&self) -> Option<DMatrix<f64>> {
        self.car.wheel_velocity_row().map(|r| self.widen(r))
    }
}

/// Weights of the ride cost against the body acceleration's (1 per (m/s^2)^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RideWeights {
    /// Dynamic tyre load, per N^2.
    pub road_holding: f64,
    /// Suspension travel, per m^2.
    pub travel: f64,
    /// Suspension force, per N^2.
    pub force: f64,
}

impl RideWeights {
    /// Default [`RideWeights::road_holding`]: `1e-5` per N^2, a tyre load
    /// of 316 N weighs as much as 1 m/s^2.
    pub const DEFAULT_ROAD_HOLDING: f64 = 1e-5;
    /// Default [`RideWeights::travel`]: `1e3` per m^2 (32 mm as much as
    /// 1 m/s^2); on class C at 20 m/s it rides as softly as `1e2` with 15 %
    /// less travel.
    pub const DEFAULT_TRAVEL: f64 = 1e3;

    /// Errors naming a weight that is not finite and >= 0, or a `travel`
    /// of 0 (nothing else sees the deflection's drift: the body
    /// acceleration is the force's alone, so the car would sink to its stops).
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("road_holding", self.road_holding),
            ("travel", self.travel),
            ("force", self.force),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(DesignError::Invalid {
                    name,
                    reason: format!("must be finite and >= 0, got {v}"),
                });
            }
        }
        if self.travel == 0.0 {
            return Err(DesignError::Invalid {
                name: "travel",
                reason: "must be > 0: the deflection's drift is weighted by nothing else".into(),
            });
        }
        Ok(())
    }
}

impl Default for RideWeights {
    fn default() -> Self {
        Self {
            road_holding: Self::DEFAULT_ROAD_HOLDING,
            travel: Self::DEFAULT_TRAVEL,
            force: 0.0,
        }
    }
}

/// The exact sampled ride cost `(Q, N, R)` of `weights` on `plant` at its
/// sample time: `sum x' Q x + 2 x' N u + u' R u` equals the integral of the
/// continuous cost over each period with the force held (the comfort term
/// Wk-filtered if the plant is shaped).
pub fn ride_cost(
    plant: &RidePlant,
    weights: &RideWeights,
) -> Result<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    weights.validate()?;
    let (a, b) = (plant.a(), plant.b());
    let n = a.nrows();
    let (tyre, _) = plant.tyre_load().ok_or(DesignError::Invalid {
        name: "model",
        reason: "the ride cost needs a tyre".into(),
    })?;
    let (cd, _) = plant.deflection_rows();
    let (comfort, feed) = plant.comfort();
    // Outputs z = Cz [x; u]: comfort, tyre load, travel, force.
    let mut cz = DMatrix::zeros(4, n + 1);
    cz.view_mut((0, 0), (1, n)).copy_from(&comfort);
    cz[(0, n)] = feed;
    cz.view_mut((1, 0), (1, n)).copy_from(&tyre);
    cz.view_mut((2, 0), (1, n)).copy_from(&cd);
    cz[(3, n)] = 1.0;
    let w = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
        1.0,
        weights.road_holding,
        weights.travel,
        weights.force,
    ]));
    let m_c = cz.transpose() * w * &cz;
    let m_d = sampled_cost(
        &a,
        &b,
        &((&m_c + m_c.transpose()) * 0.5),
        plant.params().sample_time,
    )?;
    Ok((
        m_d.view((0, 0), (n, n)).into_owned(),
        m_d.view((0, n), (n, 1)).into_owned(),
        m_d.view((n, n), (1, 1)).into_owned(),
    ))
}

/// What a ride design is asked for: the cost weights, the road the
/// observer expects, and the sensors' noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RideOptions {
    /// Cost weights (default [`RideWeights::default`]).
    pub weights: RideWeights,
    /// ISO 8608 class of the road, `'A'` to `'H'` (default `'C'`).
    pub road_class: char,
    /// Speed, m/s (default 20).
    pub speed: f64,
    /// Noise std of the measurements `y` (deflection m, body velocity m/s;
    /// default [`DEFAULT_MEASUREMENT_STD`]).
    pub measurement_std: [f64; 2],
    /// Std of the force the observer cannot know (the damper's error), N,
    /// through `H` (default [`DEFAULT_FORCE_STD`]).
    pub force_std: f64,
    /// Accelerometers the observer reads beside `y` (default none: the paper's two sensors).
    pub accelerometers: Accelerometers,
    /// Their noise std, m/s^2 (default [`DEFAULT_ACCELEROMETER_STD`]).
    pub accelerometer_std: f64,
    /// Weigh the body acceleration through ISO 2631-1 Wk ([`wk_filter`],
    /// 4 more states), as comfort is judged (default true).
    pub frequency_weighting: bool,
}

impl Default for RideOptions {
    fn default() -> Self {
        Self {
            weights: RideWeights::default(),
            road_class: 'C',
            speed: 20.0,
            measurement_std: DEFAULT_MEASUREMENT_STD,
            force_std: DEFAULT_FORCE_STD,
            accelerometers: Accelerometers::default(),
            accelerometer_std: DEFAULT_ACCELEROMETER_STD,
            frequency_weighting: true,
        }
    }
}

/// The accelerometers a ride design's observer reads beside the paper's
/// deflection and body velocity (a production car carries both kinds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Accelerometers {
    /// A body accelerometer above the wheel.
    pub body: bool,
    /// A wheel (unsprung mass) accelerometer: it reads the tyre load, which
    /// the paper's two sensors barely see.
    pub wheel: bool,
}

impl Accelerometers {
    /// The accelerometers in a table's sensor names: [`Sensor::PAPER`]'s two,
    /// then `body_acceleration` and `wheel_acceleration`, each at most once.
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self> {
        let names: Vec<&str> = names.iter().map(AsRef::as_ref).collect();
        let paper: Vec<&str> = Sensor::PAPER.iter().map(|s| s.name()).collect();
        let bad = || {
            DesignError::Invalid {
            name: "sensors",
            reason: format!(
                "must be {paper:?} followed by any of 'body_acceleration', 'wheel_acceleration' (each once), got {names:?}"
            ),
        }
        };
        if names.len() < 2 || names[..2] != paper[..] {
            return Err(bad());
        }
        let mut a = Accelerometers::default();
        for name in &names[2..] {
            let slot = match *name {
                "body_acceleration" => &mut a.body,
                "wheel_acceleration" => &mut a.wheel,
                _ => return Err(bad()),
            };
            if *slot {
                return Err(bad());
            }
            *slot = true;
        }
        Ok(a)
    }
}

impl RideOptions {
    /// The sensors of the design's table: [`Sensor::PAPER`], then the accelerometers.
    pub fn sensors(&self) -> Vec<Sensor> {
        let extra = [
            (self.accelerometers.body, Sensor::BodyAcceleration),
            (self.accelerometers.wheel, Sensor::WheelAcceleration),
        ];
        Sensor::PAPER
            .into_iter()
            .chain(extra.into_iter().filter(|(on, _)| *on).map(|(_, s)| s))
            .collect()
    }
}

/// A ride design's observer: the sensors it reads and the road's noise `(W, V)` ([`ride_noise`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RideObserver {
    /// The table's sensors ([`RideOptions::sensors`]).
    pub sensors: Vec<Sensor>,
    /// Process and measurement noise.
    pub noise: Noise,
}

impl RideObserver {
    /// The observer of `options` on `model`.
    pub fn new(model: &dyn Model, options: &RideOptions) -> Result<Self> {
        Ok(Self {
            sensors: options.sensors(),
            noise: ride_noise(model, options)?,
        })
    }

    /// Its steady-state Kalman gain on `model` (n x p).
    pub fn gain(&self, model: &dyn Model) -> Result<DMatrix<f64>> {
        crate::export::sensed_observer_gain(
            model,
            &self.sensors,
            Some(&self.noise.0),
            Some(&self.noise.1),
        )
    }
}

/// The noise covariances `(W, V)` of the ride observer: the road velocity
/// of `options` as process noise (exactly sampled, [`sampled_noise`]) plus
/// `force_std` through `H` (n x n), and the measurements' `measurement_std`
/// and `accelerometer_std` (p x p, diagonal, in [`RideOptions::sensors`]' order).
pub fn ride_noise(
    model: &dyn Model,
    options: &RideOptions,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let Some(RoadInput::Velocity(e)) = model.road_input() else {
        return Err(DesignError::Invalid {
            name: "model",
            reason: "the ride observer needs a model driven by the road velocity (QuarterCar4Ride)"
                .into(),
        });
    };
    let q = road_velocity_intensity(iso8608_gd(options.road_class)?, options.speed)?;
    check::positive("force_std (N)", options.force_std)?;
    for s in options.measurement_std {
        check::positive("measurement_std", s)?;
    }
    check::positive("accelerometer_std (m/s^2)", options.accelerometer_std)?;
    let (_, h) = model.discretize()?;
    let w = sampled_noise(&model.a(), &e, q, model.params().sample_time)?
        + &h * h.transpose() * options.force_std.powi(2);
    let std: Vec<f64> = options
        .sensors()
        .iter()
        .map(|s| match s {
            Sensor::Deflection => options.measurement_std[0],
            Sensor::BodyVelocity => options.measurement_std[1],
            Sensor::BodyAcceleration | Sensor::WheelAcceleration => options.accelerometer_std,
        })
        .collect();
    let v = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        std.len(),
        std.iter().map(|s| s * s),
    ));
    Ok((w, v))
}

/// Clipped LQR for the road (Tseng & Hrovat): the LQR gain of the exact
/// sampled ride cost, `u = -K x` in ride coordinates, saturated, realised by
/// the damper rule, with the road's Kalman observer in its table.
#[derive(Debug, Clone)]
pub struct RideLqr {
    model: RidePlant,
    options: RideOptions,
    lqr: Lqr,
    observer: RideObserver,
    gain: DMatrix<f64>,
    cost: Cost,
}

impl RideLqr {
    /// Designs the law and its observer.
    pub fn design(car: &QuarterCar4Ride, options: &RideOptions) -> Result<Self> {
        let model = RidePlant {
            car: *car,
            shaped: options.frequency_weighting,
        };
        let cost = ride_cost(&model, &options.weights)?;
        let (g, h) = model.discretize()?;
        let lqr = dlqr_cross(&g, &h, &cost.0, &cost.2, &cost.1)?;
        let observer = RideObserver::new(&model, options)?;
        let gain = observer.gain(&model)?;
        Ok(Self {
            model,
            options: *options,
            lqr,
            observer,
            gain,
            cost,
        })
    }

    /// The gain row `K` (1 x n: 4, or 8 with the Wk filter), N per state unit.
    pub fn k(&self) -> &DMatrix<f64> {
        &self.lqr.k
    }

    /// The LQR result (gain, Riccati solution, closed-loop eigenvalues).
    pub fn lqr(&self) -> &Lqr {
        &self.lqr
    }

    /// The sampled cost `(Q, N, R)` the gain minimises.
    pub fn cost(&self) -> &(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        &self.cost
    }

    /// The observer gain `L` (n x p), [`RideObserver::gain`].
    pub fn gain(&self) -> &DMatrix<f64> {
        &self.gain
    }

    /// The observer: its sensors and noise covariances `(W, V)` ([`ride_noise`]).
    pub fn observer(&self) -> &RideObserver {
        &self.observer
    }

    /// The options it was designed with.
    pub fn options(&self) -> &RideOptions {
        &self.options
    }

    /// The model it was designed on (the ride car, with the Wk filter if shaped).
    pub fn model(&self) -> &RidePlant {
        &self.model
    }

    /// The state-feedback law on the ride car's state; a Wk-shaped design
    /// has none (its filter states live in its table's observer).
    pub fn law(&self) -> Result<ClippedLqr> {
        if self.model.shaped {
            return Err(DesignError::Invalid {
                name: "law",
                reason: "a Wk-weighted design feeds back its filter states too: run its table (frequency_weighting = false gives a state-feedback law)".into(),
            });
        }
        ClippedLqr::new(self.lqr.k.clone())
    }

    /// The on-line table: one region without facets (everywhere) holding
    /// `K`, and the road's observer; it reads only `y`, so it runs on
    /// [`crate::QuarterCar4`] as on the ride model.
    pub fn table(&self, mode: Mode, float: Float) -> Result<Vec<u8>> {
        let gains: Vec<f64> = self.lqr.k.iter().copied().collect();
        let law = LawTables::Polytopes {
            starts: &[0, 0],
            facets: &[],
            offsets: &[],
            gains: &gains,
            nested: true,
            symmetric: false,
        };
        write_sensed_table(
            &self.model,
            &self.observer.sensors,
            law,
            &self.gain,
            mode,
            float,
        )
    }
}

/// Half widths of the ride eMPC's parameter box beyond the travel: body
/// velocity (m/s), tyre deflection (m), wheel velocity (m/s); outside it
/// (or outside the feasible set) the table's LQR fallback acts.
pub const RIDE_EMPC_BOX: [f64; 3] = [1.5, 0.03, 4.0];

/// Explicit MPC for the road: the exact sampled ride cost (without the Wk
/// filter: 4 states) over `horizon` periods with the force range and the
/// car's travel `|d| <= Params::travel_limit` as constraints (the end stops
/// kept out of reach), the ride state box [`RIDE_EMPC_BOX`], and the road's
/// Kalman observer ([`ride_noise`]) for its table. Outside its feasible set
/// (a state near the stops, or beyond the box) it falls back to the
/// damper's hardest law `u = -(k_s d + f_max v)`, not the LQR's.
#[derive(Debug, Clone)]
pub struct RideEmpc {
    /// The explicit MPC (its law on the ride state).
    pub empc: super::empc::Empc,
    /// The model it was designed on (unshaped).
    pub plant: RidePlant,
    /// The road's observer for its tables.
    pub observer: RideObserver,
}

impl RideEmpc {
    /// Designs it; `options.frequency_weighting` must be false (the filter's
    /// 4 more parameters are not built for explicit MPC yet), and the car
    /// must have a finite `travel_limit`.
    pub fn design(
        car: &QuarterCar4Ride,
        options: &RideOptions,
        horizon: usize,
        terminal: super::empc::Terminal,
        progress: &mut dyn FnMut(&crate::mpqp::Progress),
    ) -> Result<Self> {
        let d_max = car.params.travel_limit;
        if !d_max.is_finite() {
            return Err(DesignError::Invalid { name: "travel_limit", reason: "the ride eMPC keeps the travel within the car's travel_limit: give the car a finite one (m)".into() });
        }
        let (plant, (q, n, r), observer) = unshaped(car, options, "eMPC")?;
        let settings = super::empc::EmpcSettings {
            horizon,
            q,
            r: r[(0, 0)],
            cross: Some(n),
            terminal,
            state_box: [&[d_max][..], &RIDE_EMPC_BOX[..]].concat(),
            stage: None,
            mpqp: crate::mpqp::Settings::default(),
        };
        let mut empc = super::empc::design_empc(&plant, &settings, progress)?;
        // Outside its feasible set the state is near the stops: the damper's hardest law,
        // u = -(k_s d + f_max v), whose damper rule gives f_max (not the LQR's soft gain).
        let (cd, cv) = plant.deflection_rows();
        let p = car.params;
        empc.set_fallback((cd * p.spring_stiffness + cv * p.f_max).row(0).transpose());
        Ok(Self {
            empc,
            plant,
            observer,
        })
    }
}

/// A sampled ride cost `(Q, N, R)` ([`ride_cost`]).
pub type Cost = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);
/// Observer noise covariances `(W, V)` ([`ride_noise`]).
pub type Noise = (DMatrix<f64>, DMatrix<f64>);

/// The ride design model without the Wk filter (4 states), its sampled
/// cost and the road's observer noise: what OGS, dVSC and eMPC share.
fn unshaped(
    car: &QuarterCar4Ride,
    options: &RideOptions,
    method: &str,
) -> Result<(RidePlant, Cost, RideObserver)> {
    if options.frequency_weighting {
        return Err(DesignError::Invalid {
            name: "frequency_weighting",
            reason: format!("the ride {method} is designed without the Wk filter (its 4 more states are not built for it yet): pass false"),
        });
    }
    let plant = RidePlant {
        car: *car,
        shaped: false,
    };
    let cost = ride_cost(&plant, &options.weights)?;
    Ok((plant, cost, RideObserver::new(&plant, options)?))
}

/// OGS for the road: gains of the family `rho J + (1 - rho) R u^2` (`J` the
/// exact sampled ride cost, `R` its force weight), `rho` from `rho_1` to 1,
/// so the innermost region holds the ride LQR and the outer ones softer
/// gains that stay unsaturated over larger states; each on its exact
/// admissible set (force range, and `|d| <= travel_limit` if finite).
/// Unshaped (4 states), with the road's observer for its table.
#[derive(Debug, Clone)]
pub struct RideOgs {
    /// The OGS design on the ride state.
    pub ogs: super::Ogs,
    /// The model it was designed on (unshaped).
    pub plant: RidePlant,
    /// The road's observer for its tables.
    pub observer: RideObserver,
}

impl RideOgs {
    /// Default number of gains.
    pub const DEFAULT_M: usize = 5;
    /// Default weight of the softest gain: its force weighs `1 / rho_1 = 100` times the ride cost's.
    pub const DEFAULT_RHO_1: f64 = 0.01;

    /// Designs it with `m` gains, the softest at `rho_1` in (0, 1).
    pub fn design(
        car: &QuarterCar4Ride,
        options: &RideOptions,
        m: usize,
        rho_1: f64,
    ) -> Result<Self> {
        if !(rho_1 > 0.0 && rho_1 < 1.0) {
            return Err(DesignError::Invalid {
                name: "rho_1",
                reason: format!(
                    "must be in (0, 1): rho = 1 is the ride LQR, the innermost gain; got {rho_1}"
                ),
            });
        }
        let (plant, (q, n, r), observer) = unshaped(car, options, "OGS")?;
        let d_max = car.params.travel_limit;
        let state_constraints = if d_max.is_finite() {
            let (cd, _) = plant.deflection_rows();
            let a = DMatrix::from_fn(2, 4, |i, j| if i == 0 { cd[j] } else { -cd[j] });
            Some(crate::geometry::Polytope::new(
                a,
                nalgebra::DVector::from_element(2, d_max),
            )?)
        } else {
            None
        };
        let settings = super::OgsSettings {
            q,
            r: r[(0, 0)],
            cross: Some(n),
            m,
            rho: super::RhoSpec::Ends { rho_1, rho_m: 1.0 },
            state_constraints,
            moas: crate::geometry::MoasSettings::default(),
        };
        Ok(Self {
            ogs: super::design_ogs(&plant, &settings)?,
            plant,
            observer,
        })
    }
}

/// dVSC for the road: `m` pole-placed subcontrollers in discrete time whose
/// innermost has the ride LQR's closed-loop poles (so its gain is the ride
/// LQR's), each outer one's continuous poles `h` times slower (softer
/// gains on larger ellipsoids); `R_1` solves `A_1' R_1 + R_1 A_1 = -S` with
/// `S` the state box [`RIDE_EMPC_BOX`]'s scaling (`diag(1 / half^2)`, the
/// travel's half width 30 mm if the car has no travel limit). Unshaped
/// (4 states), with the road's observer for its table.
#[derive(Debug, Clone)]
pub struct RideDvsc {
    /// The dVSC design on the ride state.
    pub dvsc: super::Dvsc,
    /// The model it was designed on (unshaped).
    pub plant: RidePlant,
    /// The road's observer for its tables.
    pub observer: RideObserver,
}

impl RideDvsc {
    /// Default number of subcontrollers.
    pub const DEFAULT_M: usize = 5;
    /// Default pole ratio between neighbouring subcontrollers.
    pub const DEFAULT_H: f64 = 1.2;

    /// Designs it with `m` subcontrollers at pole ratio `h > 1`.
    pub fn design(car: &QuarterCar4Ride, options: &RideOptions, m: usize, h: f64) -> Result<Self> {
        if !(h.is_finite() && h > 1.0) {
            return Err(DesignError::Invalid {
                name: "h",
                reason: format!("pole ratio must be finite and > 1, got {h}"),
            });
        }
        if m == 0 {
            return Err(DesignError::Invalid {
                name: "m",
                reason: "need at least one subcontroller".into(),
            });
        }
        let (plant, (q, n, r), observer) = unshaped(car, options, "dVSC")?;
        let (g, hd) = plant.discretize()?;
        let lqr = dlqr_cross(&g, &hd, &q, &r, &n)?;
        let t = car.params.sample_time;
        let slower = h.powi(m as i32 - 1);
        let mut poles = Vec::with_capacity(4);
        for z in lqr.e.iter() {
            if z.im == 0.0 && z.re <= 0.0 {
                return Err(DesignError::Invalid { name: "road_holding", reason: format!("the ride LQR has the closed-loop eigenvalue {z}, which no continuous pole maps to: change the weights") });
            }
            poles.push(z.ln() / (t * slower));
        }
        let half = [
            if car.params.travel_limit.is_finite() {
                car.params.travel_limit
            } else {
                0.03
            },
            RIDE_EMPC_BOX[0],
            RIDE_EMPC_BOX[1],
            RIDE_EMPC_BOX[2],
        ];
        let scale = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            4,
            half.iter().map(|v| 1.0 / (v * v)),
        ));
        let (a, b) = (plant.a(), plant.b());
        let a1 = &a - &b * crate::control::place(&a, &b, &poles)?;
        let r1 = crate::control::lyap(&a1.transpose(), &scale)?;
        let settings = super::DvscSettings {
            poles,
            h,
            m,
            r1: (&r1 + r1.transpose()) * 0.5,
            time: super::DvscTime::Discrete,
        };
        Ok(Self {
            dvsc: super::design_dvsc(&plant, &settings)?,
            plant,
            observer,
        })
    }
}
