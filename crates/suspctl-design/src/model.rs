//! The plant as the controllers see it ([`Model`]) and the paper's
//! quarter-car models (§5): 4th order with wheel, 2nd order without.

use crate::damper::DamperModel;
use crate::{check, control, DesignError, Result};
use nalgebra::{DMatrix, DVector};
use suspctl_core::table::Sensor;
use suspctl_core::Damper;

/// Physical and controller parameters of a quarter car. Defaults are the
/// paper's (§5, §6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Wheel (unsprung) mass `M_w`, kg. Default 28.58.
    pub wheel_mass: f64,
    /// Body (sprung) mass `M_s`, kg. Default 288.90.
    pub body_mass: f64,
    /// Tyre stiffness `lambda_t`, N/m. Default 155900.
    pub tyre_stiffness: f64,
    /// Suspension spring stiffness `lambda_s`, N/m. Default 14345.
    pub spring_stiffness: f64,
    /// Controller sample period `T`, s. Default 0.01.
    pub sample_time: f64,
    /// Actuator force bound `u_max`, N. Default 3000.
    pub u_max: f64,
    /// Smallest damping coefficient `f_min`, N s/m. Default 800.
    pub f_min: f64,
    /// Largest damping coefficient `f_max`, N s/m. Default 3000.
    pub f_max: f64,
    /// Suspension travel either way from rest before the end stops, m.
    /// Default infinite: no end stops (the paper's linear model).
    pub travel_limit: f64,
    /// Stiffness of the end stops (bump and rebound), N/m, acting beyond
    /// `+-travel_limit`. Default 150,000: a stiff rubber stop, about 10x the
    /// suspension spring.
    pub end_stop_stiffness: f64,
}

/// [`Params`] as a caller gives them: each `None` keeps the paper's value ([`Params::default`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ParamOverrides {
    /// [`Params::wheel_mass`], kg.
    pub wheel_mass: Option<f64>,
    /// [`Params::body_mass`], kg.
    pub body_mass: Option<f64>,
    /// [`Params::tyre_stiffness`], N/m.
    pub tyre_stiffness: Option<f64>,
    /// [`Params::spring_stiffness`], N/m.
    pub spring_stiffness: Option<f64>,
    /// [`Params::sample_time`], s.
    pub sample_time: Option<f64>,
    /// [`Params::u_max`], N.
    pub u_max: Option<f64>,
    /// [`Params::f_min`], N s/m.
    pub f_min: Option<f64>,
    /// [`Params::f_max`], N s/m.
    pub f_max: Option<f64>,
    /// [`Params::travel_limit`], m.
    pub travel_limit: Option<f64>,
    /// [`Params::end_stop_stiffness`], N/m.
    pub end_stop_stiffness: Option<f64>,
}

impl ParamOverrides {
    /// The paper's parameters with these overrides, validated ([`Params::validate`]).
    pub fn params(&self) -> Result<Params> {
        let d = Params::default();
        let p = Params {
            wheel_mass: self.wheel_mass.unwrap_or(d.wheel_mass),
            body_mass: self.body_mass.unwrap_or(d.body_mass),
            tyre_stiffness: self.tyre_stiffness.unwrap_or(d.tyre_stiffness),
            spring_stiffness: self.spring_stiffness.unwrap_or(d.spring_stiffness),
            sample_time: self.sample_time.unwrap_or(d.sample_time),
            u_max: self.u_max.unwrap_or(d.u_max),
            f_min: self.f_min.unwrap_or(d.f_min),
            f_max: self.f_max.unwrap_or(d.f_max),
            travel_limit: self.travel_limit.unwrap_or(d.travel_limit),
            end_stop_stiffness: self.end_stop_stiffness.unwrap_or(d.end_stop_stiffness),
        };
        p.validate()?;
        Ok(p)
    }
}

impl Default for Params {
    fn default() -> Self {
        Self {
            wheel_mass: 28.58,
            body_mass: 288.90,
            tyre_stiffness: 155_900.0,
            spring_stiffness: 14_345.0,
            sample_time: 0.01,
            u_max: 3000.0,
            f_min: 800.0,
            f_max: 3000.0,
            travel_limit: f64::INFINITY,
            end_stop_stiffness: 150_000.0,
        }
    }
}

