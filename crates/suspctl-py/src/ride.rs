//! Designs for the road (`suspctl_design::laws::ride`): the option groups
//! (cost weights, observer, each method's own), the clipped LQR's class and
//! `design_ride`; conversion only.

use crate::controllers::{PyDvsc, PyOgs};
use crate::convert::{maybe_count, to_numpy, vector};
use crate::empc::PyEmpc;
use crate::errors::py_err;
use crate::laws::PyClippedLqr;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use suspctl_design::laws::ride::{
    self, Accelerometers, RideDesign, RideDvscOptions, RideEmpcOptions, RideLqr, RideLqrOptions,
    RideMethod, RideObserver, RideOgsOptions, RideWeights,
};
use suspctl_design::QuarterCar4Ride;

/// A numpy matrix handed to Python.
type Mat<'py> = Bound<'py, PyArray2<f64>>;

/// The ride cost's weights (public class: ``suspctl.RideWeights``).
#[pyclass(name = "RideWeights", module = "suspctl._suspctl", frozen)]
#[derive(Clone)]
pub struct PyRideWeights {
    inner: RideWeights,
}

#[pymethods]
impl PyRideWeights {
    #[new]
    #[pyo3(signature = (road_holding, travel, force))]
    fn new(road_holding: Option<f64>, travel: Option<f64>, force: Option<f64>) -> PyResult<Self> {
        let inner = RideWeights::new(road_holding, travel, force);
        inner.validate().map_err(py_err)?;
        Ok(Self { inner })
    }
    #[getter]
    fn road_holding(&self) -> f64 {
        self.inner.road_holding
    }
    #[getter]
    fn travel(&self) -> f64 {
        self.inner.travel
    }
    #[getter]
    fn force(&self) -> f64 {
        self.inner.force
    }
}

/// The road and sensors a ride design's observer expects (public class: ``suspctl.RideObserver``).
#[pyclass(name = "RideObserver", module = "suspctl._suspctl", frozen)]
#[derive(Clone)]
pub struct PyRideObserver {
    inner: RideObserver,
}

#[pymethods]
impl PyRideObserver {
    #[new]
    #[pyo3(signature = (road_class, speed, measurement_std, force_std, sensors, accelerometer_std))]
    fn new(
        road_class: Option<&str>,
        speed: Option<f64>,
        measurement_std: Option<[f64; 2]>,
        force_std: Option<f64>,
        sensors: Option<Vec<String>>,
        accelerometer_std: Option<f64>,
    ) -> PyResult<Self> {
        let accelerometers = sensors
            .map(|names| Accelerometers::from_names(&names))
            .transpose()
            .map_err(py_err)?
            .unwrap_or_default();
        let inner = RideObserver {
            road_class: road_class.map(crate::convert::road_class).transpose()?,
            speed,
            measurement_std,
            force_std,
            accelerometers,
            accelerometer_std,
        };
        inner.validate().map_err(py_err)?;
        Ok(Self { inner })
    }
    #[getter]
    fn road_class(&self) -> String {
        self.inner.road_class().to_string()
    }
    #[getter]
    fn speed(&self) -> f64 {
        self.inner.speed()
    }
    #[getter]
    fn measurement_std(&self) -> (f64, f64) {
        let [d, v] = self.inner.measurement_std();
        (d, v)
    }
    #[getter]
    fn force_std(&self) -> f64 {
        self.inner.force_std()
    }
    #[getter]
    fn accelerometer_std(&self) -> f64 {
        self.inner.accelerometer_std()
    }
    #[getter]
    fn sensors(&self) -> Vec<&'static str> {
        self.inner.sensors().iter().map(|s| s.name()).collect()
    }
    #[getter]
    fn road_velocity_intensity(&self) -> PyResult<f64> {
        self.inner.road_velocity_intensity().map_err(py_err)
    }
}

