//! Python class for designs for the road (`suspctl_design::laws::ride`): conversion only.

use crate::controllers::{PyDvsc, PyOgs};
use crate::convert::{to_numpy, vector};
use crate::errors::py_err;
use crate::laws::PyClippedLqr;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use suspctl_design::export::Float;
use suspctl_design::laws::ride::{
    Accelerometers, RideDvsc, RideEmpc, RideLqr, RideOgs, RideOptions, RideWeights,
};
use suspctl_design::laws::ControlLaw;
use suspctl_design::{Params, QuarterCar4Ride};

/// A numpy matrix handed to Python.
type Mat<'py> = Bound<'py, PyArray2<f64>>;

/// A clipped LQR for the road (public class: ``suspctl.RideController``).
#[pyclass(name = "RideController", module = "suspctl._suspctl", frozen)]
pub struct PyRide {
    inner: RideLqr,
}

#[pymethods]
impl PyRide {
    /// Gain row ``K`` (1 x 4), ``u = -K x`` in ride coordinates, N per state unit.
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, self.inner.k())
    }
    /// Observer gain ``L`` (n x p, a column per sensor), filter form.
    #[getter(L)]
    fn l<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, self.inner.gain())
    }
    /// The car (ride coordinates) it was designed on.
    #[getter]
    fn model(&self) -> crate::models::PyQuarterCar4Ride {
        crate::models::PyQuarterCar4Ride {
            inner: self.inner.model().car,
        }
    }
    /// The state-feedback law on the ride state (for ``simulate`` on ``QuarterCar4Ride``);
    /// an error for a Wk-weighted design, which runs as its table.
    #[getter]
    fn law(&self) -> PyResult<PyClippedLqr> {
        Ok(PyClippedLqr {
            inner: self.inner.law().map_err(py_err)?,
        })
    }
    /// ``(u, region)`` at ride state ``x`` (unweighted designs): ``-K x`` in N (unsaturated) and region 0.
    fn evaluate(&self, x: &Bound<'_, PyAny>) -> PyResult<(f64, usize)> {
        let d = self
            .inner
            .law()
            .map_err(py_err)?
            .demand(&vector("x", x)?)
            .map_err(py_err)?;
        // A clipped LQR always asks for a force; say so rather than panic if that changes.
        let suspctl_design::laws::Action::Force(u) = d.action else {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(
                "the ride law asked for a coefficient, not a force",
            ));
        };
        Ok((u, d.region))
    }
    /// The table blob (one region holding ``K``, and ``L``).
    #[pyo3(signature = (dtype, mode))]
    fn to_bytes<'py>(
        &self,
        py: Python<'py>,
        dtype: &str,
        mode: Option<&str>,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let blob = self
            .inner
            .table(
                crate::convert::mode(mode)?,
                Float::from_name(dtype).map_err(py_err)?,
            )
            .map_err(py_err)?;
        Ok(PyBytes::new(py, &blob))
    }
    /// Writes the table as Rust source for a firmware to ``include!``.
    #[pyo3(signature = (path, name, dtype, mode))]
    fn export_rust(
        &self,
        path: std::path::PathBuf,
        name: &str,
        dtype: &str,
        mode: Option<&str>,
    ) -> PyResult<std::path::PathBuf> {
        let blob = self
            .inner
            .table(
                crate::convert::mode(mode)?,
                Float::from_name(dtype).map_err(py_err)?,
            )
            .map_err(py_err)?;
        crate::tables::write_source(&path, &blob, name, dtype)?;
        Ok(path)
    }
    /// The design, as a ``RideReport``.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = PyDict::new(py);
        let o = self.inner.options();
        d.set_item("method", "clipped_lqr")?;
        d.set_item("road_holding", o.weights.road_holding)?;
        d.set_item("travel", o.weights.travel)?;
        d.set_item("force", o.weights.force)?;
        d.set_item("road_class", o.road_class.to_string())?;
        d.set_item("speed", o.speed)?;
        let gd = suspctl_design::laws::ride::iso8608_gd(o.road_class).map_err(py_err)?;
        d.set_item(
            "road_velocity_intensity",
            suspctl_design::laws::ride::road_velocity_intensity(gd, o.speed).map_err(py_err)?,
        )?;
        d.set_item(
            "sensors",
            self.inner
                .observer()
                .sensors
                .iter()
                .map(|s| s.name())
                .collect::<Vec<_>>(),
        )?;
        d.set_item("frequency_weighting", o.frequency_weighting)?;
        let plant = self.inner.model();
        d.set_item("order", suspctl_design::Model::order(plant))?;
        let (g, h) = suspctl_design::Model::discretize(plant).map_err(py_err)?;
        d.set_item("G", to_numpy(py, &g))?;
        d.set_item("H", to_numpy(py, &h))?;
        let (c, dd) =
            suspctl_design::sensor_rows(plant, &self.inner.observer().sensors).map_err(py_err)?;
        d.set_item("C", to_numpy(py, &c))?;
        d.set_item("D", dd.iter().copied().collect::<Vec<_>>())?;
        let (q, n, r) = self.inner.cost();
        d.set_item("Q", to_numpy(py, q))?;
        d.set_item("N", to_numpy(py, n))?;
        d.set_item("R", r[(0, 0)])?;
        let (w, v) = &self.inner.observer().noise;
        d.set_item("W", to_numpy(py, w))?;
        d.set_item("V", to_numpy(py, v))?;
        d.set_item(
            "closed_loop_moduli",
            self.inner
                .lqr()
                .e
                .iter()
                .map(|e| e.norm())
                .collect::<Vec<_>>(),
        )?;
        crate::records::record("RideReport", d)
    }
    fn __repr__(&self) -> String {
        let w = self.inner.options().weights;
        format!(
            "RideController(clipped_lqr, road_holding={}, travel={})",
            w.road_holding, w.travel
        )
    }
}

