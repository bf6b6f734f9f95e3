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
use crate::control::{dlqr_cross, kalman_gain, sampled_cost, sampled_noise, Lqr};
use crate::export::{write_table, Float, LawTables, DEFAULT_FORCE_STD, DEFAULT_MEASUREMENT_STD};
use crate::{check, DesignError, Model, QuarterCar4Ride, Result, RoadInput};
use nalgebra::DMatrix;
use suspctl_core::Mode;

/// ISO 8608 road classes `A` to `H`: `G_d(n_0)` (m^3) of each, the
/// geometric mean of its band, `16e-6 * 4^i` (class A is `16e-6`, C `256e-6`).
pub const ISO8608_CLASSES: [(char, f64); 8] =
    [('A', 16e-6), ('B', 64e-6), ('C', 256e-6), ('D', 1024e-6), ('E', 4096e-6), ('F', 16384e-6), ('G', 65536e-6), ('H', 262144e-6)];
/// ISO 8608 reference spatial frequency `n_0`, cycles/m.
pub const ISO8608_N0: f64 = 0.1;

/// `G_d(n_0)` (m^3) of ISO 8608 class `class` (`'A'` to `'H'`).
pub fn iso8608_gd(class: char) -> Result<f64> {
    ISO8608_CLASSES.iter().find(|(c, _)| *c == class).map(|(_, g)| *g).ok_or_else(|| DesignError::Invalid {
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
        for (name, v) in [("road_holding", self.road_holding), ("travel", self.travel), ("force", self.force)] {
            if !v.is_finite() || v < 0.0 {
                return Err(DesignError::Invalid { name, reason: format!("must be finite and >= 0, got {v}") });
            }
        }
        if self.travel == 0.0 {
            return Err(DesignError::Invalid { name: "travel", reason: "must be > 0: the deflection's drift is weighted by nothing else".into() });
        }
        Ok(())
    }
}

impl Default for RideWeights {
    fn default() -> Self {
        Self { road_holding: Self::DEFAULT_ROAD_HOLDING, travel: Self::DEFAULT_TRAVEL, force: 0.0 }
    }
}

/// The exact sampled ride cost `(Q, N, R)` of `weights` on `model` at its
/// sample time: `sum x' Q x + 2 x' N u + u' R u` equals the integral of the
/// continuous cost over each period with the force held.
///
/// The model must take the road as a velocity with a tyre load free of the
/// road's displacement (ride coordinates, [`QuarterCar4Ride`]); the body
/// acceleration is `c_1 (A x + B u)` with `c_1` the body-velocity row of `C`
/// (`y[1]`), as the simulator's accelerometer reads it.
pub fn ride_cost(model: &dyn Model, weights: &RideWeights) -> Result<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    weights.validate()?;
    let not_ride = || DesignError::Invalid { name: "model", reason: "the ride cost needs ride coordinates (QuarterCar4Ride: road velocity in, tyre load free of the road)".into() };
    let (tyre, road_gain) = model.tyre_load().ok_or_else(not_ride)?;
    if road_gain != 0.0 || !matches!(model.road_input(), Some(RoadInput::Velocity(_))) {
        return Err(not_ride());
    }
    let (a, b) = (model.a(), model.b());
    let n = a.nrows();
    let c1 = model.c().row(1).into_owned();
    let (cd, _) = model.deflection_rows();
    // Outputs z = Cz [x; u]: body acceleration, tyre load, travel, force.
    let mut cz = DMatrix::zeros(4, n + 1);
    cz.view_mut((0, 0), (1, n)).copy_from(&(&c1 * &a));
    cz[(0, n)] = (&c1 * &b)[0];
    cz.view_mut((1, 0), (1, n)).copy_from(&tyre);
    cz.view_mut((2, 0), (1, n)).copy_from(&cd);
    cz[(3, n)] = 1.0;
    let w = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, weights.road_holding, weights.travel, weights.force]));
    let m_c = cz.transpose() * w * &cz;
    let m_d = sampled_cost(&a, &b, &((&m_c + m_c.transpose()) * 0.5), model.params().sample_time)?;
    Ok((m_d.view((0, 0), (n, n)).into_owned(), m_d.view((0, n), (n, 1)).into_owned(), m_d.view((n, n), (1, 1)).into_owned()))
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
}

