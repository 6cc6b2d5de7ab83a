//! `wristpass._native`: the compiled half of the Python package `wristpass` (pyo3 + rust-numpy, abi3 for
//! CPython ≥ 3.9). The Python half (`python/wristpass/`) checks shapes and types, gives the documented API
//! and splits campaigns over a `concurrent.futures.Executor`; everything numeric is here.
//!
//! * [`robot`]: presets, custom robots from TOML, batched FK and IK on numpy arrays;
//! * [`run`]: a trajectory file through the SAS, as `wristpass run` does;
//! * [`controller`]: the per-cycle controller of a trajectory file, one `update` per call;
//! * [`campaign`]: the Table II campaign, whole or as a plan of plain-data chunks;
//! * [`records`]: campaign records as numpy columns and back.
//!
//! Every computation runs with the GIL released (`Python::detach`); the long ones (a campaign, its plan and
//! chunks, a run) stop on Ctrl-C with `KeyboardInterrupt` ([`interrupt`]). Bad input becomes a Python
//! exception whose message names the argument and the value; nothing here panics across the FFI boundary.

use numpy::PyArray1;
use pyo3::prelude::*;

pub mod campaign;
pub mod controller;
pub mod errors;
pub mod interrupt;
pub mod records;
pub mod robot;
pub mod run;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Loads numpy's C API now, once: rust-numpy loads it at the first array it makes, and a Ctrl-C
    // pending then (after a long call) would make that load fail and rust-numpy panic.
    let _ = PyArray1::<f64>::zeros(m.py(), [0], false);
    m.add("IkError", m.py().get_type::<errors::IkError>())?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<controller::Controller>()?;
    m.add_function(wrap_pyfunction!(robot::robots, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(run::examples, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_plan, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_chunk, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_table, m)?)?;
    m.add("TRAJECTORY_ROW_WIDTH", campaign::ROW_WIDTH)?;
    m.add("RECORD_COLUMNS", records::COLUMNS.to_vec())?;
    m.add("CAMPAIGN_OPTIONS", campaign::OPTIONS.to_vec())?;
    Ok(())
}