impl Params {
    /// Errors naming the first parameter that is not finite and > 0
    /// (stiffnesses and `f_min` may be 0; `travel_limit` may be infinite),
    /// or `f_min > f_max`.
    pub fn validate(&self) -> Result<()> {
        if self.travel_limit.is_nan() || self.travel_limit <= 0.0 {
            return Err(crate::DesignError::Invalid {
                name: "travel_limit",
                reason: format!(
                    "must be > 0 (m; infinite: no end stops), got {}",
                    self.travel_limit
                ),
            });
        }
        if !self.end_stop_stiffness.is_finite() || self.end_stop_stiffness < 0.0 {
            return Err(crate::DesignError::Invalid {
                name: "end_stop_stiffness",
                reason: format!(
                    "must be finite and >= 0 (N/m), got {}",
                    self.end_stop_stiffness
                ),
            });
        }
        check::positive("wheel_mass", self.wheel_mass)?;
        check::positive("body_mass", self.body_mass)?;
        check::positive("sample_time", self.sample_time)?;
        check::positive("u_max", self.u_max)?;
        check::positive("f_max", self.f_max)?;
        Damper::new(self.spring_stiffness, self.f_min, self.f_max)?;
        if !self.tyre_stiffness.is_finite() || self.tyre_stiffness < 0.0 {
            return Err(crate::DesignError::Invalid {
                name: "tyre_stiffness",
                reason: "must be finite and >= 0".into(),
            });
        }
        Ok(())
    }

    /// The end stops' force (N, on the body, as the suspension force `u`) at
    /// deflection `d` (m): `-k (d - d_max)` beyond `d_max`, `-k (d + d_max)`
    /// below `-d_max`, 0 between.
    pub fn end_stop_force(&self, d: f64) -> f64 {
        let over = if d > self.travel_limit {
            d - self.travel_limit
        } else if d < -self.travel_limit {
            d + self.travel_limit
        } else {
            0.0
        };
        -self.end_stop_stiffness * over
    }

    /// The semiactive damper of these parameters.
    pub fn damper(&self) -> Result<Damper<f64>> {
        Ok(Damper::new(self.spring_stiffness, self.f_min, self.f_max)?)
    }
}

/// A plant as the controllers see it: the *active* model `x' = A x + B u`
/// (no suspension spring or damper in `A`; the actuator force `u`, N,
/// replaces them), its measurements `y = C x`, and the rows that read the
/// suspension deflection and its rate from `x`. The paper's models are
/// [`QuarterCar4`] and [`QuarterCar2`]; any linear plant with one force
/// input and up to `suspctl_core::table::MAX_STATES` states can implement it.
pub trait Model {
    /// Parameters the model was built from.
    fn params(&self) -> &Params;
    /// The damper the car carries ([`DamperModel::Ideal`] unless it says otherwise).
    fn damper(&self) -> &DamperModel {
        &DamperModel::Ideal
    }
    /// Continuous state matrix `A` (n x n).
    fn a(&self) -> DMatrix<f64>;
    /// Continuous input matrix `B` (n x 1), input in N.
    fn b(&self) -> DMatrix<f64>;
    /// Measured outputs `y = C x` (2 x n) the on-line observer uses.
    fn c(&self) -> DMatrix<f64>;
    /// Row vectors `(c_d, c_v)` (1 x n each): deflection `= c_d x` (m) and
    /// its rate `= c_v x` (m/s).
    fn deflection_rows(&self) -> (DMatrix<f64>, DMatrix<f64>);
    /// The initial state of the paper's runs for this model (§6), m and m/s.
    fn x0(&self) -> Vec<f64>;
    /// State order n.
    fn order(&self) -> usize {
        self.a().nrows()
    }
    /// Exact ZOH discretisation `(G, H)` at the sample time (eq. 27).
    fn discretize(&self) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        control::c2d(&self.a(), &self.b(), self.params().sample_time)
    }
    /// `(deflection m, rate m/s)` of state `x` (length n).
    fn deflection(&self, x: &[f64]) -> (f64, f64) {
        let (cd, cv) = self.deflection_rows();
        let dot = |r: &DMatrix<f64>| r.iter().zip(x).map(|(a, b)| a * b).sum();
        (dot(&cd), dot(&cv))
    }
    /// How the road enters the model ([`RoadInput`]); `None` for a model
    /// that takes no road.
    fn road_input(&self) -> Option<RoadInput> {
        None
    }
    /// The dynamic tyre load (N, positive pressing the tyre into the road)
    /// as `l x + g r`: the row `l` (1 x n) and the gain `g` (N/m) of the road
    /// displacement `r`; `None` for a model without a tyre.
    fn tyre_load(&self) -> Option<(DMatrix<f64>, f64)> {
        None
    }
    /// The wheel velocity row (1 x n, m/s), which a wheel accelerometer
    /// differentiates; `None` for a model without a wheel.
    fn wheel_velocity_row(&self) -> Option<DMatrix<f64>> {
        None
    }
    /// State matrix of the passive plant with the spring and a damper of
    /// coefficient `f` (N s/m): `A - B (lambda_s c_d + f c_v)`.
    fn passive_a(&self, f: f64) -> DMatrix<f64> {
        let (cd, cv) = self.deflection_rows();
        self.a() - self.b() * (cd * self.params().spring_stiffness + cv * f)
    }
}

