//! Python classes for designed controllers (OGS, dVSC): conversion only.

use crate::convert::{
    complex_to_numpy, matrix, maybe_count, points, rows_to_numpy, to_numpy, vector,
};
use crate::errors::py_err;
use crate::models::extract_model;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use suspctl_design::export::Design;
use suspctl_design::geometry::Polytope;
use suspctl_design::laws::{self, DvscOptions, DvscTime, OgsOptions};

fn vec_rows(v: &[nalgebra::DVector<f64>]) -> Vec<Vec<f64>> {
    v.iter().map(|k| k.iter().copied().collect()).collect()
}

/// The methods every designed OGS and dVSC class shares, plus its own.
macro_rules! controller_methods {
    ($ty:ident, { $($extra:tt)* }) => {
        #[pymethods]
        impl $ty {
            /// ``(u, region)`` at state ``x``: force in N and the 1-based region
            /// (0 if ``x`` is outside every region: outermost gain, saturated).
            fn evaluate(&self, x: &Bound<'_, PyAny>) -> PyResult<(f64, usize)> {
                let e = self.inner.law.evaluate(&vector("x", x)?).map_err(py_err)?;
                Ok((e.u, e.region))
            }
            /// Gains as an (m, n) array (``u = -k x``, N per state unit).
            #[getter]
            fn gains<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
                rows_to_numpy(py, &vec_rows(self.inner.law.gains()))
            }
            /// The controller as a table blob (see ``suspctl.load_table``).
            #[pyo3(signature = (dtype, mode, W, V))]
            #[allow(non_snake_case)]
            fn to_bytes<'py>(&self, py: Python<'py>, dtype: &str, mode: Option<&str>, W: Option<&Bound<'py, PyAny>>, V: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyBytes>> {
                let request = crate::tables::request(dtype, mode, W, V, None, None, false)?;
                crate::tables::to_bytes(py, || self.inner.table(&request))
            }
            $($extra)*
        }
    };
}

/// An OGS design (public class: ``suspctl.OgsController``).
#[pyclass(name = "OgsController", module = "suspctl._suspctl", frozen)]
pub struct PyOgs {
    /// The design, with its model and observer.
    pub inner: Design<laws::Ogs>,
}

controller_methods!(PyOgs, {
    /// Weights ``rho_i``.
    #[getter]
    fn rhos(&self) -> Vec<f64> {
        self.inner.law.rhos().to_vec()
    }
    /// Regions as a list of ``(A, b)`` with ``Gamma_i = {x : A x <= b}`` (unit-norm rows).
    #[getter]
    fn regions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for r in self.inner.law.regions() {
            out.append((
                to_numpy(py, r.a()),
                r.b().iter().copied().collect::<Vec<_>>(),
            ))?;
        }
        Ok(out)
    }
    /// Design report: rows per region, MOAS horizons, consecutive nesting.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let law = &self.inner.law;
        let d = PyDict::new(py);
        d.set_item("regions", law.regions().len())?;
        d.set_item(
            "rows",
            law.regions().iter().map(Polytope::rows).collect::<Vec<_>>(),
        )?;
        d.set_item("horizons", law.horizons().to_vec())?;
        d.set_item("nested", law.nested().to_vec())?;
        d.set_item("u_max", law.u_max())?;
        crate::records::record("OgsReport", d)
    }
    /// Vertices (k, 2) of region ``i`` (1-based) cut with the coordinates
    /// ``fixed`` ``(index, value)`` held; 2 free coordinates must remain.
    #[pyo3(signature = (i, fixed))]
    fn cut_vertices<'py>(
        &self,
        py: Python<'py>,
        i: &Bound<'py, PyAny>,
        fixed: Option<Vec<(usize, f64)>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let regions: Vec<&Polytope> = self.inner.law.regions().iter().collect();
        Ok(rows_to_numpy(
            py,
            &crate::convert::cut_vertices(&regions, i, fixed)?,
        ))
    }
});

/// A dVSC design (public class: ``suspctl.DvscController``).
#[pyclass(name = "DvscController", module = "suspctl._suspctl", frozen)]
pub struct PyDvsc {
    /// The design, with its model and observer.
    pub inner: Design<laws::Dvsc>,
}

controller_methods!(PyDvsc, {
    /// Ellipsoid shapes ``R_p`` as a list of (n, n) arrays.
    #[getter]
    fn shapes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.inner.law.shapes().iter().map(|r| to_numpy(py, r)))
    }
    /// Levels ``c_p`` (eq. 20).
    #[getter]
    fn levels(&self) -> Vec<f64> {
        self.inner.law.levels().to_vec()
    }
    /// ``Q_1`` of the Lyapunov equations.
    #[getter]
    fn q1<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, self.inner.law.q1())
    }
    /// Poles of each subcontroller (continuous: s-plane; discrete: z-plane).
    #[getter]
    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(
            py,
            self.inner
                .law
                .poles()
                .iter()
                .map(|p| complex_to_numpy(py, p)),
        )
    }
    /// Design report: time domain, nesting eigenvalues (22), sampled-loop checks.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let law = &self.inner.law;
        let d = PyDict::new(py);
        let sampled = law.sampled();
        d.set_item("time", law.time().name())?;
        d.set_item("nesting_min_eig", law.nesting().to_vec())?;
        d.set_item("nested", law.nested())?;
        d.set_item(
            "sampled_spectral_radius",
            sampled
                .iter()
                .map(|s| s.spectral_radius)
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "sampled_lyapunov_increase",
            sampled
                .iter()
                .map(|s| s.lyapunov_increase)
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "sampled_ok",
            sampled.iter().map(|s| s.ok()).collect::<Vec<_>>(),
        )?;
        d.set_item("u_max", law.u_max())?;
        crate::records::record("DvscReport", d)
    }
});