/// Native design for the road on `car`'s parameters; `None` takes `RideOptions::default()`'s value.
#[pyfunction]
#[pyo3(signature = (car, method, road_holding, travel, force, road_class, speed, measurement_std, force_std, frequency_weighting, horizon, terminal, progress, m, rho_1, h, sensors, accelerometer_std))]
#[allow(clippy::too_many_arguments)]
fn design_ride(
    py: Python<'_>,
    car: &Bound<'_, PyAny>,
    method: &str,
    road_holding: Option<f64>,
    travel: Option<f64>,
    force: Option<f64>,
    road_class: Option<&str>,
    speed: Option<f64>,
    measurement_std: Option<[f64; 2]>,
    force_std: Option<f64>,
    frequency_weighting: Option<bool>,
    horizon: usize,
    terminal: &str,
    progress: Option<Py<PyAny>>,
    m: Option<usize>,
    rho_1: Option<f64>,
    h: Option<f64>,
    sensors: Option<Vec<String>>,
    accelerometer_std: Option<f64>,
) -> PyResult<Py<PyAny>> {
    let model = QuarterCar4Ride::new(extract_params(car)?).map_err(py_err)?;
    let mut options = options(
        road_holding,
        travel,
        force,
        road_class,
        speed,
        measurement_std,
        force_std,
        frequency_weighting,
    )?;
    if let Some(names) = sensors {
        options.accelerometers = Accelerometers::from_names(&names).map_err(py_err)?;
    }
    if let Some(s) = accelerometer_std {
        options.accelerometer_std = s;
    }
    match method {
        "clipped_lqr" => {
            let inner = py
                .detach(|| RideLqr::design(&model, &options))
                .map_err(py_err)?;
            Ok(Py::new(py, PyRide { inner })?.into_any())
        }
        "empc" => {
            let terminal =
                suspctl_design::laws::empc::Terminal::from_name(terminal).map_err(py_err)?;
            let mut cb = crate::empc::reporter(progress);
            let design = py
                .detach(|| RideEmpc::design(&model, &options, horizon, terminal, &mut cb))
                .map_err(py_err)?;
            Ok(Py::new(py, crate::empc::ride_empc(design))?.into_any())
        }
        "ogs" => {
            let design = py
                .detach(|| {
                    RideOgs::design(
                        &model,
                        &options,
                        m.unwrap_or(RideOgs::DEFAULT_M),
                        rho_1.unwrap_or(RideOgs::DEFAULT_RHO_1),
                    )
                })
                .map_err(py_err)?;
            Ok(Py::new(
                py,
                PyOgs {
                    inner: design.ogs,
                    model: std::sync::Arc::new(design.plant),
                    ride: Some(design.observer),
                },
            )?
            .into_any())
        }
        "dvsc" => {
            let design = py
                .detach(|| {
                    RideDvsc::design(
                        &model,
                        &options,
                        m.unwrap_or(RideDvsc::DEFAULT_M),
                        h.unwrap_or(RideDvsc::DEFAULT_H),
                    )
                })
                .map_err(py_err)?;
            Ok(Py::new(
                py,
                PyDvsc {
                    inner: design.dvsc,
                    model: std::sync::Arc::new(design.plant),
                    ride: Some(design.observer),
                },
            )?
            .into_any())
        }
        _ => Err(crate::errors::InvalidInputError::new_err(format!(
            "method must be 'clipped_lqr', 'ogs', 'dvsc' or 'empc', got {method:?}"
        ))),
    }
}