/// What `sensor` reads on `model`: `(row, derivative)`, the output `row x`
/// (1 x n) itself, or its derivative `row x'` (an accelerometer). Deflection
/// and body velocity are the model's `y` ([`Model::c`]); the body and wheel
/// accelerometers differentiate the body velocity row and
/// [`Model::wheel_velocity_row`].
pub fn sensor_row(model: &dyn Model, sensor: Sensor) -> Result<(DMatrix<f64>, bool)> {
    let y = model.c();
    check::shape(
        "C (model measurement)",
        &y,
        2,
        model.order(),
        "2 measurements: deflection, body velocity",
    )?;
    Ok(match sensor {
        Sensor::Deflection => (y.rows(0, 1).into_owned(), false),
        Sensor::BodyVelocity => (y.rows(1, 1).into_owned(), false),
        Sensor::BodyAcceleration => (y.rows(1, 1).into_owned(), true),
        Sensor::WheelAcceleration => (
            model.wheel_velocity_row().ok_or(DesignError::Invalid {
                name: "sensors",
                reason: "wheel_acceleration needs a model with a wheel".into(),
            })?,
            true,
        ),
    })
}

/// The rows of `sensors` on `model`: `y = C x + D u` (`C` p x n, `D` p; `u`
/// the suspension force, N), by [`sensor_row`]: an accelerometer's
/// `C = c A`, `D = c B` (its road term left out: the observer takes it as noise).
pub fn sensor_rows(model: &dyn Model, sensors: &[Sensor]) -> Result<(DMatrix<f64>, DVector<f64>)> {
    let (a, b) = (model.a(), model.b());
    let (mut c, mut d) = (
        DMatrix::zeros(sensors.len(), model.order()),
        DVector::zeros(sensors.len()),
    );
    for (i, s) in sensors.iter().enumerate() {
        let (row, derivative) = sensor_row(model, *s)?;
        if derivative {
            c.row_mut(i).copy_from(&(&row * &a));
            d[i] = (&row * &b)[0];
        } else {
            c.row_mut(i).copy_from(&row);
        }
    }
    Ok((c, d))
}

/// How a road enters a model: `x' = A x + B u + E w`, with `w` the road's
/// displacement (m) or its velocity (m/s) under the tyre. The simulator
/// takes a road as displacement samples, linear in between, either way.
#[derive(Debug, Clone, PartialEq)]
pub enum RoadInput {
    /// `E` (n x 1) of the road displacement `r`, m.
    Displacement(DMatrix<f64>),
    /// `E` (n x 1) of the road velocity `r'`, m/s.
    Velocity(DMatrix<f64>),
}