/// Designs OGS (see the Python wrapper ``suspctl.design_ogs`` for the docs).
#[pyfunction]
#[pyo3(signature = (model, Q, R, m, rho, rho_range, cover, last_cover, margin, state_constraints))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn design_ogs(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    Q: Option<&Bound<'_, PyAny>>,
    R: Option<f64>,
    m: Option<&Bound<'_, PyAny>>,
    rho: Option<&Bound<'_, PyAny>>,
    rho_range: Option<(f64, f64)>,
    cover: Option<&Bound<'_, PyAny>>,
    last_cover: Option<&Bound<'_, PyAny>>,
    margin: Option<f64>,
    state_constraints: Option<(Bound<'_, PyAny>, Bound<'_, PyAny>)>,
) -> PyResult<PyOgs> {
    let model = extract_model("model", model)?;
    let state_constraints = match state_constraints {
        Some((a, b)) => {
            let a = matrix("state_constraints[0]", &a)?;
            let b = nalgebra::DVector::from_vec(vector("state_constraints[1]", &b)?);
            Some(Polytope::new(a, b).map_err(py_err)?)
        }
        None => None,
    };
    let options = OgsOptions {
        q: Q.map(|q| matrix("Q", q)).transpose()?,
        r: R,
        m: maybe_count("m", m, 0, usize::MAX)?,
        rho: rho.map(|r| vector("rho", r)).transpose()?,
        rho_range,
        cover: cover.map(|c| points("cover", c)).transpose()?,
        last_cover: last_cover.map(|c| points("last_cover", c)).transpose()?,
        margin,
        state_constraints,
    };
    let settings = options.settings(model.as_ref()).map_err(py_err)?;
    let law = crate::errors::interruptible(py, || laws::design_ogs(model.as_ref(), &settings))?;
    Ok(PyOgs {
        inner: Design::paper(law, model),
    })
}

/// Designs dVSC (see the Python wrapper ``suspctl.design_dvsc`` for the docs).
#[pyfunction]
#[pyo3(signature = (model, poles, h, m, R1, time))]
#[allow(non_snake_case)]
pub fn design_dvsc(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    poles: Option<&Bound<'_, PyAny>>,
    h: Option<f64>,
    m: Option<&Bound<'_, PyAny>>,
    R1: Option<&Bound<'_, PyAny>>,
    time: Option<&str>,
) -> PyResult<PyDvsc> {
    let model = extract_model("model", model)?;
    let options = DvscOptions {
        poles: poles.map(crate::convert::complex_vector).transpose()?,
        h,
        m: maybe_count("m", m, 0, usize::MAX)?,
        r1: R1.map(|r| matrix("R1", r)).transpose()?,
        time: time.map(DvscTime::from_name).transpose().map_err(py_err)?,
    };
    let settings = options.settings(model.as_ref()).map_err(py_err)?;
    let law = crate::errors::interruptible(py, || laws::design_dvsc(model.as_ref(), &settings))?;
    Ok(PyDvsc {
        inner: Design::paper(law, model),
    })
}

/// Searches a dVSC ``R_1`` (see the Python wrapper ``suspctl.search_r1``), as an ``R1Search``.
#[pyfunction]
#[pyo3(signature = (model, cover, time, max_rounds))]
pub fn search_r1<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    cover: &Bound<'py, PyAny>,
    time: Option<&str>,
    max_rounds: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let model = extract_model("model", model)?;
    let cover = points("cover", cover)?;
    let time = time
        .map(DvscTime::from_name)
        .transpose()
        .map_err(py_err)?
        .unwrap_or_default();
    let max_rounds = maybe_count("max_rounds", max_rounds, 0, usize::MAX)?;
    #[cfg(feature = "sdp")]
    {
        let s = laws::DvscSettings::paper(model.as_ref(), time).map_err(py_err)?;
        let search = laws::R1Search::new(cover, max_rounds);
        let rounds = search.max_rounds;
        let out = py
            .detach(|| laws::search_r1(model.as_ref(), &s, &search))
            .map_err(py_err)?;
        let d = PyDict::new(py);
        match out {
            laws::R1Outcome::Found { r1, rounds } => {
                d.set_item("R1", to_numpy(py, &r1))?;
                d.set_item("rounds", rounds)?;
                d.set_item("reason", py.None())?;
            }
            laws::R1Outcome::NotFound(why) => {
                d.set_item("R1", py.None())?;
                d.set_item("rounds", rounds)?;
                d.set_item("reason", why)?;
            }
        }
        crate::records::record("R1Search", d)
    }
    #[cfg(not(feature = "sdp"))]
    {
        let _ = (py, model, cover, time, max_rounds);
        Err(crate::errors::needs_sdp("search_r1"))
    }
}

/// Registers the OGS and dVSC classes and designs.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyOgs>()?;
    m.add_class::<PyDvsc>()?;
    m.add_function(wrap_pyfunction!(design_ogs, m)?)?;
    m.add_function(wrap_pyfunction!(design_dvsc, m)?)?;
    m.add_function(wrap_pyfunction!(search_r1, m)?)?;
    Ok(())
}
