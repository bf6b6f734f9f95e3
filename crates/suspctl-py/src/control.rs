//! The control primitives: discretisation, LQR, Lyapunov equations, pole
//! placement, controllability tests, and the damper's force relation.

use crate::convert::{complex_to_numpy, matrix, to_numpy};
use crate::errors::{core_err, py_err};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use suspctl_core::Damper;
use suspctl_design::control::{self as control, C64};

type Mat<'py> = Bound<'py, PyArray2<f64>>;

/// Exact zero-order-hold discretisation (paper eq. 27); ``suspctl.zoh`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(name = "zoh")]
fn zoh_py<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    dt: f64,
) -> PyResult<(Mat<'py>, Mat<'py>)> {
    let (a, b) = (matrix("A", A)?, matrix("B", B)?);
    let (g, h) = py.detach(|| control::c2d(&a, &b, dt)).map_err(py_err)?;
    Ok((to_numpy(py, &g), to_numpy(py, &h)))
}

/// Discrete-time LQR (the public `suspctl.dlqr` documents it); `N` is `None` without a cross weight.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(name = "dlqr", signature = (G, H, Q, R, N))]
fn dlqr_py<'py>(
    py: Python<'py>,
    G: &Bound<'py, PyAny>,
    H: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: &Bound<'py, PyAny>,
    N: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Mat<'py>, Mat<'py>, Bound<'py, PyArray1<C64>>)> {
    let (g, h, q, r) = (
        matrix("G", G)?,
        matrix("H", H)?,
        matrix("Q", Q)?,
        matrix("R", R)?,
    );
    let n = N.map(|n| matrix("N", n)).transpose()?;
    let lqr = py
        .detach(|| match &n {
            Some(n) => control::dlqr_cross(&g, &h, &q, &r, n),
            None => control::dlqr(&g, &h, &q, &r),
        })
        .map_err(py_err)?;
    Ok((
        to_numpy(py, &lqr.k),
        to_numpy(py, &lqr.s),
        complex_to_numpy(py, &lqr.e),
    ))
}

/// Solve the continuous Lyapunov equation ``A X + X A' + Q = 0``; ``suspctl.lyap`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(name = "lyap")]
fn lyap_py<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
) -> PyResult<Mat<'py>> {
    let (a, q) = (matrix("A", A)?, matrix("Q", Q)?);
    let x = py.detach(|| control::lyap(&a, &q)).map_err(py_err)?;
    Ok(to_numpy(py, &x))
}

/// Solve the discrete Lyapunov equation ``A X A' - X + Q = 0``; ``suspctl.dlyap`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(name = "dlyap")]
fn dlyap_py<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
) -> PyResult<Mat<'py>> {
    let (a, q) = (matrix("A", A)?, matrix("Q", Q)?);
    let x = py.detach(|| control::dlyap(&a, &q)).map_err(py_err)?;
    Ok(to_numpy(py, &x))
}

/// Single-input pole placement: ``eig(A - B K) = poles``; ``suspctl.place`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(name = "place")]
fn place_py<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    poles: &Bound<'py, PyAny>,
) -> PyResult<Mat<'py>> {
    let (a, b) = (matrix("A", A)?, matrix("B", B)?);
    let p = crate::convert::complex_vector(poles)?;
    let k = py.detach(|| control::place(&a, &b, &p)).map_err(py_err)?;
    Ok(to_numpy(py, &k))
}

/// Controllability matrix ``[B, A B, ..., A^(n-1) B]``; ``suspctl.ctrb`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(name = "ctrb")]
fn ctrb_py<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
) -> PyResult<Mat<'py>> {
    Ok(to_numpy(
        py,
        &control::ctrb(&matrix("A", A)?, &matrix("B", B)?).map_err(py_err)?,
    ))
}

/// Observability matrix ``[C; C A; ...; C A^(n-1)]``; ``suspctl.obsv`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(name = "obsv")]
fn obsv_py<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    C: &Bound<'py, PyAny>,
) -> PyResult<Mat<'py>> {
    Ok(to_numpy(
        py,
        &control::obsv(&matrix("A", A)?, &matrix("C", C)?).map_err(py_err)?,
    ))
}

/// Whether (A, B) is controllable (PBH rank test via SVD); ``suspctl.is_controllable`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(name = "is_controllable")]
fn is_controllable_py(A: &Bound<'_, PyAny>, B: &Bound<'_, PyAny>) -> PyResult<bool> {
    control::is_controllable(&matrix("A", A)?, &matrix("B", B)?).map_err(py_err)
}

/// Whether (A, C) is observable (PBH rank test on the dual pair); ``suspctl.is_observable`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(name = "is_observable")]
fn is_observable_py(A: &Bound<'_, PyAny>, C: &Bound<'_, PyAny>) -> PyResult<bool> {
    control::is_observable(&matrix("A", A)?, &matrix("C", C)?).map_err(py_err)
}

/// Whether every unstable mode of (A, B) is controllable (PBH test); ``suspctl.is_stabilisable`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(name = "is_stabilisable", signature = (A, B, discrete))]
fn is_stabilisable_py(
    A: &Bound<'_, PyAny>,
    B: &Bound<'_, PyAny>,
    discrete: bool,
) -> PyResult<bool> {
    let domain = if discrete {
        control::Domain::Discrete
    } else {
        control::Domain::Continuous
    };
    control::is_stabilisable(&matrix("A", A)?, &matrix("B", B)?, domain).map_err(py_err)
}

/// Semiactive damper rule (paper eq. 28-29); ``suspctl.damper_coefficient`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(signature = (u, deflection, rate, spring_stiffness, f_min, f_max))]
fn damper_coefficient(
    u: f64,
    deflection: f64,
    rate: f64,
    spring_stiffness: f64,
    f_min: f64,
    f_max: f64,
) -> PyResult<f64> {
    let d = Damper::new(spring_stiffness, f_min, f_max).map_err(core_err)?;
    d.coefficient(u, deflection, rate).map_err(core_err)
}

/// Force of the spring and a damper set to ``f``: ``-(k d + f v)``; ``suspctl.damper_force`` documents it.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(signature = (f, deflection, rate, spring_stiffness))]
fn damper_force(f: f64, deflection: f64, rate: f64, spring_stiffness: f64) -> PyResult<f64> {
    suspctl_core::spring_damper_force(spring_stiffness, f, deflection, rate).map_err(core_err)
}

/// Registers the primitives.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(zoh_py, m)?)?;
    m.add_function(wrap_pyfunction!(dlqr_py, m)?)?;
    m.add_function(wrap_pyfunction!(lyap_py, m)?)?;
    m.add_function(wrap_pyfunction!(dlyap_py, m)?)?;
    m.add_function(wrap_pyfunction!(place_py, m)?)?;
    m.add_function(wrap_pyfunction!(ctrb_py, m)?)?;
    m.add_function(wrap_pyfunction!(obsv_py, m)?)?;
    m.add_function(wrap_pyfunction!(is_controllable_py, m)?)?;
    m.add_function(wrap_pyfunction!(is_observable_py, m)?)?;
    m.add_function(wrap_pyfunction!(is_stabilisable_py, m)?)?;
    m.add_function(wrap_pyfunction!(damper_coefficient, m)?)?;
    m.add_function(wrap_pyfunction!(damper_force, m)?)?;
    Ok(())
}