/// The clipped LQR method (public class: ``suspctl.RideLqr``).
#[pyclass(name = "RideLqr", module = "suspctl._suspctl", frozen)]
#[derive(Clone)]
pub struct PyRideLqrMethod {
    inner: RideLqrOptions,
}

#[pymethods]
impl PyRideLqrMethod {
    #[new]
    #[pyo3(signature = (frequency_weighting))]
    fn new(frequency_weighting: Option<bool>) -> Self {
        Self {
            inner: RideLqrOptions {
                frequency_weighting,
            },
        }
    }
    #[getter]
    fn frequency_weighting(&self) -> bool {
        self.inner.frequency_weighting()
    }
}

/// The ride OGS method (public class: ``suspctl.RideOgs``).
#[pyclass(name = "RideOgs", module = "suspctl._suspctl", frozen)]
#[derive(Clone)]
pub struct PyRideOgsMethod {
    inner: RideOgsOptions,
}

#[pymethods]
impl PyRideOgsMethod {
    #[new]
    #[pyo3(signature = (m, rho_1))]
    fn new(m: Option<&Bound<'_, PyAny>>, rho_1: Option<f64>) -> PyResult<Self> {
        let inner = RideOgsOptions {
            m: maybe_count("m", m, 0, usize::MAX)?,
            rho_1,
        };
        inner.validate().map_err(py_err)?;
        Ok(Self { inner })
    }
    #[getter]
    fn m(&self) -> usize {
        self.inner.m()
    }
    #[getter]
    fn rho_1(&self) -> f64 {
        self.inner.rho_1()
    }
}

/// The ride dVSC method (public class: ``suspctl.RideDvsc``).
#[pyclass(name = "RideDvsc", module = "suspctl._suspctl", frozen)]
#[derive(Clone)]
pub struct PyRideDvscMethod {
    inner: RideDvscOptions,
}

#[pymethods]
impl PyRideDvscMethod {
    #[new]
    #[pyo3(signature = (m, h))]
    fn new(m: Option<&Bound<'_, PyAny>>, h: Option<f64>) -> PyResult<Self> {
        let inner = RideDvscOptions {
            m: maybe_count("m", m, 0, usize::MAX)?,
            h,
        };
        inner.validate().map_err(py_err)?;
        Ok(Self { inner })
    }
    #[getter]
    fn m(&self) -> usize {
        self.inner.m()
    }
    #[getter]
    fn h(&self) -> f64 {
        self.inner.h()
    }
}

/// The ride explicit-MPC method (public class: ``suspctl.RideEmpc``).
#[pyclass(name = "RideEmpc", module = "suspctl._suspctl", frozen)]
#[derive(Clone)]
pub struct PyRideEmpcMethod {
    inner: RideEmpcOptions,
}

#[pymethods]
impl PyRideEmpcMethod {
    #[new]
    #[pyo3(signature = (horizon, terminal, max_regions, max_time, threads))]
    fn new(
        horizon: &Bound<'_, PyAny>,
        terminal: Option<&str>,
        max_regions: Option<&Bound<'_, PyAny>>,
        max_time: Option<f64>,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: RideEmpcOptions {
                horizon: crate::convert::count("horizon", horizon, 0, usize::MAX)?,
                terminal: crate::empc::terminal(terminal)?,
                mpqp: crate::empc::bounds(max_regions, max_time, threads)?,
            },
        })
    }
    #[getter]
    fn horizon(&self) -> usize {
        self.inner.horizon
    }
    #[getter]
    fn terminal(&self) -> &'static str {
        self.inner.terminal.unwrap_or_default().name()
    }
    #[getter]
    fn max_regions(&self) -> Option<usize> {
        self.inner.mpqp.max_regions
    }
    #[getter]
    fn max_time(&self) -> Option<f64> {
        self.inner.mpqp.max_time.map(|t| t.as_secs_f64())
    }
    #[getter]
    fn threads(&self) -> usize {
        self.inner.mpqp.threads
    }
}

