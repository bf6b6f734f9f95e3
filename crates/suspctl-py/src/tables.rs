//! Tables from Python: export, load, and a controller that steps the exact bytes.

use crate::convert::{matrix, vector};
use crate::errors::{py_err, InvalidInputError};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use suspctl_core::table::{self, Header, TableError};
use suspctl_core::{Controller, State};
use suspctl_design::export::{
    rust_source, sensed_observer_gain, write_sensed_table, AlignedBytes, Float, LawTables,
};
use suspctl_design::laws::ride::RideObserver;
use suspctl_design::Model;
use suspctl_design::Sensor;

/// The table bytes of a designed law, with a Kalman observer from `W`, `V`;
/// either left out takes the design's own (`ride`: a ride design's road and
/// sensors) or else the documented default on the paper's two sensors.
#[allow(non_snake_case)]
pub fn blob(
    model: &dyn Model,
    law: LawTables<'_>,
    dtype: &str,
    mode: Option<&str>,
    W: Option<&Bound<'_, PyAny>>,
    V: Option<&Bound<'_, PyAny>>,
    ride: Option<&RideObserver>,
) -> PyResult<Vec<u8>> {
    let mode = crate::convert::mode(mode)?;
    let w = W
        .map(|w| matrix("W", w))
        .transpose()?
        .or_else(|| ride.map(|r| r.noise.0.clone()));
    let v = V
        .map(|v| matrix("V", v))
        .transpose()?
        .or_else(|| ride.map(|r| r.noise.1.clone()));
    let sensors = ride.map_or(&Sensor::PAPER[..], |r| &r.sensors[..]);
    let l = sensed_observer_gain(model, sensors, w.as_ref(), v.as_ref()).map_err(py_err)?;
    write_sensed_table(
        model,
        sensors,
        law,
        &l,
        mode,
        Float::from_name(dtype).map_err(py_err)?,
    )
    .map_err(py_err)
}

/// Writes Rust source for `blob` to `path`.
pub fn write_source(path: &std::path::Path, blob: &[u8], name: &str, dtype: &str) -> PyResult<()> {
    let src = rust_source(blob, name, Float::from_name(dtype).map_err(py_err)?).map_err(py_err)?;
    std::fs::write(path, src)
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("path {}: {e}", path.display())))
}

fn table_err(e: TableError) -> PyErr {
    InvalidInputError::new_err(format!("table rejected: {e}"))
}

// A table's bytes and the controller read in place from them, validated
// once when the table is loaded (a re-parse, CRC included, costs far more than a lookup).
self_cell::self_cell!(
    struct Parsed32 {
        owner: AlignedBytes,
        #[covariant]
        dependent: Controller32,
    }
);
self_cell::self_cell!(
    struct Parsed64 {
        owner: AlignedBytes,
        #[covariant]
        dependent: Controller64,
    }
);
type Controller32<'a> = Controller<'a, f32>;
type Controller64<'a> = Controller<'a, f64>;

/// The parsed table, in its own float.
enum Parsed {
    F32(Parsed32),
    F64(Parsed64),
}

/// A controller over a table validated once, at load (public class: ``suspctl.TableController``).
#[pyclass(name = "TableController", module = "suspctl._suspctl")]
pub struct PyTable {
    parsed: Parsed,
    /// The controller state between calls (an f32 table's, widened).
    state: State<f64>,
}

impl PyTable {
    fn bytes(&self) -> &[u8] {
        match &self.parsed {
            Parsed::F32(c) => c.borrow_owner(),
            Parsed::F64(c) => c.borrow_owner(),
        }
    }

    /// The header validated at load.
    fn head(&self) -> Header {
        self.with(|c| *c.header(), |c| *c.header())
    }

