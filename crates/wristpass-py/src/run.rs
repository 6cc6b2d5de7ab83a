//! `run`: a TOML trajectory file through the SAS, exactly as `wristpass run` does (the CLI's file reading,
//! simulation and summary), with the per-sample columns of `joints.csv` as numpy arrays instead of files.

use std::path::PathBuf;

use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use wristpass_cli::run::{simulate_cancellable, status_name, summary_value};
use wristpass_cli::spec::{self, Overrides, Source};

use crate::errors::value_error;
use crate::interrupt::interruptible;

/// `(name, TOML text)` of every example trajectory file shipped with wristpass (`wristpass run --example`).
#[pyfunction]
pub fn examples() -> Vec<(&'static str, &'static str)> {
    wristpass_cli::examples::EXAMPLES.to_vec()
}

/// Runs a trajectory file: `path`, or `text` named `source_name` in messages (relative paths inside it
/// resolve against the working directory). `sas = False` is `--no-sas`; `predictive = True` is
/// `--predictive`; `samples_per_cycle` is `--samples-per-cycle`.
///
/// Returns a dict: `t`, `s`, `segment`, `joints`, `qd`, `qdd`, `theta`, `reference`, `active`, `deviation`,
/// `position_error`, `status`, `feasible` and `summary_json` (the text of `summary.json`).
#[pyfunction]
#[pyo3(signature = (path, text, source_name, sas, predictive, samples_per_cycle))]
pub fn run<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    text: Option<String>,
    source_name: String,
    sas: bool,
    predictive: bool,
    samples_per_cycle: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    if samples_per_cycle == Some(0) {
        return Err(value_error("samples_per_cycle: 0 would never finish the look-ahead (expected >= 1)"));
    }
    let (spec, result) = interruptible(py, |cancel| {
        let source = match (path, text) {
            (Some(path), _) => Source::read(&path)?,
            (None, Some(text)) => Source { name: source_name, text, dir: None },
            (None, None) => return Err(wristpass_cli::error::CliError::input("give a path or a TOML text")),
        };
        let spec = spec::load(source, Overrides { no_sas: !sas, predictive })?;
        let result = simulate_cancellable(&spec, samples_per_cycle, &|| cancel.is_set())?;
        Ok((spec, result))
    })?
    .map_err(|e| value_error(e.message))?;
    let r = &result.records;
    let n = r.len();
    let column = |f: &dyn Fn(&wristpass_cli::run::Record) -> f64| r.iter().map(f).collect::<Vec<f64>>();
    let six = |f: &dyn Fn(&wristpass_cli::run::Record) -> [f64; 6]| r.iter().flat_map(f).collect::<Vec<f64>>();
    let out = PyDict::new(py);
    out.set_item("t", column(&|x| x.t).into_pyarray(py))?;
    out.set_item("s", column(&|x| x.s).into_pyarray(py))?;
    out.set_item("segment", r.iter().map(|x| x.segment as i64).collect::<Vec<_>>().into_pyarray(py))?;
    out.set_item("joints", six(&|x| x.out.q.into()).into_pyarray(py).reshape([n, 6])?)?;
    out.set_item("qd", six(&|x| x.out.qd.into()).into_pyarray(py).reshape([n, 6])?)?;
    out.set_item("qdd", six(&|x| x.out.qdd.into()).into_pyarray(py).reshape([n, 6])?)?;
    out.set_item("theta", column(&|x| x.out.theta).into_pyarray(py))?;
    out.set_item("reference", column(&|x| x.out.reference).into_pyarray(py))?;
    out.set_item("active", r.iter().map(|x| x.out.active).collect::<Vec<_>>().into_pyarray(py))?;
    out.set_item("deviation", column(&|x| x.deviation).into_pyarray(py))?;
    out.set_item("position_error", column(&|x| x.position_error).into_pyarray(py))?;
    out.set_item("status", r.iter().map(|x| status_name(&x.status)).collect::<Vec<_>>())?;
    out.set_item("feasible", result.feasible())?;
    out.set_item("summary_json", summary_value(&spec, &result).to_string())?;
    Ok(out)
}
