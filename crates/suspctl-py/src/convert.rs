//! numpy <-> nalgebra conversion; the only place arrays change representation.

use crate::errors::{py_err, DimensionError, InvalidInputError};
use nalgebra::DMatrix;
use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use suspctl_core::Mode;
use suspctl_design::control::C64;

/// A real matrix from any array-like: 0-d gives 1x1, 2-d as is; others are a
/// `DimensionError` naming `name`.
pub fn matrix(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<DMatrix<f64>> {
    real(name, obj)?;
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!("{name} must be a real array-like of numbers"))
    })?;
    let v = arr.as_array();
    match v.shape() {
        [] => Ok(DMatrix::from_element(1, 1, v[[]])),
        &[r, c] => Ok(DMatrix::from_fn(r, c, |i, j| v[[i, j]])),
        s => Err(DimensionError::new_err(format!(
            "{name} must be a 2-D array (or a scalar), got shape {s:?}"
        ))),
    }
}

/// Errors, naming `name`, when `obj` holds complex numbers: numpy's cast to
/// a real array would drop their imaginary parts with only a warning.
fn real(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<()> {
    // The common inputs, a float array or a float, need no look at numpy.
    if obj.is_instance_of::<numpy::PyArrayDyn<f64>>()
        || obj.is_instance_of::<pyo3::types::PyFloat>()
    {
        return Ok(());
    }
    let complex = obj
        .py()
        .import("numpy")?
        .call_method1("iscomplexobj", (obj,))?
        .is_truthy()?;
    if complex {
        return Err(InvalidInputError::new_err(format!(
            "{name} must be real, got complex values"
        )));
    }
    Ok(())
}

/// A count from an int or a numpy integer in `lo..=hi` (`hi` may be
/// `usize::MAX`: no upper bound); anything else (a bool, a float, a number
/// out of range) is an error naming `name` with the range and the value given.
pub fn count(name: &str, obj: &Bound<'_, PyAny>, lo: usize, hi: usize) -> PyResult<usize> {
    let range = if hi == usize::MAX {
        format!(">= {lo}")
    } else {
        format!("from {lo} to {hi}")
    };
    let bad = || {
        InvalidInputError::new_err(format!(
            "{name} must be an integer {range}, got {}",
            obj.repr().map_or_else(|_| "?".into(), |r| r.to_string())
        ))
    };
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad());
    }
    let v: i128 = obj.extract().map_err(|_| bad())?;
    usize::try_from(v)
        .ok()
        .filter(|v| (lo..=hi).contains(v))
        .ok_or_else(bad)
}

/// An optional count ([`count`]).
pub fn maybe_count(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
    lo: usize,
    hi: usize,
) -> PyResult<Option<usize>> {
    obj.map(|o| count(name, o, lo, hi)).transpose()
}

/// A real vector from any 1-D array-like (or scalar), named `name` in errors.
pub fn vector(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    real(name, obj)?;
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!("{name} must be a real array-like of numbers"))
    })?;
    let v = arr.as_array();
    match v.ndim() {
        0 | 1 => Ok(v.iter().copied().collect()),
        _ => Err(DimensionError::new_err(format!(
            "{name} must be a 1-D array, got shape {:?}",
            v.shape()
        ))),
    }
}

/// Points as the rows of a 2-D array-like, named `name` in errors.
pub fn points(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<Vec<f64>>> {
    let m = matrix(name, obj)?;
    Ok(m.row_iter().map(|r| r.iter().copied().collect()).collect())
}

/// Complex values from any array-like of numbers (`poles`).
pub fn complex_vector(obj: &Bound<'_, PyAny>) -> PyResult<Vec<C64>> {
    let p: PyArrayLikeDyn<'_, C64, AllowTypeChange> = obj
        .extract()
        .map_err(|_| PyTypeError::new_err("poles must be an array-like of (complex) numbers"))?;
    Ok(p.as_array().iter().copied().collect())
}

/// A matrix as a new 2-D numpy array.
pub fn to_numpy<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn(m.shape(), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// Rows of equal length as a new 2-D numpy array.
pub fn rows_to_numpy<'py>(py: Python<'py>, rows: &[Vec<f64>]) -> Bound<'py, PyArray2<f64>> {
    let n = rows.first().map_or(0, Vec::len);
    Array2::from_shape_fn((rows.len(), n), |(i, j)| rows[i][j]).into_pyarray(py)
}