    /// Runs `f32_run` or `f64_run` with the controller parsed at load.
    pub fn with<R>(
        &self,
        f32_run: impl FnOnce(&Controller<'_, f32>) -> R,
        f64_run: impl FnOnce(&Controller<'_, f64>) -> R,
    ) -> R {
        match &self.parsed {
            Parsed::F32(c) => f32_run(c.borrow_dependent()),
            Parsed::F64(c) => f64_run(c.borrow_dependent()),
        }
    }

    /// Steps through `ys` (p values per sample, row after row) from the
    /// current state; rows of (f, u_target, region, status).
    fn run_rows(&mut self, ys: &[f64]) -> PyResult<Vec<[f64; 4]>> {
        let (st0, p) = (self.state, self.head().measurements);
        let (rows, st) = self.with(
            |c| {
                let mut st = State {
                    x_hat: st0.x_hat.map(|v| v as f32),
                    f: st0.f as f32,
                    u: st0.u as f32,
                };
                let rows = ys
                    .chunks(p)
                    .map(|y| {
                        let k = c.step(&mut st, &y.iter().map(|&v| v as f32).collect::<Vec<_>>());
                        [
                            f64::from(k.f),
                            f64::from(k.u_target),
                            k.region as f64,
                            f64::from(k.status.code()),
                        ]
                    })
                    .collect::<Vec<_>>();
                (
                    rows,
                    State {
                        x_hat: st.x_hat.map(f64::from),
                        f: f64::from(st.f),
                        u: f64::from(st.u),
                    },
                )
            },
            |c| {
                let mut st = st0;
                let rows = ys
                    .chunks(p)
                    .map(|y| {
                        let k = c.step(&mut st, y);
                        [k.f, k.u_target, k.region as f64, f64::from(k.status.code())]
                    })
                    .collect::<Vec<_>>();
                (rows, st)
            },
        );
        self.state = st;
        Ok(rows)
    }
}

#[pymethods]
impl PyTable {
    /// One sample of the on-line code: ``(f, u_target, region, status)``.
    fn step(&mut self, y: &Bound<'_, PyAny>) -> PyResult<(f64, f64, usize, u8)> {
        let y = vector("y", y)?;
        let p = self.head().measurements;
        if y.len() != p {
            return Err(crate::errors::DimensionError::new_err(format!(
                "y must have {} entries (the table's sensors), got {}",
                p,
                y.len()
            )));
        }
        let r = self.run_rows(&y)?[0];
        Ok((r[0], r[1], r[2] as usize, r[3] as u8))
    }
    /// Steps through the rows of ``Y`` (N, p); returns a dict of arrays
    /// ``f``, ``u_target``, ``region``, ``status``.
    #[allow(non_snake_case)]
    fn run<'py>(&mut self, py: Python<'py>, Y: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let y = matrix("Y", Y)?;
        let p = self.head().measurements;
        if y.ncols() != p {
            return Err(crate::errors::DimensionError::new_err(format!(
                "Y must have shape (N, {}) (the table's sensors), got {:?}",
                p,
                y.shape()
            )));
        }
        let ys: Vec<f64> = y.transpose().iter().copied().collect();
        let rows = py.detach(|| self.run_rows(&ys))?;
        let d = PyDict::new(py);
        for (i, name) in ["f", "u_target", "region", "status"].iter().enumerate() {
            let col: Vec<f64> = rows.iter().map(|r| r[i]).collect();
            if i >= 2 {
                d.set_item(
                    name,
                    col.iter()
                        .map(|&v| v as i64)
                        .collect::<Vec<_>>()
                        .into_pyarray(py),
                )?;
            } else {
                d.set_item(name, col.into_pyarray(py))?;
            }
        }
        Ok(d)
    }
    /// Sets the estimate (default zero) and forgets the command in force.
    #[pyo3(signature = (x_hat))]
    fn reset(&mut self, x_hat: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let n = self.head().n;
        self.state = State::default();
        if let Some(x) = x_hat {
            let x = vector("x_hat", x)?;
            if x.len() != n || x.iter().any(|v| !v.is_finite()) {
                return Err(InvalidInputError::new_err(format!(
                    "x_hat must hold {n} finite values"
                )));
            }
            self.state.x_hat[..n].copy_from_slice(&x);
        }
        Ok(())
    }
    /// The current estimate.
    #[getter]
    fn x_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.state.x_hat[..self.head().n].to_vec().into_pyarray(py)
    }
    /// ``(u, region)`` of the table's law at ``x`` by the on-line code (no observer).
    fn evaluate(&self, x: &Bound<'_, PyAny>) -> PyResult<(f64, usize)> {
        let x = vector("x", x)?;
        let e = self.with(
            |c| {
                c.law()
                    .evaluate(&x.iter().map(|&v| v as f32).collect::<Vec<_>>())
                    .map(|e| (f64::from(e.u), e.region))
            },
            |c| c.law().evaluate(&x).map(|e| (e.u, e.region)),
        );
        e.map_err(|e| InvalidInputError::new_err(format!("x: {e}")))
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
        let repeats = crate::convert::count("repeats", repeats, 1, MAX_REPEATS)?;
        let xs = matrix("X", X)?;
        if xs.nrows() == 0 || xs.nrows() > MAX_LATENCY_STATES {
            return Err(InvalidInputError::new_err(format!(
                "X must have 1 to {MAX_LATENCY_STATES} states (rows), got {}",
                xs.nrows()
            )));
        }
        let rows: Vec<Vec<f64>> = xs.row_iter().map(|r| r.iter().copied().collect()).collect();
        let narrow: Vec<Vec<f32>> = rows
            .iter()
            .map(|r| r.iter().map(|&v| v as f32).collect())
            .collect();
        let passes = self.with(
            |c| {
                py.detach(|| {
                    time_passes(repeats, || {
                        narrow
                            .iter()
                            .try_fold(0, |n, x| c.law().evaluate(x).map(|e| n + e.region))
                    })
                })
            },
            |c| {
                py.detach(|| {
                    time_passes(repeats, || {
                        rows.iter()
                            .try_fold(0, |n, x| c.law().evaluate(x).map(|e| n + e.region))
                    })
                })
            },
        );
        let mut ns = passes.map_err(|e| InvalidInputError::new_err(format!("X: {e}")))?;
        ns.sort_by(f64::total_cmp);
        Ok(ns[ns.len() / 2] / rows.len() as f64)
    }
    /// The header's fields, as a ``TableHeader``.
    #[getter]
    fn header<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let h = self.head();
        let d = PyDict::new(py);
        d.set_item("dtype", if h.float_bytes == 4 { "f32" } else { "f64" })?;
        d.set_item("law", h.kind.name())?;
        d.set_item("order", h.n)?;
        d.set_item("mode", h.mode.name())?;
        let sensors = self.with(
            |c| {
                (0..h.measurements)
                    .filter_map(|i| c.sensor(i))
                    .map(|s| s.name())
                    .collect::<Vec<_>>()
            },
            |c| {
                (0..h.measurements)
                    .filter_map(|i| c.sensor(i))
                    .map(|s| s.name())
                    .collect()
            },
        );
        d.set_item("sensors", sensors)?;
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
        d.set_item("bytes", self.bytes().len())?;
        crate::records::record("TableHeader", d)
    }
    /// The table bytes.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, pyo3::types::PyBytes> {
        pyo3::types::PyBytes::new(py, self.bytes())
    }
}

