//! Python classes for explicit MPC and the raw mpQP solver: conversion only.

use crate::convert::{count, matrix, rows_to_numpy, to_numpy, vector};
use crate::errors::py_err;
use crate::models::{extract_model, ModelArc};
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::sync::Arc;
use suspctl_design::geometry::Polytope;
use suspctl_design::laws::empc::{self, EmpcSettings, Terminal};
use suspctl_design::laws::empc::{EmpcOptions, ItocOptions, TableOptions};
use suspctl_design::mpqp::{self, Leaves, Mpqp, Progress, Solution};
use suspctl_design::DesignError;

/// Calls the Python `progress(dict)` from the search (taking the GIL back).
pub(crate) fn reporter(cb: Option<Py<PyAny>>) -> impl FnMut(&Progress) {
    move |p: &Progress| {
        if let Some(cb) = &cb {
            Python::attach(|py| {
                let d = PyDict::new(py);
                let _ = d.set_item("regions", p.regions);
                let _ = d.set_item("pending", p.pending);
                let _ = d.set_item("candidates", p.candidates);
                let _ = d.set_item("seconds", p.seconds);
                // A failing callback must not stop the search; Python shows its error.
                if let Err(e) = cb.call1(py, (d,)) {
                    e.print(py);
                }
            });
        }
    }
}

fn settings(
    max_regions: Option<usize>,
    max_time: Option<f64>,
    threads: Option<usize>,
) -> PyResult<mpqp::Settings> {
    mpqp::Settings::bounded(max_regions, max_time, threads).map_err(py_err)
}

fn report<'py>(py: Python<'py>, s: &Solution) -> PyResult<Bound<'py, PyDict>> {
    let r = &s.report;
    let d = PyDict::new(py);
    d.set_item("regions", r.regions)?;
    d.set_item("candidates", r.candidates)?;
    d.set_item("licq_failures", r.licq_failures)?;
    d.set_item("lower_dimensional", r.lower_dimensional)?;
    d.set_item("empty", r.empty)?;
    d.set_item("lps", r.lps)?;
    d.set_item("repairs", r.repairs)?;
    d.set_item("redundant_constraints", r.redundant_constraints)?;
    d.set_item("neighbour_pairs", r.neighbour_pairs)?;
    d.set_item("overlaps", r.overlaps)?;
    d.set_item("overlap_conflicts", r.overlap_conflicts)?;
    d.set_item("seconds", r.seconds)?;
    d.set_item("partial", r.partial.clone())?;
    Ok(d)
}

fn regions<'py>(py: Python<'py>, s: &Solution) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for r in &s.regions {
        let d = PyDict::new(py);
        d.set_item("active", r.active.clone())?;
        d.set_item("A", to_numpy(py, r.polytope.a()))?;
        d.set_item("b", r.polytope.b().iter().copied().collect::<Vec<_>>())?;
        d.set_item("K", to_numpy(py, &r.k_th))?;
        d.set_item("k", r.k_0.iter().copied().collect::<Vec<_>>())?;
        d.set_item("centre", r.centre.iter().copied().collect::<Vec<_>>())?;
        d.set_item("radius", r.radius)?;
        out.append(d)?;
    }
    Ok(out)
}

fn cut(s: &Solution, i: usize, fixed: Option<Vec<(usize, f64)>>) -> PyResult<Vec<Vec<f64>>> {
    let r = &s.regions[crate::convert::region_index(i, s.regions.len())?];
    crate::convert::cut_vertices(&r.polytope, fixed)
}

/// An explicit MPC design (public class: ``suspctl.EmpcController``).
#[pyclass(name = "EmpcController", module = "suspctl._suspctl", frozen)]
pub struct PyEmpc {
    /// The Rust design.
    pub inner: empc::Empc,
    /// The model it was designed for.
    model: ModelArc,
    /// The observer its tables take by default (a ride design's road and
    /// sensors); `None`: the documented default on the paper's two sensors.
    ride: Option<suspctl_design::laws::ride::RideObserver>,
}