impl RoadInput {
    /// The matrix `E` (n x 1).
    pub fn e(&self) -> &DMatrix<f64> {
        match self {
            RoadInput::Displacement(e) | RoadInput::Velocity(e) => e,
        }
    }
}

/// 4th-order quarter car, state `[x_w, x_s, v_w, v_s]` (m, m, m/s, m/s):
/// wheel and body displacement and velocity (§5.1).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct QuarterCar4 {
    /// Parameters (defaults: the paper's).
    pub params: Params,
    /// The damper it carries (default the paper's ideal one).
    pub damper: DamperModel,
}

/// The 4th-order quarter car in ride coordinates, state
/// `[x_s - x_w, v_s, x_w - r, v_w]` (m, m/s, m, m/s): suspension
/// deflection, body velocity, tyre deflection and wheel velocity, driven by
/// the road velocity `r'` (m/s). The same physics as [`QuarterCar4`] with
/// the same [`Params`] and measurements `y`: a road's low frequencies move
/// no state that a controller should regulate, so a law designed on it
/// rides on the road instead of holding the body at a fixed height.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct QuarterCar4Ride {
    /// Parameters (defaults: the paper's).
    pub params: Params,
    /// The damper it carries (default the paper's ideal one).
    pub damper: DamperModel,
}

impl QuarterCar4Ride {
    /// The ride coordinates of `model`'s car: its parameters and its damper.
    pub fn riding(model: &dyn Model) -> Result<Self> {
        Ok(Self {
            damper: model.damper().clone(),
            ..Self::new(*model.params())?
        })
    }

    /// A model with the given parameters, validated.
    pub fn new(params: Params) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            damper: DamperModel::Ideal,
        })
    }

    /// The ride state `[x_s - x_w, v_s, x_w - r, v_w]` of the absolute state
    /// `[x_w, x_s, v_w, v_s]` over a road at displacement `r` (m).
    pub fn from_absolute(x: &[f64; 4], r: f64) -> [f64; 4] {
        [x[1] - x[0], x[3], x[0] - r, x[2]]
    }
}

/// 2nd-order model, state `[x_s, v_s]` (m, m/s): the body on a rigid wheel (§5.2).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct QuarterCar2 {
    /// Parameters (defaults: the paper's; wheel mass and tyre stiffness unused).
    pub params: Params,
    /// The damper it carries (default the paper's ideal one).
    pub damper: DamperModel,
}

impl QuarterCar4 {
    /// A model with the given parameters, validated.
    pub fn new(params: Params) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            damper: DamperModel::Ideal,
        })
    }
}

impl QuarterCar2 {
    /// A model with the given parameters, validated.
    pub fn new(params: Params) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            damper: DamperModel::Ideal,
        })
    }
}

impl Model for QuarterCar4 {
    fn params(&self) -> &Params {
        &self.params
    }
    fn damper(&self) -> &DamperModel {
        &self.damper
    }
    fn a(&self) -> DMatrix<f64> {
        let p = &self.params;
        DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0,
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
                0.0,
                1.0,
                -p.tyre_stiffness / p.wheel_mass,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
        )
    }
    fn b(&self) -> DMatrix<f64> {
        DMatrix::from_column_slice(
            4,
            1,
            &[
                0.0,
                0.0,
                -1.0 / self.params.wheel_mass,
                1.0 / self.params.body_mass,
            ],
        )
    }
    /// `C = [1 -1 0 0; 0 0 0 1]`: (minus the) suspension deflection (m)
    /// and body velocity (m/s), §5.1.1.
    fn c(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 4, &[1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    }
    /// Deflection `x2 - x1`, rate `x4 - x3`.
    fn deflection_rows(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        (
            DMatrix::from_row_slice(1, 4, &[-1.0, 1.0, 0.0, 0.0]),
            DMatrix::from_row_slice(1, 4, &[0.0, 0.0, -1.0, 1.0]),
        )
    }
    fn x0(&self) -> Vec<f64> {
        vec![0.015, 0.1, 0.0, 0.0]
    }
    /// The road pushes the wheel through the tyre spring: `E = [0 0 lambda_t/M_w 0]'` (displacement).
    fn road_input(&self) -> Option<RoadInput> {
        Some(RoadInput::Displacement(DMatrix::from_column_slice(
            4,
            1,
            &[
                0.0,
                0.0,
                self.params.tyre_stiffness / self.params.wheel_mass,
                0.0,
            ],
        )))
    }
    /// `lambda_t (r - x_w)`.
    fn tyre_load(&self) -> Option<(DMatrix<f64>, f64)> {
        let kt = self.params.tyre_stiffness;
        Some((DMatrix::from_row_slice(1, 4, &[-kt, 0.0, 0.0, 0.0]), kt))
    }
    /// `x3`.
    fn wheel_velocity_row(&self) -> Option<DMatrix<f64>> {
        Some(DMatrix::from_row_slice(1, 4, &[0.0, 0.0, 1.0, 0.0]))
    }
}