/// The method argument as the design crate's [`RideMethod`].
fn method(obj: &Bound<'_, PyAny>) -> PyResult<RideMethod> {
    if let Ok(m) = obj.cast::<PyRideLqrMethod>() {
        return Ok(RideMethod::ClippedLqr(m.get().inner));
    }
    if let Ok(m) = obj.cast::<PyRideOgsMethod>() {
        return Ok(RideMethod::Ogs(m.get().inner));
    }
    if let Ok(m) = obj.cast::<PyRideDvscMethod>() {
        return Ok(RideMethod::Dvsc(m.get().inner));
    }
    if let Ok(m) = obj.cast::<PyRideEmpcMethod>() {
        return Ok(RideMethod::Empc(m.get().inner.clone()));
    }
    Err(crate::errors::wrong_type(
        "method",
        "a suspctl.RideLqr, RideOgs, RideDvsc or RideEmpc",
    ))
}

/// A clipped LQR for the road (public class: ``suspctl.RideController``).
#[pyclass(name = "RideController", module = "suspctl._suspctl", frozen)]
pub struct PyRide {
    inner: RideLqr,
}

#[pymethods]
impl PyRide {
    /// Gain row ``K`` (1 x n), ``u = -K x`` in ride coordinates, N per state unit.
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> Mat<'py> {
        to_numpy(py, self.inner.k())
    }
    /// Observer gain ``L`` (n x p, a column per sensor), filter form.
    #[getter(L)]
    fn l<'py>(&self, py: Python<'py>) -> Mat<'py> {
        to_numpy(py, self.inner.gain())
    }
    /// The car (ride coordinates) it was designed on.
    #[getter]
    fn model(&self) -> crate::models::PyQuarterCar4Ride {
        crate::models::PyQuarterCar4Ride {
            inner: self.inner.plant().car.clone(),
        }
    }
    /// The state-feedback law on the ride state; an error for a Wk-weighted design.
    #[getter]
    fn law(&self) -> PyResult<PyClippedLqr> {
        Ok(PyClippedLqr {
            inner: self.inner.law().map_err(py_err)?,
        })
    }
    /// ``(u, region)`` at ride state ``x`` (unweighted designs): ``-K x`` in N and region 0.
    fn evaluate(&self, x: &Bound<'_, PyAny>) -> PyResult<(f64, usize)> {
        let law = self.inner.law().map_err(py_err)?;
        let u = law.force(&vector("x", x)?).map_err(py_err)?;
        Ok((u, suspctl_design::laws::OUTSIDE))
    }
    /// The table blob (one region holding ``K``, and the observer).
    #[pyo3(signature = (dtype, mode, W, V))]
    #[allow(non_snake_case)]
    fn to_bytes<'py>(
        &self,
        py: Python<'py>,
        dtype: &str,
        mode: Option<&str>,
        W: Option<&Bound<'py, PyAny>>,
        V: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let request = crate::tables::request(dtype, mode, W, V, None, None, false)?;
        crate::tables::to_bytes(py, || self.inner.table(&request))
    }
    /// The design, as a ``RideReport``.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let r = self.inner.report().map_err(py_err)?;
        let d = PyDict::new(py);
        d.set_item("method", "clipped_lqr")?;
        d.set_item("road_holding", r.weights.road_holding)?;
        d.set_item("travel", r.weights.travel)?;
        d.set_item("force", r.weights.force)?;
        d.set_item("road_class", r.road_class.to_string())?;
        d.set_item("speed", r.speed)?;
        d.set_item("road_velocity_intensity", r.road_velocity_intensity)?;
        d.set_item("sensors", r.sensors)?;
        d.set_item("frequency_weighting", r.frequency_weighting)?;
        d.set_item("order", r.order)?;
        d.set_item("G", to_numpy(py, &r.g))?;
        d.set_item("H", to_numpy(py, &r.h))?;
        d.set_item("C", to_numpy(py, &r.c))?;
        d.set_item("D", r.d)?;
        d.set_item("Q", to_numpy(py, &r.cost.0))?;
        d.set_item("N", to_numpy(py, &r.cost.1))?;
        d.set_item("R", r.cost.2[(0, 0)])?;
        d.set_item("W", to_numpy(py, &r.noise.0))?;
        d.set_item("V", to_numpy(py, &r.noise.1))?;
        d.set_item("closed_loop_moduli", r.closed_loop_moduli)?;
        crate::records::record("RideReport", d)
    }
}

