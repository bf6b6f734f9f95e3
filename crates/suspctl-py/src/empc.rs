//! Python classes for explicit MPC and the raw mpQP solver: conversion only.

use crate::convert::{count, matrix, maybe_count, rows_to_numpy, to_numpy, vector};
use crate::errors::py_err;
use crate::models::extract_model;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use suspctl_design::export::Design;
use suspctl_design::geometry::Polytope;
use suspctl_design::laws::empc::{self, Empc, EmpcOptions, ItocOptions, TableOptions, Terminal};
use suspctl_design::mpqp::{self, Leaves, Mpqp, Progress, Solution};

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

/// The mpQP search's bounds and threads ([`mpqp::Settings::bounded`]).
pub(crate) fn bounds(
    max_regions: Option<&Bound<'_, PyAny>>,
    max_time: Option<f64>,
    threads: Option<&Bound<'_, PyAny>>,
) -> PyResult<mpqp::Settings> {
    mpqp::Settings::bounded(
        maybe_count("max_regions", max_regions, 0, usize::MAX)?,
        max_time,
        maybe_count("threads", threads, 0, usize::MAX)?,
    )
    .map_err(py_err)
}

/// The search report's fields; `partial` says why the whole design stopped short, if it did.
fn report<'py>(
    py: Python<'py>,
    s: &Solution,
    partial: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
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
    d.set_item("partial", partial)?;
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
        out.append(crate::records::record("CriticalRegion", d)?)?;
    }
    Ok(out)
}

fn cut(
    s: &Solution,
    i: &Bound<'_, PyAny>,
    fixed: Option<Vec<(usize, f64)>>,
) -> PyResult<Vec<Vec<f64>>> {
    let polytopes: Vec<&Polytope> = s.regions.iter().map(|r| &r.polytope).collect();
    crate::convert::cut_vertices(&polytopes, i, fixed)
}

/// An explicit MPC design (public class: ``suspctl.EmpcController``).
#[pyclass(name = "EmpcController", module = "suspctl._suspctl", frozen)]
pub struct PyEmpc {
    /// The design, with its model and observer.
    pub inner: Design<Empc>,
}

