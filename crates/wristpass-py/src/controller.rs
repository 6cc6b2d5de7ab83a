//! `Controller`: the per-cycle SAS controller (`wristpass::Controller`, one `update` per control cycle) for
//! people who drive their own loop or simulator. It is built from a trajectory file (robot, bounds, SAS
//! settings, program and initial joints), as `wristpass run` builds it.

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use wristpass::sas::Manageability;
use wristpass::{Controller as Core, ControllerError, ControllerOutput, InitialState, Status};
use wristpass_cli::run::controller_config;
use wristpass_cli::spec::{self, Overrides, RunSpec, Source, MAX_SEGMENTS};

use crate::errors::value_error;

/// Joint positions, velocities and accelerations of one cycle.
type Joints3<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// One cycle's result: `(status, k, t, s, segment, (q, qd, qdd), theta, active, (started_segment,
/// planned_segment, lookahead_running, lookahead_samples), error)`; see `wristpass.ControllerStep`.
type Step<'py> = (&'static str, usize, f64, f64, usize, Joints3<'py>, f64, bool, Planning, Option<String>);

/// A cycle's planning flags: `(started_segment, planned_segment, lookahead_running, lookahead_samples)`.
type Planning = (bool, bool, bool, usize);

/// The SAS controller of one trajectory file. See `wristpass.Controller` for the documented API.
#[pyclass(module = "wristpass._native", name = "Controller")]
pub struct Controller {
    inner: Box<Core<MAX_SEGMENTS>>,
    spec: Box<RunSpec>,
    out: ControllerOutput,
}

#[pymethods]
impl Controller {
    /// From a trajectory file: `path`, or `text` named `source_name`; `sas`, `predictive` and
    /// `samples_per_cycle` as in `run`.
    #[new]
    #[pyo3(signature = (path, text, source_name, sas, predictive, samples_per_cycle))]
    fn new(
        py: Python<'_>,
        path: Option<std::path::PathBuf>,
        text: Option<String>,
        source_name: String,
        sas: bool,
        predictive: bool,
        samples_per_cycle: Option<usize>,
    ) -> PyResult<Self> {
        if samples_per_cycle == Some(0) {
            return Err(value_error("samples_per_cycle: 0 would never finish the look-ahead (expected >= 1)"));
        }
        py.detach(|| {
            let source = match (path, text) {
                (Some(path), _) => Source::read(&path).map_err(|e| e.message)?,
                (None, Some(text)) => Source { name: source_name, text, dir: None },
                (None, None) => return Err("give a path or a TOML text".to_string()),
            };
            let spec = spec::load(source, Overrides { no_sas: !sas, predictive }).map_err(|e| e.message)?;
            let inner = Core::new(
                spec.robot,
                spec.bounds,
                controller_config(&spec, samples_per_cycle),
                (*spec.program).clone(),
                InitialState::Joints(spec.initial),
            )
            .map_err(|e| format!("{}: {e}", spec.source.name))?;
            Ok(Self { inner: Box::new(inner), spec: Box::new(spec), out: ControllerOutput::default() })
        })
        .map_err(value_error)
    }

    /// One control cycle. Raises `ValueError` only when the controller has stopped (a segment that cannot
    /// be started); an IK failure or an invalid sample is a status, the joints are held.
    fn update<'py>(&mut self, py: Python<'py>) -> PyResult<Step<'py>> {
        let inner = &mut self.inner;
        let out = &mut self.out;
        let result = py.detach(|| inner.update(out));
        let (status, error) = match result {
            Ok(Status::Nominal) => ("nominal", None),
            Ok(Status::Active) => ("active", None),
            Ok(Status::BoundsInfeasible) => ("bounds-infeasible", None),
            Ok(Status::Finished) => ("finished", None),
            Err(e @ ControllerError::IkFailed { .. }) => ("ik-failed", Some(e.to_string())),
            Err(e @ ControllerError::InvalidSample { .. }) => ("invalid-sample", Some(e.to_string())),
            Err(e) => return Err(value_error(format!("{}: {e}", self.spec.source.name))),
        };
        let o = &self.out;
        let c = &o.command;
        let six = |v: &wristpass::kinematics::Joints| v.as_slice().to_vec().into_pyarray(py);
        Ok((
            status,
            o.k,
            o.sample.t,
            o.sample.s,
            o.sample.segment_index,
            (six(&c.q), six(&c.qd), six(&c.qdd)),
            c.theta,
            c.active,
            (o.started_segment, o.planned_segment, o.lookahead_running, o.lookahead_samples),
            error,
        ))
    }

    /// Program sample index of the next cycle.
    #[getter]
    fn sample_index(&self) -> usize {
        self.inner.sample_index()
    }

    /// Samples in the program.
    #[getter]
    fn sample_count(&self) -> usize {
        self.inner.program().sample_count()
    }

    /// The control cycle, the program's sample time (s).
    #[getter]
    fn sample_time(&self) -> f64 {
        self.inner.program().sample_time()
    }

    /// Every sample has been commanded.
    #[getter]
    fn finished(&self) -> bool {
        self.inner.is_finished()
    }

    /// The last commanded joints (rad).
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.joints().as_slice().to_vec().into_pyarray(py)
    }

    /// The segment whose spread look-ahead is under way, if any.
    #[getter]
    fn lookahead_segment(&self) -> Option<usize> {
        self.inner.lookahead_segment()
    }

    /// The prediction of segment `index` once started: `(manageability, theta (rad) or None, activation
    /// distance (m) or None, look-ahead cycles)`; None before the segment starts.
    fn prediction(&self, index: usize) -> Option<(&'static str, Option<f64>, Option<f64>, usize)> {
        self.inner.prediction(index).map(|p| {
            let m = match p.manageable {
                Manageability::NoSingularity => "no-singularity",
                Manageability::Manageable => "manageable",
                Manageability::NotChecked => "not-checked",
                Manageability::Unmanageable(_) => "unmanageable",
            };
            (m, p.plan.map(|x| x.theta), p.plan.map(|x| x.activation_distance), p.lookahead.cycles)
        })
    }
}
