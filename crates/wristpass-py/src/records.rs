//! Campaign records (`records.csv` rows, [`Record`]) as columns: one numpy array per `records.csv` column,
//! in the same order, and back (a driver that gathered chunks from an executor rebuilds Table II from them).
//!
//! Types: text columns (`id`, `method`, `failure`) are lists of `str` (`""` for no failure, as in the CSV);
//! counts and indices are int64, with −1 for a missing `failure_sample` or `first_bounds_infeasible_sample`; flags are bool, except
//! `predicted_manageable`, int8 with 1 (yes), 0 (no) and −1 (not predicted); numbers are float64, NaN for
//! a missing value (empty in the CSV).

use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use wristpass_campaign::judge::Failure;
use wristpass_campaign::run::{Method, Record};

use crate::errors::value_error;

/// The column names, in `records.csv` order.
pub const COLUMNS: [&str; 36] = [
    "id",
    "method",
    "pose",
    "direction",
    "azimuth_deg",
    "elevation_deg",
    "offset_mm",
    "centre",
    "speed",
    "success",
    "failure",
    "failure_sample",
    "bounds_respected",
    "path_kept",
    "path_within_1mm",
    "predicted_manageable",
    "peak_velocity_ratio",
    "peak_acceleration_ratio",
    "max_deviation",
    "max_position_error",
    "theta",
    "activation_distance",
    "q5_slope",
    "s_star",
    "min_abs_q5",
    "singularities",
    "lookahead_candidates",
    "lookahead_samples",
    "lookahead_cycles",
    "lookahead_expired",
    "chosen_gamma",
    "chosen_theta_scale",
    "chosen_distance_scale",
    "samples",
    "bounds_infeasible_samples",
    "first_bounds_infeasible_sample",
];

fn opt(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

/// The records as a dict of columns (see the module documentation for the types).
///
/// # Errors
/// Only if Python cannot allocate.
pub fn to_columns<'py>(py: Python<'py>, records: &[Record]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let strs = |f: &dyn Fn(&Record) -> String| records.iter().map(f).collect::<Vec<String>>();
    let ints = |f: &dyn Fn(&Record) -> i64| records.iter().map(f).collect::<Vec<i64>>();
    let nums = |f: &dyn Fn(&Record) -> f64| records.iter().map(f).collect::<Vec<f64>>();
    let flags = |f: &dyn Fn(&Record) -> bool| records.iter().map(f).collect::<Vec<bool>>();
    d.set_item("id", strs(&|r| r.id.clone()))?;
    d.set_item("method", strs(&|r| r.method.to_string()))?;
    d.set_item("pose", ints(&|r| r.pose as i64).into_pyarray(py))?;
    d.set_item("direction", ints(&|r| r.direction as i64).into_pyarray(py))?;
    d.set_item("azimuth_deg", nums(&|r| r.azimuth_deg).into_pyarray(py))?;
    d.set_item("elevation_deg", nums(&|r| r.elevation_deg).into_pyarray(py))?;
    d.set_item("offset_mm", nums(&|r| r.offset_mm).into_pyarray(py))?;
    d.set_item("centre", ints(&|r| r.centre as i64).into_pyarray(py))?;
    d.set_item("speed", nums(&|r| r.speed).into_pyarray(py))?;
    d.set_item("success", flags(&|r| r.success).into_pyarray(py))?;
    d.set_item("failure", strs(&|r| r.failure.map_or(String::new(), |f| f.name().to_string())))?;
    d.set_item("failure_sample", ints(&|r| r.failure_sample.map_or(-1, |k| k as i64)).into_pyarray(py))?;
    d.set_item("bounds_respected", flags(&|r| r.bounds_respected).into_pyarray(py))?;
    d.set_item("path_kept", flags(&|r| r.path_kept).into_pyarray(py))?;
    d.set_item("path_within_1mm", flags(&|r| r.path_within_1mm).into_pyarray(py))?;
    let predicted: Vec<i8> = records.iter().map(|r| r.predicted_manageable.map_or(-1, i8::from)).collect();
    d.set_item("predicted_manageable", predicted.into_pyarray(py))?;
    d.set_item("peak_velocity_ratio", nums(&|r| r.peak_velocity_ratio).into_pyarray(py))?;
    d.set_item("peak_acceleration_ratio", nums(&|r| r.peak_acceleration_ratio).into_pyarray(py))?;
    d.set_item("max_deviation", nums(&|r| r.max_deviation).into_pyarray(py))?;
    d.set_item("max_position_error", nums(&|r| r.max_position_error).into_pyarray(py))?;
    d.set_item("theta", nums(&|r| opt(r.theta)).into_pyarray(py))?;
    d.set_item("activation_distance", nums(&|r| opt(r.activation_distance)).into_pyarray(py))?;
    d.set_item("q5_slope", nums(&|r| opt(r.q5_slope)).into_pyarray(py))?;
    d.set_item("s_star", nums(&|r| opt(r.s_star)).into_pyarray(py))?;
    d.set_item("min_abs_q5", nums(&|r| opt(r.min_abs_q5)).into_pyarray(py))?;
    d.set_item("singularities", ints(&|r| r.singularities as i64).into_pyarray(py))?;
    d.set_item("lookahead_candidates", ints(&|r| r.lookahead_candidates as i64).into_pyarray(py))?;
    d.set_item("lookahead_samples", ints(&|r| r.lookahead_samples as i64).into_pyarray(py))?;
    d.set_item("lookahead_cycles", ints(&|r| r.lookahead_cycles as i64).into_pyarray(py))?;
    d.set_item("lookahead_expired", ints(&|r| r.lookahead_expired as i64).into_pyarray(py))?;
    d.set_item("chosen_gamma", nums(&|r| opt(r.chosen_gamma)).into_pyarray(py))?;
    d.set_item("chosen_theta_scale", nums(&|r| opt(r.chosen_theta_scale)).into_pyarray(py))?;
    d.set_item("chosen_distance_scale", nums(&|r| opt(r.chosen_distance_scale)).into_pyarray(py))?;
    d.set_item("samples", ints(&|r| r.samples as i64).into_pyarray(py))?;
    d.set_item("bounds_infeasible_samples", ints(&|r| r.bounds_infeasible_samples as i64).into_pyarray(py))?;
    let first_infeasible = |r: &Record| r.first_bounds_infeasible_sample.map_or(-1, |k| k as i64);
    d.set_item("first_bounds_infeasible_sample", ints(&first_infeasible).into_pyarray(py))?;
    Ok(d)
}

