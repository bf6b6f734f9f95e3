//! Python classes for the quarter-car models and the control laws.

use crate::convert::to_numpy;
use crate::errors::py_err;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;
use suspctl_design as design;
use suspctl_design::{Model, Params};

fn params_dict<'py>(py: Python<'py>, p: &Params) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("wheel_mass", p.wheel_mass)?;
    d.set_item("body_mass", p.body_mass)?;
    d.set_item("tyre_stiffness", p.tyre_stiffness)?;
    d.set_item("spring_stiffness", p.spring_stiffness)?;
    d.set_item("sample_time", p.sample_time)?;
    d.set_item("u_max", p.u_max)?;
    d.set_item("f_min", p.f_min)?;
    d.set_item("f_max", p.f_max)?;
    d.set_item("travel_limit", p.travel_limit)?;
    d.set_item("end_stop_stiffness", p.end_stop_stiffness)?;
    Ok(d)
}

/// One Python class per model type, sharing every method.
macro_rules! model_class {
    ($py:ident, $rust:ty, $name:literal, $doc:expr, { $($extra:tt)* }) => {
        #[doc = $doc]
        #[pyclass(name = $name, module = "suspctl._suspctl", frozen)]
        #[derive(Clone)]
        pub struct $py {
            /// The Rust model.
            pub inner: $rust,
        }

        #[pymethods]
        impl $py {
            #[new]
            #[pyo3(signature = (wheel_mass, body_mass, tyre_stiffness, spring_stiffness,
                                sample_time, u_max, f_min, f_max, travel_limit, end_stop_stiffness, damper))]
            #[allow(clippy::too_many_arguments)]
            fn new(
                wheel_mass: Option<f64>,
                body_mass: Option<f64>,
                tyre_stiffness: Option<f64>,
                spring_stiffness: Option<f64>,
                sample_time: Option<f64>,
                u_max: Option<f64>,
                f_min: Option<f64>,
                f_max: Option<f64>,
                travel_limit: Option<f64>,
                end_stop_stiffness: Option<f64>,
                damper: Option<&Bound<'_, crate::dampers::PyDamper>>,
            ) -> PyResult<Self> {
                let p = design::ParamOverrides { wheel_mass, body_mass, tyre_stiffness, spring_stiffness, sample_time, u_max, f_min, f_max, travel_limit, end_stop_stiffness }.params().map_err(py_err)?;
                let mut inner = <$rust>::new(p).map_err(py_err)?;
                if let Some(d) = damper {
                    inner.damper = d.get().inner.clone();
                }
                Ok(Self { inner })
            }
            /// The damper the car carries.
            #[getter]
            fn damper(&self) -> crate::dampers::PyDamper {
                crate::dampers::PyDamper { inner: self.inner.damper.clone() }
            }
            #[getter(A)]
            fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
                to_numpy(py, &self.inner.a())
            }
            #[getter(B)]
            fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
                to_numpy(py, &self.inner.b())
            }
            #[getter(C)]
            fn c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
                to_numpy(py, &self.inner.c())
            }
            /// Road input matrix ``E`` (n x 1; ``x' = A x + B u + E w``, ``w`` the
            /// road displacement in m or its velocity in m/s, see ``road_enters``), or None.
            #[getter(E)]
            fn e<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
                self.inner.road_input().map(|e| to_numpy(py, e.e()))
            }
            /// What ``E`` multiplies: ``"displacement"`` (m), ``"velocity"`` (m/s), or None without a road.
            #[getter]
            fn road_enters(&self) -> Option<&'static str> {
                self.inner.road_input().map(|e| match e {
                    design::RoadInput::Displacement(_) => "displacement",
                    design::RoadInput::Velocity(_) => "velocity",
                })
            }
            /// Dynamic tyre load ``l x + g r`` (N, r the road displacement in m) as
            /// ``(l, g)``: ``l`` (1 x n) and ``g`` (N/m); None without a tyre.
            #[getter]
            fn tyre_load<'py>(&self, py: Python<'py>) -> Option<(Bound<'py, PyArray2<f64>>, f64)> {
                self.inner.tyre_load().map(|(l, g)| (to_numpy(py, &l), g))
            }
            /// Rows ``(c_d, c_v)`` (1 x n each): deflection (m) and its rate (m/s).
            #[getter]
            fn deflection_rows<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>) {
                let (cd, cv) = self.inner.deflection_rows();
                (to_numpy(py, &cd), to_numpy(py, &cv))
            }
            #[getter]
            fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                params_dict(py, &self.inner.params)
            }
            #[getter]
            fn order(&self) -> usize {
                self.inner.order()
            }
            #[getter]
            fn x0(&self) -> Vec<f64> {
                self.inner.x0()
            }
            fn discretize<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
                let (g, h) = self.inner.discretize().map_err(py_err)?;
                Ok((to_numpy(py, &g), to_numpy(py, &h)))
            }
            fn passive_a<'py>(&self, py: Python<'py>, f: f64) -> Bound<'py, PyArray2<f64>> {
                to_numpy(py, &self.inner.passive_a(f))
            }
            fn __repr__(&self) -> String {
                let p = &self.inner.params;
                format!(
                    "{}(wheel_mass={}, body_mass={}, tyre_stiffness={}, spring_stiffness={}, sample_time={}, u_max={}, f_min={}, f_max={}, travel_limit={}, end_stop_stiffness={})",
                    $name, p.wheel_mass, p.body_mass, p.tyre_stiffness, p.spring_stiffness, p.sample_time, p.u_max, p.f_min, p.f_max, p.travel_limit, p.end_stop_stiffness
                )
            }
            $($extra)*
        }
    };
}

model_class!(
    PyQuarterCar4,
    design::QuarterCar4,
    "QuarterCar4",
    "The 4th-order quarter car (public class: ``suspctl.QuarterCar4``).",
    {}
);
model_class!(
    PyQuarterCar4Ride,
    design::QuarterCar4Ride,
    "QuarterCar4Ride",
    "The 4th-order quarter car in ride coordinates (public class: ``suspctl.QuarterCar4Ride``).",
    {}
);
model_class!(
    PyQuarterCar2,
    design::QuarterCar2,
    "QuarterCar2",
    "The 2nd-order model (public class: ``suspctl.QuarterCar2``).",
    {}
);

pub use suspctl_design::export::ModelArc;

/// Extracts the model argument `name` (QuarterCar4, QuarterCar4Ride or QuarterCar2).
pub fn extract_model(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<ModelArc> {
    if let Ok(m) = obj.cast::<PyQuarterCar4>() {
        return Ok(Arc::new(m.get().inner.clone()));
    }
    if let Ok(m) = obj.cast::<PyQuarterCar4Ride>() {
        return Ok(Arc::new(m.get().inner.clone()));
    }
    if let Ok(m) = obj.cast::<PyQuarterCar2>() {
        return Ok(Arc::new(m.get().inner.clone()));
    }
    Err(crate::errors::wrong_type(
        name,
        "a suspctl.QuarterCar4, QuarterCar4Ride or QuarterCar2",
    ))
}

/// Registers the model classes.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyQuarterCar4>()?;
    m.add_class::<PyQuarterCar4Ride>()?;
    m.add_class::<PyQuarterCar2>()?;
    Ok(())
}