impl Default for RideOptions {
    fn default() -> Self {
        Self { weights: RideWeights::default(), road_class: 'C', speed: 20.0, measurement_std: DEFAULT_MEASUREMENT_STD, force_std: DEFAULT_FORCE_STD }
    }
}

/// The noise covariances `(W, V)` of the ride observer: the road velocity
/// of `options` as process noise (exactly sampled, [`sampled_noise`]) plus
/// `force_std` through `H` (n x n), and the measurements' `measurement_std`
/// (2 x 2, diagonal).
pub fn ride_noise(model: &dyn Model, options: &RideOptions) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let Some(RoadInput::Velocity(e)) = model.road_input() else {
        return Err(DesignError::Invalid { name: "model", reason: "the ride observer needs a model driven by the road velocity (QuarterCar4Ride)".into() });
    };
    let q = road_velocity_intensity(iso8608_gd(options.road_class)?, options.speed)?;
    check::positive("force_std (N)", options.force_std)?;
    for s in options.measurement_std {
        check::positive("measurement_std", s)?;
    }
    let (_, h) = model.discretize()?;
    let w = sampled_noise(&model.a(), &e, q, model.params().sample_time)? + &h * h.transpose() * options.force_std.powi(2);
    let v = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(2, options.measurement_std.iter().map(|s| s * s)));
    Ok((w, v))
}

/// Clipped LQR for the road (Tseng & Hrovat): the LQR gain of the exact
/// sampled ride cost, `u = -K x` in ride coordinates, saturated, realised by
/// the damper rule, with the road's Kalman observer in its table.
#[derive(Debug, Clone)]
pub struct RideLqr {
    model: QuarterCar4Ride,
    options: RideOptions,
    lqr: Lqr,
    observer: DMatrix<f64>,
    noise: (DMatrix<f64>, DMatrix<f64>),
    cost: (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
}

impl RideLqr {
    /// Designs the law and its observer.
    pub fn design(model: &QuarterCar4Ride, options: &RideOptions) -> Result<Self> {
        let cost = ride_cost(model, &options.weights)?;
        let (g, h) = model.discretize()?;
        let lqr = dlqr_cross(&g, &h, &cost.0, &cost.2, &cost.1)?;
        let noise = ride_noise(model, options)?;
        let observer = kalman_gain(&g, &model.c(), &noise.0, &noise.1)?;
        Ok(Self { model: *model, options: *options, lqr, observer, noise, cost })
    }

    /// The gain row `K` (1 x 4), N per ride-state unit.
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

    /// The observer gain `L` (4 x 2), [`kalman_gain`] of [`RideLqr::noise`].
    pub fn observer(&self) -> &DMatrix<f64> {
        &self.observer
    }

    /// The observer's noise covariances `(W, V)` ([`ride_noise`]).
    pub fn noise(&self) -> &(DMatrix<f64>, DMatrix<f64>) {
        &self.noise
    }

    /// The options it was designed with.
    pub fn options(&self) -> &RideOptions {
        &self.options
    }

    /// The model (ride coordinates) it was designed on.
    pub fn model(&self) -> &QuarterCar4Ride {
        &self.model
    }

    /// The state-feedback law on the ride model's state.
    pub fn law(&self) -> Result<ClippedLqr> {
        ClippedLqr::new(self.lqr.k.clone())
    }

    /// The on-line table: one region without facets (everywhere) holding
    /// `K`, and the road's observer; it reads only `y`, so it runs on
    /// [`crate::QuarterCar4`] as on the ride model.
    pub fn table(&self, mode: Mode, float: Float) -> Result<Vec<u8>> {
        let gains: Vec<f64> = self.lqr.k.iter().copied().collect();
        let law = LawTables::Polytopes { starts: &[0, 0], facets: &[], offsets: &[], gains: &gains, nested: true, symmetric: false };
        write_table(&self.model, law, &self.observer, mode, float)
    }
}
