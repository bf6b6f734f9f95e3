//! The damper a car carries (public classes: ``suspctl.IdealDamper``,
//! ``suspctl.ValveDamper``, ``suspctl.MrDamper``).

use crate::convert::{count, matrix, rows_to_numpy, vector};
use crate::errors::py_err;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use std::sync::Arc;
use suspctl_design::damper::{DamperModel, DamperOptions, ValveDamper};

/// A car's damper (public classes: ``suspctl.IdealDamper``, ``suspctl.ValveDamper``, ``suspctl.MrDamper``).
#[pyclass(name = "Damper", module = "suspctl._suspctl", frozen)]
#[derive(Clone)]
pub struct PyDamper {
    /// The Rust damper.
    pub inner: DamperModel,
}

fn valve(d: ValveDamper) -> PyDamper {
    PyDamper {
        inner: DamperModel::Valve(Arc::new(d)),
    }
}

#[pymethods]
impl PyDamper {
    #[staticmethod]
    fn ideal() -> Self {
        Self {
            inner: DamperModel::Ideal,
        }
    }
    #[staticmethod]
    #[pyo3(signature = (velocities, currents, forces, fail_safe, tau, dead_time))]
    fn valve(
        velocities: &Bound<'_, PyAny>,
        currents: &Bound<'_, PyAny>,
        forces: &Bound<'_, PyAny>,
        fail_safe: f64,
        tau: Option<f64>,
        dead_time: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let f = matrix("forces", forces)?;
        let rows: Vec<Vec<f64>> = f.row_iter().map(|r| r.iter().copied().collect()).collect();
        let o = options(None, None, tau, dead_time)?;
        ValveDamper::new(
            vector("velocities", velocities)?,
            vector("currents", currents)?,
            &rows,
            fail_safe,
            o.tau(),
            o.dead_time(),
        )
        .map(valve)
        .map_err(py_err)
    }
    #[staticmethod]
    #[pyo3(signature = (text, fail_safe, tau, dead_time))]
    fn from_csv(
        text: &str,
        fail_safe: f64,
        tau: Option<f64>,
        dead_time: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let o = options(None, None, tau, dead_time)?;
        ValveDamper::from_csv(text, fail_safe, o.tau(), o.dead_time())
            .map(valve)
            .map_err(py_err)
    }
    #[staticmethod]
    #[pyo3(signature = (f_min, f_max, tau, dead_time))]
    fn cdc(
        f_min: Option<f64>,
        f_max: Option<f64>,
        tau: Option<f64>,
        dead_time: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        options(f_min, f_max, tau, dead_time)?
            .cdc()
            .map(valve)
            .map_err(py_err)
    }
    #[staticmethod]
    #[pyo3(signature = (f_min, f_max, tau, dead_time))]
    fn linear(
        f_min: Option<f64>,
        f_max: Option<f64>,
        tau: Option<f64>,
        dead_time: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        options(f_min, f_max, tau, dead_time)?
            .linear()
            .map(valve)
            .map_err(py_err)
    }
    #[staticmethod]
    #[pyo3(signature = (f_min, f_max, ecu))]
    fn mr(
        f_min: Option<f64>,
        f_max: Option<f64>,
        ecu: Option<&Bound<'_, PyDamper>>,
    ) -> PyResult<Self> {
        let ecu = ecu
            .map(|d| d.get().inner.require_valve("ecu").cloned())
            .transpose()
            .map_err(py_err)?;
        options(f_min, f_max, None, None)?
            .mr(ecu)
            .map(|m| Self {
                inner: DamperModel::Mr(Arc::new(m)),
            })
            .map_err(py_err)
    }
    #[pyo3(signature = (tau, dead_time))]
    fn with_lag(&self, tau: Option<f64>, dead_time: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let o = options(None, None, tau, dead_time)?;
        let v = self.inner.require_valve("with_lag").map_err(py_err)?;
        v.with_lag(o.tau(), o.dead_time())
            .map(valve)
            .map_err(py_err)
    }
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.name()
    }
    #[getter]
    fn tau(&self) -> Option<f64> {
        self.inner.valve_only().map(ValveDamper::tau)
    }
    #[getter]
    fn dead_time(&self) -> Option<usize> {
        self.inner.valve_only().map(ValveDamper::dead_time)
    }
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .ecu_map()
            .map(|v| v.map().velocities().to_vec().into_pyarray(py))
    }
    #[getter]
    fn currents<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .ecu_map()
            .map(|v| v.map().currents().to_vec().into_pyarray(py))
    }
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.inner.ecu_map().map(|v| rows_to_numpy(py, &v.rows()))
    }
    #[getter]
    fn fail_safe(&self) -> Option<f64> {
        self.inner.ecu_map().map(|v| v.map().fail_safe())
    }
    #[getter]
    fn ecu(&self) -> Option<Self> {
        match &self.inner {
            DamperModel::Mr(m) => Some(valve(m.ecu.clone())),
            _ => None,
        }
    }
    #[getter]
    fn voltage_max(&self) -> Option<f64> {
        match &self.inner {
            DamperModel::Mr(m) => Some(m.mr.voltage_max),
            _ => None,
        }
    }
    #[getter]
    fn force_scale(&self) -> Option<f64> {
        match &self.inner {
            DamperModel::Mr(m) => Some(m.mr.force_scale),
            _ => None,
        }
    }
    fn force(&self, v: f64, current: f64) -> PyResult<f64> {
        Ok(self
            .inner
            .require_valve("force")
            .map_err(py_err)?
            .map()
            .force(v, current))
    }
    fn current(&self, force: f64, v: f64) -> PyResult<f64> {
        let tol = suspctl_core::Damper::<f64>::DEFAULT_RATE_TOLERANCE;
        Ok(self
            .inner
            .require_valve("current")
            .map_err(py_err)?
            .map()
            .current(force, v, tol))
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyDamper>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }
}

/// The options as the design crate takes them (the dead time a count).
fn options(
    f_min: Option<f64>,
    f_max: Option<f64>,
    tau: Option<f64>,
    dead_time: Option<&Bound<'_, PyAny>>,
) -> PyResult<DamperOptions> {
    let dead_time = dead_time
        .map(|d| count("dead_time", d, 0, ValveDamper::MAX_DEAD_TIME))
        .transpose()?;
    Ok(DamperOptions {
        f_min,
        f_max,
        tau,
        dead_time,
    })
}

/// Registers the damper class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDamper>()
}