impl PyEmpc {
    /// The on-line form with the caller's table knobs (the design keeps it).
    fn form(
        &self,
        py: Python<'_>,
        tree_copies: Option<usize>,
        leaves: Option<&str>,
    ) -> PyResult<Arc<empc::EmpcTables>> {
        let leaves = leaves.map(Leaves::from_name).transpose().map_err(py_err)?;
        let settings = TableOptions {
            tree_copies,
            leaves,
        }
        .settings()
        .map_err(py_err)?;
        py.detach(|| self.inner.online(&settings)).map_err(py_err)
    }
}

#[pymethods]
impl PyEmpc {
    /// ``(u, region)`` at state ``x``: force in N (saturated) and the 1-based
    /// region, 0 outside the feasible set.
    fn evaluate(&self, x: &Bound<'_, PyAny>) -> PyResult<(f64, usize)> {
        let e = self.inner.evaluate(&vector("x", x)?).map_err(py_err)?;
        Ok((e.u, e.region))
    }
    /// Regions as a list of dicts: ``active``, ``A``, ``b`` (``A x <= b``),
    /// ``K``, ``k`` (the whole input sequence ``U = K x + k``, N),
    /// ``centre``, ``radius``.
    #[getter]
    fn regions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        regions(py, self.inner.solution())
    }
    /// First moves as an (m, n + 1) array: row i is ``[k_i, c_i]`` with ``u = c_i - k_i x`` (N), the tables' convention.
    #[getter]
    fn first_moves<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let rows: Vec<Vec<f64>> = (0..self.inner.solution().regions.len())
            .map(|i| {
                let (k, c) = self.inner.first_move(i);
                k.iter().copied().chain([c]).collect()
            })
            .collect();
        rows_to_numpy(py, &rows)
    }
    /// Design report: region count, offline time, candidates explored,
    /// degenerate cases met, and ``partial`` (None, or why the search stopped).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = report(py, self.inner.solution())?;
        d.set_item("offline_seconds", self.inner.seconds())?;
        d.set_item("horizon", self.inner.settings().horizon)?;
        d.set_item("terminal", self.inner.settings().terminal.name())?;
        d.set_item("terminal_rows", self.inner.condensed().terminal_rows)?;
        d.set_item("constraints", self.inner.condensed().problem.constraints())?;
        d.set_item("u_max", self.inner.u_max())?;
        if let Some(it) = self.inner.itoc() {
            d.set_item("itoc_tried", it.tried.clone())?;
        }
        d.set_item("partial", self.inner.partial())?;
        crate::records::record(
            if self.inner.itoc().is_some() {
                "ItocReport"
            } else {
                "EmpcReport"
            },
            d,
        )
    }
    /// The condensed mpQP as a dict ``H, f, F, A, b, B`` (``min 1/2 z'Hz +
    /// (F x + f)'z s.t. A z <= b + B x``, z the inputs in N) and the state box
    /// ``theta_A, theta_b``: to hand the same problem to another solver.
    #[getter]
    fn problem<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.inner.condensed().problem;
        let (h, f, f_th, a, b, b_th) = p.data();
        let d = PyDict::new(py);
        d.set_item("H", to_numpy(py, h))?;
        d.set_item("f", f.iter().copied().collect::<Vec<_>>())?;
        d.set_item("F", to_numpy(py, f_th))?;
        d.set_item("A", to_numpy(py, a))?;
        d.set_item("b", b.iter().copied().collect::<Vec<_>>())?;
        d.set_item("B", to_numpy(py, b_th))?;
        d.set_item("theta_A", to_numpy(py, p.theta().a()))?;
        d.set_item("theta_b", p.theta().b().iter().copied().collect::<Vec<_>>())?;
        Ok(d)
    }
    /// Checks the partition at ``samples`` seeded feasible states (default
    /// 10,000) against direct QP solutions: ``max_error`` (N), ``uncovered``,
    /// ``conflicts``.
    #[pyo3(signature = (samples, seed))]
    fn verify<'py>(
        &self,
        py: Python<'py>,
        samples: Option<&Bound<'py, PyAny>>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let samples = samples
            .map(|s| count("samples", s, 1, mpqp::MAX_SAMPLES))
            .transpose()?;
        let v = py
            .detach(|| self.inner.verify(samples, seed))
            .map_err(py_err)?;
        let d = PyDict::new(py);
        d.set_item("samples", v.samples)?;
        d.set_item("max_error", v.max_error)?;
        d.set_item("uncovered", v.uncovered)?;
        d.set_item("conflicts", v.conflicts)?;
        crate::records::record("Verification", d)
    }
    /// ``count`` seeded states inside the feasible set as a (count, n) array
    /// (m, m/s): hit-and-run in the joint polytope of states and input
    /// sequences, so uniform there however small the set is in the box.
    #[pyo3(signature = (count, seed))]
    fn sample_feasible<'py>(
        &self,
        py: Python<'py>,
        count: &Bound<'py, PyAny>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let count = crate::convert::count("count", count, 0, mpqp::MAX_SAMPLES)?;
        let xs = py
            .detach(|| mpqp::sample_feasible(&self.inner.condensed().problem, count, seed))
            .map_err(py_err)?;
        Ok(rows_to_numpy(
            py,
            &xs.iter()
                .map(|x| x.iter().copied().collect())
                .collect::<Vec<Vec<f64>>>(),
        ))
    }
    /// Merging alone (no search tree, so fast on the largest partitions):
    /// ``regions_before``, ``regions_after`` and ``seconds``.
    #[getter]
    fn merge<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let r = py.detach(|| self.inner.merged()).map_err(py_err)?.1;
        let d = PyDict::new(py);
        d.set_item("regions_before", r.before)?;
        d.set_item("regions_after", r.after)?;
        d.set_item("seconds", r.seconds)?;
        crate::records::record("MergeReport", d)
    }
    /// The on-line form ``to_bytes`` writes with these knobs, as an ``OnlineReport``.
    #[pyo3(signature = (tree_copies, leaves))]
    fn online<'py>(
        &self,
        py: Python<'py>,
        tree_copies: Option<usize>,
        leaves: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let t = self.form(py, tree_copies, leaves)?;
        let d = PyDict::new(py);
        d.set_item("regions_before", t.merge.before)?;
        d.set_item("regions_after", t.merge.after)?;
        d.set_item("table_regions", t.regions())?;
        d.set_item("mirror_axis", t.mirror)?;
        d.set_item("hyperplanes", t.hyperplanes())?;
        d.set_item("tree_nodes", t.tree.nodes)?;
        d.set_item("tree_leaves", t.tree.leaves)?;
        d.set_item("tree_depth", t.tree.depth)?;
        d.set_item("max_leaf", t.tree.max_leaf)?;
        d.set_item("leaf_entries", t.tree.entries)?;
        d.set_item("tree_copies", t.settings.tree.copies)?;
        d.set_item("leaves", t.settings.tree.leaves.name())?;
        d.set_item("hot_regions", t.tree.hot)?;
        d.set_item("worst_rows", t.tree.worst_rows)?;
        d.set_item("merge_seconds", t.merge.seconds)?;
        d.set_item("tree_seconds", t.tree.seconds)?;
        crate::records::record("OnlineReport", d)
    }
    /// The table blob (kind 3); a partial design's is refused unless `allow_partial`.
    #[pyo3(signature = (dtype, mode, W, V, tree_copies, leaves, allow_partial))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn to_bytes<'py>(
        &self,
        py: Python<'py>,
        dtype: &str,
        mode: Option<&str>,
        W: Option<&Bound<'py, PyAny>>,
        V: Option<&Bound<'py, PyAny>>,
        tree_copies: Option<usize>,
        leaves: Option<&str>,
        allow_partial: bool,
    ) -> PyResult<Bound<'py, PyBytes>> {
        self.inner.check_complete(allow_partial).map_err(py_err)?;
        let blob = crate::tables::blob(
            self.model.as_ref(),
            self.form(py, tree_copies, leaves)?.tables(),
            dtype,
            mode,
            W,
            V,
            self.ride.as_ref(),
        )?;
        Ok(PyBytes::new(py, &blob))
    }
    /// Writes the table as Rust source for a firmware to ``include!``
    /// (``tree_copies``, ``leaves`` and ``allow_partial`` as in ``to_bytes``).
    #[pyo3(signature = (path, name, dtype, mode, W, V, tree_copies, leaves, allow_partial))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn export_rust(
        &self,
        py: Python<'_>,
        path: std::path::PathBuf,
        name: &str,
        dtype: &str,
        mode: Option<&str>,
        W: Option<&Bound<'_, PyAny>>,
        V: Option<&Bound<'_, PyAny>>,
        tree_copies: Option<usize>,
        leaves: Option<&str>,
        allow_partial: bool,
    ) -> PyResult<std::path::PathBuf> {
        self.inner.check_complete(allow_partial).map_err(py_err)?;
        let blob = crate::tables::blob(
            self.model.as_ref(),
            self.form(py, tree_copies, leaves)?.tables(),
            dtype,
            mode,
            W,
            V,
            self.ride.as_ref(),
        )?;
        crate::tables::write_source(&path, &blob, name, dtype)?;
        Ok(path)
    }
    /// Vertices (k, 2) of region ``i`` (1-based) cut with the coordinates
    /// ``fixed`` (index, value) held; 2 free coordinates must remain.
    #[pyo3(signature = (i, fixed))]
    fn cut_vertices<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        fixed: Option<Vec<(usize, f64)>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(rows_to_numpy(py, &cut(self.inner.solution(), i, fixed)?))
    }
}

