//! Tables from Python: the request a design's `to_bytes` makes, and a
//! controller over a loaded table (`suspctl_design::export::LoadedTable`).

use crate::convert::{count, matrix, points, vector};
use crate::errors::py_err;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use suspctl_core::State;
use suspctl_design::export::{Float, LoadedTable, TableRequest};
use suspctl_design::laws::empc::TableOptions;
use suspctl_design::mpqp::Leaves;

/// The table request of `to_bytes`'s arguments; the tree's knobs and
/// `allow_partial` are explicit MPC's (`None` and false for other laws).
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn request(
    dtype: &str,
    mode: Option<&str>,
    W: Option<&Bound<'_, PyAny>>,
    V: Option<&Bound<'_, PyAny>>,
    tree_copies: Option<&Bound<'_, PyAny>>,
    leaves: Option<&str>,
    allow_partial: bool,
) -> PyResult<TableRequest> {
    Ok(TableRequest {
        float: Float::from_name(dtype).map_err(py_err)?,
        mode: crate::convert::mode(mode)?,
        w: W.map(|w| matrix("W", w)).transpose()?,
        v: V.map(|v| matrix("V", v)).transpose()?,
        tree: TableOptions {
            tree_copies: tree_copies
                .map(|c| count("tree_copies", c, 0, usize::MAX))
                .transpose()?,
            leaves: leaves.map(Leaves::from_name).transpose().map_err(py_err)?,
        },
        allow_partial,
        valve: None,
    })
}

/// The table bytes `make` writes, with the GIL released and Ctrl-C heard.
pub fn to_bytes<'py>(
    py: Python<'py>,
    make: impl FnOnce() -> suspctl_design::Result<Vec<u8>> + Send,
) -> PyResult<Bound<'py, PyBytes>> {
    let blob = crate::errors::interruptible(py, make)?;
    Ok(PyBytes::new(py, &blob))
}

/// A controller over a table validated once, at load (public class: ``suspctl.TableController``).
#[pyclass(name = "TableController", module = "suspctl._suspctl")]
pub struct PyTable {
    /// The table.
    pub inner: LoadedTable,
    /// The controller state between calls (an f32 table's, widened).
    state: State<f64>,
}

#[pymethods]
impl PyTable {
    /// One sample of the on-line code: ``(f, u_target, region, status, current)``.
    fn step(&mut self, y: &Bound<'_, PyAny>) -> PyResult<(f64, f64, usize, u8, f64)> {
        let k = self
            .inner
            .step(&mut self.state, &vector("y", y)?)
            .map_err(py_err)?;
        Ok((k.f, k.u_target, k.region, k.status.code(), k.current))
    }
    /// Steps through the rows of ``Y`` (N, p), as a ``TableRun``.
    #[allow(non_snake_case)]
    fn run<'py>(&mut self, py: Python<'py>, Y: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let ys = matrix("Y", Y)?;
        let (table, state) = (&self.inner, &mut self.state);
        let out = py.detach(|| table.run(state, &ys)).map_err(py_err)?;
        let d = PyDict::new(py);
        d.set_item(
            "f",
            out.iter().map(|k| k.f).collect::<Vec<_>>().into_pyarray(py),
        )?;
        d.set_item(
            "u_target",
            out.iter()
                .map(|k| k.u_target)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        d.set_item(
            "region",
            out.iter()
                .map(|k| k.region as i64)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        d.set_item(
            "status",
            out.iter()
                .map(|k| i64::from(k.status.code()))
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        d.set_item(
            "current",
            out.iter()
                .map(|k| k.current)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        crate::records::record("TableRun", d)
    }
    /// Sets the estimate (``None``: zero) and forgets the command in force.
    #[pyo3(signature = (x_hat))]
    fn reset(&mut self, x_hat: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let x = x_hat.map(|x| vector("x_hat", x)).transpose()?;
        self.state = self.inner.reset(x.as_deref()).map_err(py_err)?;
        Ok(())
    }
    /// The current estimate.
    #[getter]
    fn x_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.state.x_hat[..self.inner.header().n]
            .to_vec()
            .into_pyarray(py)
    }
    /// ``(u, region)`` of the table's law at ``x`` by the on-line code (no observer).
    fn evaluate(&self, x: &Bound<'_, PyAny>) -> PyResult<(f64, usize)> {
        let e = self.inner.evaluate(&vector("x", x)?).map_err(py_err)?;
        Ok((e.u, e.region))
    }
    /// Median ns of one lookup over the rows of ``X``, in ``repeats`` timed passes in Rust.
    #[pyo3(signature = (X, repeats))]
    #[allow(non_snake_case)]
    fn latency(
        &self,
        py: Python<'_>,
        X: &Bound<'_, PyAny>,
        repeats: &Bound<'_, PyAny>,
    ) -> PyResult<f64> {
        let repeats = count("repeats", repeats, 0, usize::MAX)?;
        let xs = points("X", X)?;
        let table = &self.inner;
        py.detach(|| table.latency(&xs, repeats)).map_err(py_err)
    }
    /// The header's fields, as a ``TableHeader``.
    #[getter]
    fn header<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let h = self.inner.header();
        let d = PyDict::new(py);
        d.set_item("dtype", self.inner.float().name())?;
        d.set_item("law", h.kind.name())?;
        d.set_item("order", h.n)?;
        d.set_item("mode", h.mode.name())?;
        d.set_item(
            "sensors",
            self.inner
                .sensors()
                .iter()
                .map(|s| s.name())
                .collect::<Vec<_>>(),
        )?;
        d.set_item("regions", h.regions)?;
        d.set_item("rows", h.rows)?;
        d.set_item("nested", h.nested)?;
        d.set_item("tree_nodes", h.tree.nodes)?;
        d.set_item("tree_leaves", h.tree.leaves)?;
        d.set_item("hot_regions", h.tree.hot)?;
        d.set_item("hot_rows", h.tree.hot_rows)?;
        d.set_item("hyperplanes", h.tree.hyperplanes)?;
        d.set_item("index_bytes", h.tree.index_bytes())?;
        d.set_item("mirror_axis", h.tree.mirror)?;
        d.set_item("law_leaves", h.tree.laws)?;
        d.set_item("bytes", self.inner.bytes().len())?;
        crate::records::record("TableHeader", d)
    }
    /// The table bytes.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, self.inner.bytes())
    }
    /// The table as Rust source for a firmware to ``include!``.
    #[pyo3(signature = (name))]
    fn rust_source(&self, name: &str) -> PyResult<String> {
        self.inner.rust_source(name).map_err(py_err)
    }
}

/// Validates a table blob and returns a controller over it.
#[pyfunction]
#[pyo3(signature = (data))]
pub fn load_table(data: &[u8]) -> PyResult<PyTable> {
    Ok(PyTable {
        inner: LoadedTable::load(data).map_err(py_err)?,
        state: State::default(),
    })
}

/// Registers the table functions and class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTable>()?;
    m.add_function(wrap_pyfunction!(load_table, m)?)?;
    Ok(())
}