/// Complex values as a new 1-D complex numpy array.
pub fn complex_to_numpy<'py>(py: Python<'py>, v: &[C64]) -> Bound<'py, PyArray1<C64>> {
    Array1::from(v.to_vec()).into_pyarray(py)
}

/// The one mode parser: a name of `suspctl_core::Mode`, or its default for `None`.
pub fn mode(name: Option<&str>) -> PyResult<Mode> {
    let Some(name) = name else {
        return Ok(Mode::default());
    };
    Mode::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Mode::ALL.iter().map(|m| m.name()).collect();
        InvalidInputError::new_err(format!("mode must be one of {names:?}, got {name:?}"))
    })
}

/// A road class given as a string: one character (the design crate checks it is A to H, ISO 8608).
pub fn road_class(s: &str) -> PyResult<char> {
    let mut chars = s.chars();
    match (chars.next(), chars.next()) {
        (Some(c), None) => Ok(c),
        _ => Err(InvalidInputError::new_err(format!(
            "road_class must be one letter A to H (ISO 8608), got {s:?}"
        ))),
    }
}

/// The 0-based index of region `i` (a 1-based count, as Python numbers regions) among `count`.
pub fn region_index(i: &Bound<'_, PyAny>, count: usize) -> PyResult<usize> {
    Ok(self::count("i", i, 1, count)? - 1)
}

/// Vertices, as rows, of region `i` (1-based) of `regions` cut with the coordinates `fixed` (index, value) held.
pub fn cut_vertices(
    regions: &[&suspctl_design::geometry::Polytope],
    i: &Bound<'_, PyAny>,
    fixed: Option<Vec<(usize, f64)>>,
) -> PyResult<Vec<Vec<f64>>> {
    let p = regions[region_index(i, regions.len())?];
    let cut = p.cut(&fixed.unwrap_or_default()).map_err(py_err)?;
    Ok(cut
        .vertices_2d()
        .map_err(py_err)?
        .iter()
        .map(|v| v.to_vec())
        .collect())
}

/// ``value`` as a float64 array of any shape, for the Python layer's own
/// numerics: complex values are an error naming ``name``, as for every native argument.
#[pyfunction]
#[pyo3(name = "real_array", signature = (name, value))]
fn real_array_py<'py>(
    name: &str,
    value: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
    real(name, value)?;
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = value.extract().map_err(|_| {
        PyTypeError::new_err(format!("{name} must be a real array-like of numbers"))
    })?;
    Ok(arr.as_array().to_owned().into_pyarray(value.py()))
}

/// ``value`` as an int in ``low..=high`` (``high`` None: unbounded), else an error naming ``name``.
#[pyfunction]
#[pyo3(name = "count", signature = (name, value, low, high))]
fn count_py(
    name: &str,
    value: &Bound<'_, PyAny>,
    low: usize,
    high: Option<usize>,
) -> PyResult<usize> {
    count(name, value, low, high.unwrap_or(usize::MAX))
}

/// Registers the conversions the Python layer shares, and the damper modes' names.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(real_array_py, m)?)?;
    m.add_function(wrap_pyfunction!(count_py, m)?)?;
    let modes: Vec<&str> = Mode::ALL.iter().map(|m| m.name()).collect();
    m.add("MODES", pyo3::types::PyTuple::new(m.py(), modes)?)?;
    Ok(())
}