/// Validates a table blob and returns a controller over it (see the Python wrapper).
#[pyfunction]
pub fn load_table(data: &[u8]) -> PyResult<PyTable> {
    let bytes = AlignedBytes::new(data);
    // The float byte picks the reader; from_bytes validates everything, that byte included.
    let parsed = if bytes.get(table::at::FLOAT) == Some(&4) {
        Parsed::F32(Parsed32::try_new(bytes, |b| Controller::from_bytes(b)).map_err(table_err)?)
    } else {
        Parsed::F64(Parsed64::try_new(bytes, |b| Controller::from_bytes(b)).map_err(table_err)?)
    };
    Ok(PyTable {
        parsed,
        state: State::default(),
    })
}

/// Registers the table functions and class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTable>()?;
    m.add_function(wrap_pyfunction!(load_table, m)?)?;
    Ok(())
}

/// Most timed passes [`PyTable::latency`] makes: a median of 10,001 is as
/// good as any more.
const MAX_REPEATS: usize = 10_001;
/// Most states a latency pass takes (the passes then take at most minutes).
const MAX_LATENCY_STATES: usize = 100_000;

/// Wall time of each of `repeats` runs of `pass`, ns; the first error ends it.
fn time_passes<E>(repeats: usize, pass: impl Fn() -> Result<usize, E>) -> Result<Vec<f64>, E> {
    (0..repeats)
        .map(|_| {
            let t = std::time::Instant::now();
            std::hint::black_box(pass()?);
            Ok(t.elapsed().as_nanos() as f64)
        })
        .collect()
}