#[pymethods]
impl PyEmpc {
    /// ``(u, region)`` at state ``x``: force in N (saturated) and the 1-based
    /// region, 0 outside the feasible set (the design's fallback).
    fn evaluate(&self, x: &Bound<'_, PyAny>) -> PyResult<(f64, usize)> {
        let e = self.inner.law.evaluate(&vector("x", x)?).map_err(py_err)?;
        Ok((e.u, e.region))
    }
    /// Regions as a list of ``CriticalRegion`` records.
    #[getter]
    fn regions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        regions(py, self.inner.law.solution())
    }
    /// First moves as an (m, n + 1) array: row i is ``[k_i, c_i]`` with ``u = c_i - k_i x`` (N).
    #[getter]
    fn first_moves<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let law = &self.inner.law;
        let rows: Vec<Vec<f64>> = (0..law.solution().regions.len())
            .map(|i| {
                let (k, c) = law.first_move(i);
                k.iter().copied().chain([c]).collect()
            })
            .collect();
        rows_to_numpy(py, &rows)
    }
    /// The design report, as an ``EmpcReport`` (``ItocReport`` for ITOC).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let law = &self.inner.law;
        let d = report(py, law.solution(), law.partial())?;
        d.set_item("offline_seconds", law.seconds())?;
        d.set_item("horizon", law.settings().horizon)?;
        d.set_item("terminal", law.settings().terminal.name())?;
        d.set_item("terminal_rows", law.condensed().terminal_rows)?;
        d.set_item("constraints", law.condensed().problem.constraints())?;
        d.set_item("u_max", law.u_max())?;
        if let Some(it) = law.itoc() {
            d.set_item("itoc_tried", it.tried.clone())?;
        }
        let class = if law.itoc().is_some() {
            "ItocReport"
        } else {
            "EmpcReport"
        };
        crate::records::record(class, d)
    }
    /// The condensed mpQP, as an ``MpqpProblem``.
    #[getter]
    fn problem<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p = &self.inner.law.condensed().problem;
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
        crate::records::record("MpqpProblem", d)
    }
    /// Checks the partition at ``samples`` seeded feasible states against direct QP solutions.
    #[pyo3(signature = (samples, seed))]
    fn verify<'py>(
        &self,
        py: Python<'py>,
        samples: Option<&Bound<'py, PyAny>>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let samples = maybe_count("samples", samples, 1, mpqp::MAX_SAMPLES)?;
        let law = &self.inner.law;
        let v = crate::errors::interruptible(py, || law.verify(samples, seed))?;
        let d = PyDict::new(py);
        d.set_item("samples", v.samples)?;
        d.set_item("max_error", v.max_error)?;
        d.set_item("uncovered", v.uncovered)?;
        d.set_item("conflicts", v.conflicts)?;
        crate::records::record("Verification", d)
    }
    /// ``count`` seeded states inside the feasible set, (count, n).
    #[pyo3(signature = (count, seed))]
    fn sample_feasible<'py>(
        &self,
        py: Python<'py>,
        count: &Bound<'py, PyAny>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let count = crate::convert::count("count", count, 0, mpqp::MAX_SAMPLES)?;
        let problem = &self.inner.law.condensed().problem;
        let xs = py
            .detach(|| mpqp::sample_feasible(problem, count, seed))
            .map_err(py_err)?;
        let rows: Vec<Vec<f64>> = xs.iter().map(|x| x.iter().copied().collect()).collect();
        Ok(rows_to_numpy(py, &rows))
    }
    /// Merging alone (no search tree), as a ``MergeReport``.
    #[getter]
    fn merge<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let law = &self.inner.law;
        let r = crate::errors::interruptible(py, || law.merged().map(|m| m.1))?;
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
        tree_copies: Option<&Bound<'py, PyAny>>,
        leaves: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let settings = TableOptions {
            tree_copies: maybe_count("tree_copies", tree_copies, 0, usize::MAX)?,
            leaves: leaves.map(Leaves::from_name).transpose().map_err(py_err)?,
        }
        .settings()
        .map_err(py_err)?;
        let law = &self.inner.law;
        let t = crate::errors::interruptible(py, || law.online(&settings))?;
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
    /// The table blob (kind 3); a partial design's is refused unless ``allow_partial``.
    #[pyo3(signature = (dtype, mode, W, V, tree_copies, leaves, allow_partial))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn to_bytes<'py>(
        &self,
        py: Python<'py>,
        dtype: &str,
        mode: Option<&str>,
        W: Option<&Bound<'py, PyAny>>,
        V: Option<&Bound<'py, PyAny>>,
        tree_copies: Option<&Bound<'py, PyAny>>,
        leaves: Option<&str>,
        allow_partial: bool,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let request =
            crate::tables::request(dtype, mode, W, V, tree_copies, leaves, allow_partial)?;
        crate::tables::to_bytes(py, || self.inner.table(&request))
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
        Ok(rows_to_numpy(
            py,
            &cut(self.inner.law.solution(), i, fixed)?,
        ))
    }
}

/// The caller's explicit-MPC options, resolved by the design crate ([`EmpcOptions::settings`]).
#[allow(clippy::too_many_arguments)]
fn empc_settings(
    model: &dyn suspctl_design::Model,
    horizon: usize,
    terminal: Option<Terminal>,
    q: Option<&Bound<'_, PyAny>>,
    r: Option<f64>,
    state_box: Option<&Bound<'_, PyAny>>,
    mpqp: mpqp::Settings,
) -> PyResult<empc::EmpcSettings> {
    EmpcOptions {
        horizon,
        terminal,
        q: q.map(|q| matrix("Q", q)).transpose()?,
        r,
        state_box: state_box.map(|b| vector("state_box", b)).transpose()?,
        mpqp,
    }
    .settings(model)
    .map_err(py_err)
}

/// A terminal option by name (``None``: the design crate's default).
pub(crate) fn terminal(name: Option<&str>) -> PyResult<Option<Terminal>> {
    name.map(Terminal::from_name).transpose().map_err(py_err)
}

