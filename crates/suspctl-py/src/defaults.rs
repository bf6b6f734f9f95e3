//! The values the design crate uses for the options a call leaves out
//! (`None`), by public call and option name: what the docstrings state.

use crate::convert::{complex_to_numpy, to_numpy};
use crate::errors::py_err;
use crate::models::extract_model;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use suspctl_design::laws::empc::{self, EmpcOptions, TableOptions, Terminal};
use suspctl_design::laws::{self, DvscOptions, DvscTime, OgsOptions, RhoSpec};

/// The defaults of each design call on `model` (and of the table and verification options).
#[pyfunction]
#[pyo3(signature = (model))]
fn defaults<'py>(py: Python<'py>, model: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let model = extract_model("model", model)?;
    let m = model.as_ref();
    let out = PyDict::new(py);
    let ogs = OgsOptions::default().settings(m).map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("Q", to_numpy(py, &ogs.q))?;
    d.set_item("R", ogs.r)?;
    d.set_item("m", ogs.m)?;
    if let RhoSpec::Auto { margin, .. } = ogs.rho {
        d.set_item("margin", margin)?;
    }
    out.set_item("design_ogs", d)?;
    let dvsc = DvscOptions::default().settings(m).map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("h", dvsc.h)?;
    d.set_item("m", dvsc.m)?;
    d.set_item("time", dvsc.time.name())?;
    d.set_item("poles", complex_to_numpy(py, &dvsc.poles))?;
    d.set_item("R1", to_numpy(py, &dvsc.r1))?;
    out.set_item("design_dvsc", d)?;
    let d = PyDict::new(py);
    d.set_item("time", DvscTime::default().name())?;
    d.set_item("max_rounds", laws::R1_MAX_ROUNDS)?;
    out.set_item("search_r1", d)?;
    let options = EmpcOptions {
        horizon: 1,
        terminal: None,
        q: None,
        r: None,
        state_box: None,
        mpqp: Default::default(),
    };
    let e = options.settings(m).map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("terminal", e.terminal.name())?;
    d.set_item("Q", to_numpy(py, &e.q))?;
    d.set_item("R", e.r)?;
    d.set_item("state_box", e.state_box.clone())?;
    d.set_item("threads", e.mpqp.threads)?;
    out.set_item("design_empc", d)?;
    let d = PyDict::new(py);
    d.set_item("N0", empc::ITOC_N0)?;
    d.set_item("max_horizon", empc::ITOC_MAX_HORIZON)?;
    d.set_item("terminal", Terminal::None.name())?;
    out.set_item("design_itoc", d)?;
    let t = TableOptions::default().settings().map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("tree_copies", t.tree.copies)?;
    d.set_item("leaves", t.tree.leaves.name())?;
    d.set_item("mode", suspctl_core::Mode::default().name())?;
    out.set_item("to_bytes", d)?;
    let d = PyDict::new(py);
    d.set_item("samples", empc::VERIFY_SAMPLES)?;
    out.set_item("verify", d)?;
    let d = PyDict::new(py);
    d.set_item("mode", suspctl_core::Mode::default().name())?;
    out.set_item("simulate", d)?;
    let o = suspctl_design::damper::DamperOptions::default();
    for call in [
        "ValveDamper",
        "cdc",
        "linear",
        "from_csv",
        "with_lag",
        "MrDamper",
    ] {
        let d = PyDict::new(py);
        d.set_item("tau", o.tau())?;
        d.set_item("dead_time", o.dead_time())?;
        d.set_item("f_min", o.range().0)?;
        d.set_item("f_max", o.range().1)?;
        out.set_item(call, d)?;
    }
    Ok(out)
}

/// Registers `defaults`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    Ok(())
}