/// The caller's options, resolved by the design crate ([`EmpcOptions::settings`]).
fn empc_settings(
    model: &dyn suspctl_design::Model,
    horizon: usize,
    terminal: Terminal,
    q: Option<&Bound<'_, PyAny>>,
    r: Option<f64>,
    state_box: Option<&Bound<'_, PyAny>>,
    mpqp: mpqp::Settings,
) -> PyResult<EmpcSettings> {
    let q = q.map(|q| matrix("Q", q)).transpose()?;
    let state_box = state_box.map(|b| vector("state_box", b)).transpose()?;
    EmpcOptions {
        horizon,
        terminal,
        q,
        r,
        state_box,
        mpqp,
    }
    .settings(model)
    .map_err(py_err)
}

/// A ride design's explicit MPC: on its ride model, with the road's observer noise for its tables.
pub(crate) fn ride_empc(design: suspctl_design::laws::ride::RideEmpc) -> PyEmpc {
    let model: ModelArc = std::sync::Arc::new(design.plant);
    PyEmpc {
        inner: design.empc,
        model,
        ride: Some(design.observer),
    }
}

/// Designs explicit MPC (see the Python wrapper ``suspctl.design_empc``).
#[pyfunction]
#[pyo3(signature = (model, N, Q, R, terminal, state_box, max_regions, max_time, threads, progress))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn design_empc(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    N: usize,
    Q: Option<&Bound<'_, PyAny>>,
    R: Option<f64>,
    terminal: &str,
    state_box: Option<&Bound<'_, PyAny>>,
    max_regions: Option<usize>,
    max_time: Option<f64>,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyEmpc> {
    let model = extract_model("model", model)?;
    let s = empc_settings(
        model.as_ref(),
        N,
        Terminal::from_name(terminal).map_err(py_err)?,
        Q,
        R,
        state_box,
        settings(max_regions, max_time, threads)?,
    )?;
    let mut cb = reporter(progress);
    let inner = py
        .detach(|| empc::design_empc(model.as_ref(), &s, &mut cb))
        .map_err(py_err)?;
    Ok(PyEmpc {
        inner,
        model,
        ride: None,
    })
}

