//! Results that are records, returned as the typed classes of `suspctl._records`.

use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `fields` as an instance of the record class `class` (a frozen dataclass).
pub fn record<'py>(class: &str, fields: Bound<'py, PyDict>) -> PyResult<Bound<'py, PyAny>> {
    fields
        .py()
        .import("suspctl._records")?
        .getattr(class)?
        .call((), Some(&fields))
}