/// Designs `method` for the road on `model`'s parameters (see ``suspctl.design_ride``).
#[pyfunction]
#[pyo3(signature = (model, method, weights, observer, progress))]
fn design_ride(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    method: &Bound<'_, PyAny>,
    weights: Option<PyRef<'_, PyRideWeights>>,
    observer: Option<PyRef<'_, PyRideObserver>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Py<PyAny>> {
    let car = QuarterCar4Ride::riding(crate::models::extract_model("model", model)?.as_ref())
        .map_err(py_err)?;
    let method = self::method(method)?;
    let mut cb = crate::empc::reporter(progress);
    let weights = weights.map_or_else(RideWeights::default, |w| w.inner);
    let road = observer.map_or_else(RideObserver::default, |o| o.inner);
    let design = crate::errors::interruptible(py, || {
        ride::design_ride(&car, &weights, &road, &method, &mut cb)
    })?;
    Ok(match design {
        RideDesign::ClippedLqr(inner) => Py::new(py, PyRide { inner })?.into_any(),
        RideDesign::Ogs(inner) => Py::new(py, PyOgs { inner })?.into_any(),
        RideDesign::Dvsc(inner) => Py::new(py, PyDvsc { inner })?.into_any(),
        RideDesign::Empc(inner) => Py::new(py, PyEmpc { inner })?.into_any(),
    })
}

/// The largest relative error of the design's Wk filter against ISO 2631-1's table
/// over ``[lo, hi]`` Hz, and the frequency where it is (Hz).
#[pyfunction]
#[pyo3(signature = (lo, hi))]
fn wk_filter_error(lo: f64, hi: f64) -> (f64, f64) {
    ride::wk_filter_error(lo, hi)
}

/// The design's ISO 2631-1 Wk filter ``(A, B, C)`` (4 states, no feedthrough).
#[pyfunction]
fn wk_filter<'py>(py: Python<'py>) -> (Mat<'py>, Mat<'py>, Mat<'py>) {
    let (a, b, c) = ride::wk_filter();
    (to_numpy(py, &a), to_numpy(py, &b), to_numpy(py, &c))
}

/// `G_d(n_0)` (m^3) of an ISO 8608 class.
#[pyfunction]
#[pyo3(signature = (road_class))]
fn iso8608_gd(road_class: &str) -> PyResult<f64> {
    ride::iso8608_gd(crate::convert::road_class(road_class)?).map_err(py_err)
}

/// Registers the classes and functions, and ISO 8608's reference spatial frequency.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRide>()?;
    m.add_class::<PyRideWeights>()?;
    m.add_class::<PyRideObserver>()?;
    m.add_class::<PyRideLqrMethod>()?;
    m.add_class::<PyRideOgsMethod>()?;
    m.add_class::<PyRideDvscMethod>()?;
    m.add_class::<PyRideEmpcMethod>()?;
    m.add_function(wrap_pyfunction!(design_ride, m)?)?;
    m.add_function(wrap_pyfunction!(iso8608_gd, m)?)?;
    m.add_function(wrap_pyfunction!(wk_filter_error, m)?)?;
    m.add_function(wrap_pyfunction!(wk_filter, m)?)?;
    m.add("ISO8608_N0", ride::ISO8608_N0)?;
    Ok(())
}