/// Designs the infinite-horizon controller (see ``suspctl.design_itoc``).
#[pyfunction]
#[pyo3(signature = (model, N0, max_horizon, Q, R, state_box, max_time, threads, progress))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn design_itoc(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    N0: Option<usize>,
    max_horizon: Option<usize>,
    Q: Option<&Bound<'_, PyAny>>,
    R: Option<f64>,
    state_box: Option<&Bound<'_, PyAny>>,
    max_time: Option<f64>,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyEmpc> {
    let model = extract_model("model", model)?;
    let itoc = ItocOptions {
        n0: N0,
        max_horizon,
    };
    let s = empc_settings(
        model.as_ref(),
        itoc.n0(),
        Terminal::None,
        Q,
        R,
        state_box,
        settings(None, max_time, threads)?,
    )?;
    let mut cb = reporter(progress);
    let it = py
        .detach(|| empc::design_itoc(model.as_ref(), &s, itoc.max_horizon(), &mut cb))
        .map_err(py_err)?;
    Ok(PyEmpc {
        inner: it,
        model,
        ride: None,
    })
}

/// An mpQP's explicit solution (public class: ``suspctl.MpqpSolution``).
#[pyclass(name = "MpqpSolution", module = "suspctl._suspctl", frozen)]
pub struct PyMpqp {
    inner: Solution,
    /// Parameters per point (the box's rows).
    parameters: usize,
}