/// The design options from the Python arguments; `None` takes `RideOptions::default()`'s value.
#[allow(clippy::too_many_arguments)]
fn options(
    road_holding: Option<f64>,
    travel: Option<f64>,
    force: Option<f64>,
    road_class: Option<&str>,
    speed: Option<f64>,
    measurement_std: Option<[f64; 2]>,
    force_std: Option<f64>,
    frequency_weighting: Option<bool>,
) -> PyResult<RideOptions> {
    let d = RideOptions::default();
    let class = road_class
        .map(crate::convert::road_class)
        .transpose()?
        .unwrap_or(d.road_class);
    let weights = RideWeights {
        road_holding: road_holding.unwrap_or(d.weights.road_holding),
        travel: travel.unwrap_or(d.weights.travel),
        force: force.unwrap_or(d.weights.force),
    };
    Ok(RideOptions {
        weights,
        road_class: class,
        speed: speed.unwrap_or(d.speed),
        measurement_std: measurement_std.unwrap_or(d.measurement_std),
        force_std: force_std.unwrap_or(d.force_std),
        frequency_weighting: frequency_weighting.unwrap_or(d.frequency_weighting),
        ..d
    })
}

/// The params of any model class.
fn extract_params(model: &Bound<'_, PyAny>) -> PyResult<Params> {
    Ok(*crate::models::extract_model("car", model)?.params())
}

/// The largest relative error of the design's Wk filter against ISO 2631-1's table
/// over ``[lo, hi]`` Hz, and the frequency where it is (Hz).
#[pyfunction]
fn wk_filter_error(lo: f64, hi: f64) -> (f64, f64) {
    suspctl_design::laws::ride::wk_filter_error(lo, hi)
}

/// The design's ISO 2631-1 Wk filter ``(A, B, C)`` (4 states, no feedthrough).
#[pyfunction]
fn wk_filter<'py>(py: Python<'py>) -> (Mat<'py>, Mat<'py>, Mat<'py>) {
    let (a, b, c) = suspctl_design::laws::ride::wk_filter();
    (to_numpy(py, &a), to_numpy(py, &b), to_numpy(py, &c))
}

/// `G_d(n_0)` (m^3) of an ISO 8608 class.
#[pyfunction]
fn iso8608_gd(road_class: char) -> PyResult<f64> {
    suspctl_design::laws::ride::iso8608_gd(road_class).map_err(py_err)
}

/// Registers the class and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRide>()?;
    m.add_function(wrap_pyfunction!(design_ride, m)?)?;
    m.add_function(wrap_pyfunction!(iso8608_gd, m)?)?;
    m.add_function(wrap_pyfunction!(wk_filter_error, m)?)?;
    m.add_function(wrap_pyfunction!(wk_filter, m)?)?;
    Ok(())
}