impl Model for QuarterCar4Ride {
    fn params(&self) -> &Params {
        &self.params
    }
    fn damper(&self) -> &DamperModel {
        &self.damper
    }
    fn a(&self) -> DMatrix<f64> {
        let p = &self.params;
        DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0,
                1.0,
                0.0,
                -1.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                1.0,
                0.0,
                0.0,
                -p.tyre_stiffness / p.wheel_mass,
                0.0,
            ],
        )
    }
    fn b(&self) -> DMatrix<f64> {
        DMatrix::from_column_slice(
            4,
            1,
            &[
                0.0,
                1.0 / self.params.body_mass,
                0.0,
                -1.0 / self.params.wheel_mass,
            ],
        )
    }
    /// `C = [-1 0 0 0; 0 1 0 0]`: the same `y` as [`QuarterCar4`]'s, (minus
    /// the) suspension deflection (m) and body velocity (m/s).
    fn c(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 4, &[-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    }
    /// Deflection `x1`, rate `x2 - x4`.
    fn deflection_rows(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        (
            DMatrix::from_row_slice(1, 4, &[1.0, 0.0, 0.0, 0.0]),
            DMatrix::from_row_slice(1, 4, &[0.0, 1.0, 0.0, -1.0]),
        )
    }
    /// [`QuarterCar4`]'s `x0` on a flat road.
    fn x0(&self) -> Vec<f64> {
        Self::from_absolute(&[0.015, 0.1, 0.0, 0.0], 0.0).to_vec()
    }
    /// The road velocity lengthens the tyre: `E = [0 0 -1 0]'` (velocity).
    fn road_input(&self) -> Option<RoadInput> {
        Some(RoadInput::Velocity(DMatrix::from_column_slice(
            4,
            1,
            &[0.0, 0.0, -1.0, 0.0],
        )))
    }
    /// `-lambda_t (x_w - r)`.
    fn tyre_load(&self) -> Option<(DMatrix<f64>, f64)> {
        Some((
            DMatrix::from_row_slice(1, 4, &[0.0, 0.0, -self.params.tyre_stiffness, 0.0]),
            0.0,
        ))
    }
    /// `x4`.
    fn wheel_velocity_row(&self) -> Option<DMatrix<f64>> {
        Some(DMatrix::from_row_slice(1, 4, &[0.0, 0.0, 0.0, 1.0]))
    }
}

impl Model for QuarterCar2 {
    fn params(&self) -> &Params {
        &self.params
    }
    fn damper(&self) -> &DamperModel {
        &self.damper
    }
    fn a(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0])
    }
    fn b(&self) -> DMatrix<f64> {
        DMatrix::from_column_slice(2, 1, &[0.0, 1.0 / self.params.body_mass])
    }
    /// `C = I`: body displacement (m) and velocity (m/s).
    fn c(&self) -> DMatrix<f64> {
        DMatrix::identity(2, 2)
    }
    /// Deflection `x1` (the wheel rigid on the road), rate `x2`.
    fn deflection_rows(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        (
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
        )
    }
    fn x0(&self) -> Vec<f64> {
        vec![0.01, 0.1]
    }
}