#[pymethods]
impl PyMpqp {
    /// ``(region, z)`` at ``th`` (region from 1, ``(0, None)`` outside); a wrong-length or non-finite ``th`` is refused.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        th: &Bound<'py, PyAny>,
    ) -> PyResult<(usize, Option<Bound<'py, PyAny>>)> {
        let th = vector("th", th)?;
        if th.len() != self.parameters {
            return Err(py_err(DesignError::Shape {
                name: "th",
                expected: format!("{} parameters", self.parameters),
                found: (th.len(), 1),
            }));
        }
        if !th.iter().all(|v| v.is_finite()) {
            return Err(py_err(DesignError::NonFinite { name: "th" }));
        }
        Ok(match self.inner.evaluate(&th) {
            Some((i, z)) => (
                i + 1,
                Some(
                    numpy::IntoPyArray::into_pyarray(z.iter().copied().collect::<Vec<_>>(), py)
                        .into_any(),
                ),
            ),
            None => (0, None),
        })
    }
    /// Regions as a list of dicts: ``active``, ``A``, ``b``, ``K``, ``k``, ``centre``, ``radius``.
    #[getter]
    fn regions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        regions(py, &self.inner)
    }
    /// The search report (see ``EmpcController.report``).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::records::record("MpqpReport", report(py, &self.inner)?)
    }
}

/// Solves an mpQP explicitly (see the Python wrapper ``suspctl.solve_mpqp``).
#[pyfunction]
#[pyo3(signature = (H, f, F, A, b, B, th_box, max_regions, max_time, threads, progress))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn solve_mpqp(
    py: Python<'_>,
    H: &Bound<'_, PyAny>,
    f: &Bound<'_, PyAny>,
    F: &Bound<'_, PyAny>,
    A: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    B: &Bound<'_, PyAny>,
    th_box: &Bound<'_, PyAny>,
    max_regions: Option<usize>,
    max_time: Option<f64>,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyMpqp> {
    let bx = matrix("th_box", th_box)?;
    if bx.ncols() != 2 {
        return Err(crate::errors::DimensionError::new_err(format!(
            "th_box must have shape (n, 2) of (low, high), got {:?}",
            bx.shape()
        )));
    }
    let lo: Vec<f64> = bx.column(0).iter().copied().collect();
    let hi: Vec<f64> = bx.column(1).iter().copied().collect();
    let theta = Polytope::from_box(&lo, &hi).map_err(py_err)?;
    let p = Mpqp::new(
        matrix("H", H)?,
        nalgebra::DVector::from_vec(vector("f", f)?),
        matrix("F", F)?,
        matrix("A", A)?,
        nalgebra::DVector::from_vec(vector("b", b)?),
        matrix("B", B)?,
        theta,
    )
    .map_err(py_err)?;
    let s = settings(max_regions, max_time, threads)?;
    let mut cb = reporter(progress);
    let inner = py
        .detach(|| mpqp::solve_mpqp(&p, &s, &mut cb))
        .map_err(py_err)?;
    Ok(PyMpqp {
        inner,
        parameters: lo.len(),
    })
}

/// Registers the eMPC classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEmpc>()?;
    m.add_class::<PyMpqp>()?;
    m.add_function(wrap_pyfunction!(design_empc, m)?)?;
    m.add_function(wrap_pyfunction!(design_itoc, m)?)?;
    m.add_function(wrap_pyfunction!(solve_mpqp, m)?)?;
    Ok(())
}