/// Reads the columns back: the inverse of [`to_columns`].
///
/// # Errors
/// `ValueError` naming the column for a missing or mistyped column, columns of different lengths, or an
/// unknown method or failure name.
pub fn from_columns(columns: &Bound<'_, PyDict>) -> PyResult<Vec<Record>> {
    let get = |name: &str| -> PyResult<Bound<'_, PyAny>> {
        columns.get_item(name)?.ok_or_else(|| value_error(format!("records: the column `{name}` is missing")))
    };
    let strs = |name: &str| -> PyResult<Vec<String>> {
        get(name)?.extract().map_err(|e| value_error(format!("records[{name:?}]: expected a list of str: {e}")))
    };
    let f64s = |name: &str| -> PyResult<Vec<f64>> {
        let a: PyReadonlyArray1<'_, f64> =
            get(name)?.extract().map_err(|e| value_error(format!("records[{name:?}]: expected float64: {e}")))?;
        Ok(a.as_array().to_vec())
    };
    let i64s = |name: &str| -> PyResult<Vec<i64>> {
        let a: PyReadonlyArray1<'_, i64> =
            get(name)?.extract().map_err(|e| value_error(format!("records[{name:?}]: expected int64: {e}")))?;
        Ok(a.as_array().to_vec())
    };
    let bools = |name: &str| -> PyResult<Vec<bool>> {
        let a: PyReadonlyArray1<'_, bool> =
            get(name)?.extract().map_err(|e| value_error(format!("records[{name:?}]: expected bool: {e}")))?;
        Ok(a.as_array().to_vec())
    };
    let id = strs("id")?;
    let n = id.len();
    let check = |name: &str, len: usize| -> PyResult<()> {
        if len == n {
            Ok(())
        } else {
            Err(value_error(format!("records[{name:?}]: {len} values, but `id` has {n}")))
        }
    };
    macro_rules! col {
        ($read:ident, $name:literal) => {{
            let v = $read($name)?;
            check($name, v.len())?;
            v
        }};
    }
    let method = col!(strs, "method");
    let pose = col!(i64s, "pose");
    let direction = col!(i64s, "direction");
    let azimuth = col!(f64s, "azimuth_deg");
    let elevation = col!(f64s, "elevation_deg");
    let offset = col!(f64s, "offset_mm");
    let centre = col!(i64s, "centre");
    let speed = col!(f64s, "speed");
    let success = col!(bools, "success");
    let failure = col!(strs, "failure");
    let failure_sample = col!(i64s, "failure_sample");
    let bounds_respected = col!(bools, "bounds_respected");
    let path_kept = col!(bools, "path_kept");
    let path_within_1mm = col!(bools, "path_within_1mm");
    let predicted: Vec<i8> = {
        let a: PyReadonlyArray1<'_, i8> = get("predicted_manageable")?
            .extract()
            .map_err(|e| value_error(format!("records[\"predicted_manageable\"]: expected int8: {e}")))?;
        a.as_array().to_vec()
    };
    check("predicted_manageable", predicted.len())?;
    let pv = col!(f64s, "peak_velocity_ratio");
    let pa = col!(f64s, "peak_acceleration_ratio");
    let max_deviation = col!(f64s, "max_deviation");
    let max_position_error = col!(f64s, "max_position_error");
    let theta = col!(f64s, "theta");
    let activation = col!(f64s, "activation_distance");
    let q5_slope = col!(f64s, "q5_slope");
    let s_star = col!(f64s, "s_star");
    let min_abs_q5 = col!(f64s, "min_abs_q5");
    let singularities = col!(i64s, "singularities");
    let candidates = col!(i64s, "lookahead_candidates");
    let la_samples = col!(i64s, "lookahead_samples");
    let cycles = col!(i64s, "lookahead_cycles");
    let expired = col!(i64s, "lookahead_expired");
    let gamma = col!(f64s, "chosen_gamma");
    let theta_scale = col!(f64s, "chosen_theta_scale");
    let distance_scale = col!(f64s, "chosen_distance_scale");
    let samples = col!(i64s, "samples");
    let infeasible = col!(i64s, "bounds_infeasible_samples");
    let first_infeasible = col!(i64s, "first_bounds_infeasible_sample");

    let some = |v: f64| (!v.is_nan()).then_some(v);
    let count = |name: &str, v: i64| -> PyResult<usize> {
        usize::try_from(v).map_err(|_| value_error(format!("records[{name:?}]: {v} is not a count")))
    };
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let method_name = Method::ALL
            .iter()
            .map(|m| m.name())
            .chain(["ceiling"])
            .find(|m| *m == method[i])
            .ok_or_else(|| value_error(format!("records[\"method\"][{i}]: unknown method `{}`", method[i])))?;
        let failure = match failure[i].as_str() {
            "" => None,
            name => Some(
                Failure::parse(name)
                    .ok_or_else(|| value_error(format!("records[\"failure\"][{i}]: unknown failure `{name}`")))?,
            ),
        };
        out.push(Record {
            id: id[i].clone(),
            method: method_name,
            pose: count("pose", pose[i])?,
            direction: count("direction", direction[i])?,
            azimuth_deg: azimuth[i],
            elevation_deg: elevation[i],
            offset_mm: offset[i],
            centre: count("centre", centre[i])?,
            speed: speed[i],
            success: success[i],
            failure,
            failure_sample: usize::try_from(failure_sample[i]).ok(),
            bounds_respected: bounds_respected[i],
            path_kept: path_kept[i],
            path_within_1mm: path_within_1mm[i],
            predicted_manageable: match predicted[i] {
                -1 => None,
                v => Some(v != 0),
            },
            peak_velocity_ratio: pv[i],
            peak_acceleration_ratio: pa[i],
            max_deviation: max_deviation[i],
            max_position_error: max_position_error[i],
            theta: some(theta[i]),
            activation_distance: some(activation[i]),
            q5_slope: some(q5_slope[i]),
            s_star: some(s_star[i]),
            min_abs_q5: some(min_abs_q5[i]),
            singularities: count("singularities", singularities[i])?,
            lookahead_candidates: count("lookahead_candidates", candidates[i])?,
            lookahead_samples: count("lookahead_samples", la_samples[i])?,
            lookahead_cycles: count("lookahead_cycles", cycles[i])?,
            lookahead_expired: count("lookahead_expired", expired[i])?,
            chosen_gamma: some(gamma[i]),
            chosen_theta_scale: some(theta_scale[i]),
            chosen_distance_scale: some(distance_scale[i]),
            samples: count("samples", samples[i])?,
            bounds_infeasible_samples: count("bounds_infeasible_samples", infeasible[i])?,
            first_bounds_infeasible_sample: usize::try_from(first_infeasible[i]).ok(),
        });
    }
    Ok(out)
}