/// Designs explicit MPC (see the Python wrapper ``suspctl.design_empc``).
#[pyfunction]
#[pyo3(signature = (model, horizon, terminal, Q, R, state_box, max_regions, max_time, threads, progress))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn design_empc(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    horizon: &Bound<'_, PyAny>,
    terminal: Option<&str>,
    Q: Option<&Bound<'_, PyAny>>,
    R: Option<f64>,
    state_box: Option<&Bound<'_, PyAny>>,
    max_regions: Option<&Bound<'_, PyAny>>,
    max_time: Option<f64>,
    threads: Option<&Bound<'_, PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyEmpc> {
    let model = extract_model("model", model)?;
    let s = empc_settings(
        model.as_ref(),
        count("horizon", horizon, 0, usize::MAX)?,
        self::terminal(terminal)?,
        Q,
        R,
        state_box,
        bounds(max_regions, max_time, threads)?,
    )?;
    let mut cb = reporter(progress);
    let law = crate::errors::interruptible(py, || empc::design_empc(model.as_ref(), &s, &mut cb))?;
    Ok(PyEmpc {
        inner: Design::paper(law, model),
    })
}

/// Designs the infinite-horizon controller (see ``suspctl.design_itoc``).
#[pyfunction]
#[pyo3(signature = (model, N0, max_horizon, Q, R, state_box, max_regions, max_time, threads, progress))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn design_itoc(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    N0: Option<&Bound<'_, PyAny>>,
    max_horizon: Option<&Bound<'_, PyAny>>,
    Q: Option<&Bound<'_, PyAny>>,
    R: Option<f64>,
    state_box: Option<&Bound<'_, PyAny>>,
    max_regions: Option<&Bound<'_, PyAny>>,
    max_time: Option<f64>,
    threads: Option<&Bound<'_, PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyEmpc> {
    let model = extract_model("model", model)?;
    let itoc = ItocOptions {
        n0: maybe_count("N0", N0, 0, usize::MAX)?,
        max_horizon: maybe_count("max_horizon", max_horizon, 0, usize::MAX)?,
    };
    let s = empc_settings(
        model.as_ref(),
        itoc.n0(),
        Some(Terminal::None),
        Q,
        R,
        state_box,
        bounds(max_regions, max_time, threads)?,
    )?;
    let mut cb = reporter(progress);
    let law = crate::errors::interruptible(py, || {
        empc::design_itoc(model.as_ref(), &s, itoc.max_horizon(), &mut cb)
    })?;
    Ok(PyEmpc {
        inner: Design::paper(law, model),
    })
}

/// An mpQP's explicit solution (public class: ``suspctl.MpqpSolution``).
#[pyclass(name = "MpqpSolution", module = "suspctl._suspctl", frozen)]
pub struct PyMpqp {
    inner: Solution,
    /// The problem it solves (its parameter count).
    problem: Mpqp,
}

#[pymethods]
impl PyMpqp {
    /// ``(region, z)`` at ``th`` (region from 1, ``(0, None)`` outside).
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        th: &Bound<'py, PyAny>,
    ) -> PyResult<(usize, Option<Bound<'py, PyAny>>)> {
        let th = vector("th", th)?;
        self.problem.check_parameter(&th).map_err(py_err)?;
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
    /// Regions as a list of ``CriticalRegion`` records.
    #[getter]
    fn regions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        regions(py, &self.inner)
    }
    /// The search report, as an ``MpqpReport``.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let partial = self.inner.report.partial.as_deref();
        crate::records::record("MpqpReport", report(py, &self.inner, partial)?)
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
    max_regions: Option<&Bound<'_, PyAny>>,
    max_time: Option<f64>,
    threads: Option<&Bound<'_, PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyMpqp> {
    let theta = mpqp::parameter_box(&matrix("th_box", th_box)?).map_err(py_err)?;
    let problem = Mpqp::new(
        matrix("H", H)?,
        nalgebra::DVector::from_vec(vector("f", f)?),
        matrix("F", F)?,
        matrix("A", A)?,
        nalgebra::DVector::from_vec(vector("b", b)?),
        matrix("B", B)?,
        theta,
    )
    .map_err(py_err)?;
    let s = bounds(max_regions, max_time, threads)?;
    let mut cb = reporter(progress);
    let inner = crate::errors::interruptible(py, || mpqp::solve_mpqp(&problem, &s, &mut cb))?;
    Ok(PyMpqp { inner, problem })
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
