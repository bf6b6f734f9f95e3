//! What a ride design's observer expects: the road (ISO 8608 class and
//! speed), the sensors it reads and their noise, and the resulting noise
//! covariances of its steady-state Kalman filter.

use super::standards::{iso8608_gd, road_velocity_intensity};
use crate::control::sampled_noise;
use crate::export::{
    Noise, Observer, DEFAULT_ACCELEROMETER_STD, DEFAULT_FORCE_STD, DEFAULT_MEASUREMENT_STD,
};
use crate::{check, DesignError, Model, Result, RoadInput, Sensor};
use nalgebra::DMatrix;

/// The road and sensors a ride design's observer is made for; `None`
/// takes the default each field names.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RideObserver {
    /// ISO 8608 class of the road, `'A'` to `'H'` (default `'C'`).
    pub road_class: Option<char>,
    /// Speed, m/s (default 20).
    pub speed: Option<f64>,
    /// Noise std of the deflection (m) and body velocity (m/s) sensors
    /// (default [`DEFAULT_MEASUREMENT_STD`]).
    pub measurement_std: Option<[f64; 2]>,
    /// Std of the force the observer cannot know (the damper's error), N,
    /// through `H` (default [`DEFAULT_FORCE_STD`]).
    pub force_std: Option<f64>,
    /// Accelerometers read beside the paper's two sensors (default none).
    pub accelerometers: Accelerometers,
    /// Their noise std, m/s^2 (default [`DEFAULT_ACCELEROMETER_STD`]).
    pub accelerometer_std: Option<f64>,
}

impl RideObserver {
    /// Default [`RideObserver::road_class`].
    pub const DEFAULT_ROAD_CLASS: char = 'C';
    /// Default [`RideObserver::speed`], m/s.
    pub const DEFAULT_SPEED: f64 = 20.0;

    /// The road class, default [`RideObserver::DEFAULT_ROAD_CLASS`].
    pub fn road_class(&self) -> char {
        self.road_class.unwrap_or(Self::DEFAULT_ROAD_CLASS)
    }

    /// The speed, m/s, default [`RideObserver::DEFAULT_SPEED`].
    pub fn speed(&self) -> f64 {
        self.speed.unwrap_or(Self::DEFAULT_SPEED)
    }

    /// The deflection (m) and body velocity (m/s) sensors' noise std, default [`DEFAULT_MEASUREMENT_STD`].
    pub fn measurement_std(&self) -> [f64; 2] {
        self.measurement_std.unwrap_or(DEFAULT_MEASUREMENT_STD)
    }

    /// The force error's std, N, default [`DEFAULT_FORCE_STD`].
    pub fn force_std(&self) -> f64 {
        self.force_std.unwrap_or(DEFAULT_FORCE_STD)
    }

    /// The accelerometers' noise std, m/s^2, default [`DEFAULT_ACCELEROMETER_STD`].
    pub fn accelerometer_std(&self) -> f64 {
        self.accelerometer_std.unwrap_or(DEFAULT_ACCELEROMETER_STD)
    }

    /// Errors naming the first field outside its domain: an ISO 8608 class
    /// A to H, a speed and noise stds finite and > 0.
    pub fn validate(&self) -> Result<()> {
        self.road_velocity_intensity()?;
        check::positive("force_std (N)", self.force_std())?;
        for s in self.measurement_std() {
            check::positive("measurement_std", s)?;
        }
        check::positive("accelerometer_std (m/s^2)", self.accelerometer_std())
    }

    /// The road velocity's intensity (two-sided PSD, m^2/s) of this road and speed.
    pub fn road_velocity_intensity(&self) -> Result<f64> {
        road_velocity_intensity(iso8608_gd(self.road_class())?, self.speed())
    }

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

    /// The table observer on `model`: these sensors and [`RideObserver::noise`].
    pub fn observer(&self, model: &dyn Model) -> Result<Observer> {
        Ok(Observer {
            sensors: self.sensors(),
            noise: Some(self.noise(model)?),
        })
    }

    /// The noise covariances `(W, V)`: the road velocity as process noise
    /// (exactly sampled, [`sampled_noise`]) plus `force_std` through `H`
    /// (n x n), and each sensor's std squared (p x p, diagonal, in
    /// [`RideObserver::sensors`]' order).
    pub fn noise(&self, model: &dyn Model) -> Result<Noise> {
        let Some(RoadInput::Velocity(e)) = model.road_input() else {
            return Err(DesignError::Invalid {
                name: "model",
                reason:
                    "the ride observer needs a model driven by the road velocity (QuarterCar4Ride)"
                        .into(),
            });
        };
        let q = self.road_velocity_intensity()?;
        self.validate()?;
        let (measurement_std, accelerometer_std) =
            (self.measurement_std(), self.accelerometer_std());
        let (_, h) = model.discretize()?;
        let w = sampled_noise(&model.a(), &e, q, model.params().sample_time)?
            + &h * h.transpose() * self.force_std().powi(2);
        let std: Vec<f64> = self
            .sensors()
            .iter()
            .map(|s| match s {
                Sensor::Deflection => measurement_std[0],
                Sensor::BodyVelocity => measurement_std[1],
                Sensor::BodyAcceleration | Sensor::WheelAcceleration => accelerometer_std,
            })
            .collect();
        let v = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            std.len(),
            std.iter().map(|s| s * s),
        ));
        Ok((w, v))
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
