//! The laws that are not designs: a passive damper, the semiactive laws in
//! cars today, and clipped linear state feedback.

use crate::convert::{matrix, to_numpy};
use crate::errors::py_err;
use crate::models::extract_model;
use numpy::PyArray2;
use pyo3::prelude::*;
use suspctl_design as design;

/// A passive damper (public class: ``suspctl.Passive``).
#[pyclass(name = "Passive", module = "suspctl._suspctl", frozen)]
#[derive(Clone)]
pub struct PyPassive {
    pub inner: design::laws::Passive,
}

#[pymethods]
impl PyPassive {
    #[new]
    fn new(f: f64) -> PyResult<Self> {
        Ok(Self {
            inner: design::laws::Passive::new(f).map_err(py_err)?,
        })
    }
    #[getter]
    fn f(&self) -> f64 {
        self.inner.f()
    }
    fn __repr__(&self) -> String {
        format!("Passive(f={})", self.inner.f())
    }
}

/// A semiactive law used in cars today (public class: ``suspctl.SemiactiveLaw``).
#[pyclass(name = "SemiactiveLaw", module = "suspctl._suspctl", frozen)]
#[derive(Clone)]
pub struct PySemiactive {
    pub inner: design::laws::Semiactive,
}

#[pymethods]
impl PySemiactive {
    #[new]
    #[pyo3(signature = (model, kind, c_sky, c_ground, alpha, crossover))]
    fn new(
        model: &Bound<'_, PyAny>,
        kind: &str,
        c_sky: Option<f64>,
        c_ground: Option<f64>,
        alpha: Option<f64>,
        crossover: Option<f64>,
    ) -> PyResult<Self> {
        let model = extract_model("model", model)?;
        let gains = design::laws::SemiactiveGains {
            c_sky,
            c_ground,
            alpha,
            crossover,
        };
        let kind = design::laws::SemiactiveKind::from_name(kind, gains).map_err(py_err)?;
        Ok(Self {
            inner: design::laws::Semiactive::new(model.as_ref(), kind).map_err(py_err)?,
        })
    }
    fn __repr__(&self) -> String {
        let kind = self.inner.kind();
        let args: String = kind
            .gains()
            .named()
            .iter()
            .filter_map(|(n, v)| v.map(|v| format!(", {n}={v:?}")))
            .collect();
        format!("SemiactiveLaw(kind='{}'{args})", kind.name())
    }
}

/// Clipped linear state feedback (public class: ``suspctl.ClippedLqr``).
#[pyclass(name = "ClippedLqr", module = "suspctl._suspctl", frozen)]
#[derive(Clone)]
pub struct PyClippedLqr {
    pub inner: design::laws::ClippedLqr,
}

#[pymethods]
impl PyClippedLqr {
    #[new]
    #[allow(non_snake_case)]
    fn new(K: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self {
            inner: design::laws::ClippedLqr::new(matrix("K", K)?).map_err(py_err)?,
        })
    }
    /// Discrete LQR on the model's discretisation.
    #[staticmethod]
    #[pyo3(name = "design", signature = (model, Q, R))]
    #[allow(non_snake_case)]
    fn design_py(
        py: Python<'_>,
        model: &Bound<'_, PyAny>,
        Q: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let model = extract_model("model", model)?;
        let (q, r) = (matrix("Q", Q)?, matrix("R", R)?);
        let inner = py
            .detach(|| design::laws::ClippedLqr::design(model.as_ref(), &q, &r))
            .map_err(py_err)?;
        Ok(Self { inner })
    }
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, self.inner.k())
    }
}

/// Registers the law classes.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPassive>()?;
    m.add_class::<PyClippedLqr>()?;
    m.add_class::<PySemiactive>()?;
    Ok(())
}
