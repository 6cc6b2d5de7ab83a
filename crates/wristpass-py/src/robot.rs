//! `Robot`: a preset or a custom robot, with batched forward and inverse kinematics on numpy arrays.
//!
//! Joints are in rad, Table-I convention (the paper's Table I, `docs/cli.md`); poses are 4×4 homogeneous
//! TCP transforms in the world frame, positions in m. The Python layer gives every array as C-contiguous
//! float64 with the batch axis first; a single pose or joint vector is a batch of one (`single`), which only
//! changes how the messages name the value (`T` instead of `T[i]`).

use nalgebra::{Matrix3, Vector3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use rayon::prelude::*;
use wristpass::kinematics::{presets, IkSolutions, Joints, Robot as Model};
use wristpass::math::Shown;
use wristpass::tolerances::{IK_ROTATION_ORTHONORMAL, IK_VERIFY_ORIENTATION_RAD, IK_VERIFY_POSITION_M, ORTHONORMAL};
use wristpass_cli::spec::{self, Source};

use crate::errors::{value_error, IkError};

/// Largest |q| (rad) accepted as a continuity hint: about 160 turns. Past it the 2π unwrapping of the
/// continuity solver loses the precision that the verification needs (issue #11 found a 1e15 hint giving a
/// solution 7 mm off); a real joint history never gets there.
pub const MAX_HINT_RAD: f64 = 1e3;

/// Most IK solutions of one pose (4 arm × 2 wrist branches).
pub const MAX_SOLUTIONS: usize = 8;

/// The preset names, in documentation order.
#[pyfunction]
pub fn robots() -> Vec<&'static str> {
    presets::PRESETS.iter().map(|p| p.name).collect()
}

/// A robot model (immutable). See `wristpass.Robot` for the documented API.
#[pyclass(module = "wristpass._native", name = "Robot", frozen)]
pub struct Robot {
    name: String,
    model: Model,
}

/// How messages name value `i` of argument `arg`: `arg[i]` in a batch, `arg` for a single value. Formatted
/// only for a message, so that the batch loops do not allocate.
#[derive(Clone, Copy)]
struct Name {
    arg: &'static str,
    single: bool,
    i: usize,
}

impl std::fmt::Display for Name {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.single {
            f.write_str(self.arg)
        } else {
            write!(f, "{}[{}]", self.arg, self.i)
        }
    }
}

/// Poses per parallel task of the batched IK.
const BATCH_TASK: usize = 2048;

/// A validated pose: position (m), rotation and how far the rotation is from orthonormal.
struct Pose {
    position: Vector3<f64>,
    /// The nearest rotation to the one given (the one given when it is orthonormal to rounding).
    rotation: Matrix3<f64>,
    /// max |RᵀR − I| of the rotation given.
    skew: f64,
    /// The rotation as given.
    given: Matrix3<f64>,
}

/// Reads the row-major 4×4 transform `t` (named `name` in messages): finite, last row `[0, 0, 0, 1]`,
/// rotation orthonormal within [`ORTHONORMAL`] and proper (det > 0).
fn pose(t: &[f64], name: Name) -> Result<Pose, String> {
    if let Some((k, v)) = t.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(format!("{name}: element [{}, {}] is {}, expected a finite number", k / 4, k % 4, Shown(*v)));
    }
    for (j, want) in [0.0, 0.0, 0.0, 1.0].iter().enumerate() {
        let v = t[12 + j];
        if (v - want).abs() > ORTHONORMAL {
            return Err(format!(
                "{name}: element [3, {j}] is {}, the last row of a rigid transform is [0, 0, 0, 1]",
                Shown(v)
            ));
        }
    }
    let rotation = Matrix3::new(t[0], t[1], t[2], t[4], t[5], t[6], t[8], t[9], t[10]);
    let rotation_given = rotation;
    let skew = (rotation.transpose() * rotation - Matrix3::identity()).abs().max();
    if skew > ORTHONORMAL {
        return Err(format!(
            "{name}: the rotation part is not orthonormal (max |R^T R - I| = {skew:e} > {ORTHONORMAL:e})"
        ));
    }
    if rotation.determinant() <= 0.0 {
        return Err(format!("{name}: the rotation part is a reflection (det R = {})", rotation.determinant()));
    }
    // The core's IK takes a rotation orthonormal to 1e-10 (float32 input is about 5e-8 off): solve for the
    // nearest rotation, U·Vᵀ of the SVD. The result is checked against the pose as given (`reproduces`).
    // (A rotation the core takes as it is keeps its bits.)
    let rotation = if (rotation.transpose() * rotation - Matrix3::identity()).norm() > 0.5 * IK_ROTATION_ORTHONORMAL {
        let svd = rotation.svd(true, true);
        match (svd.u, svd.v_t) {
            (Some(u), Some(v_t)) => u * v_t,
            _ => rotation,
        }
    } else {
        rotation
    };
    Ok(Pose { position: Vector3::new(t[3], t[7], t[11]), rotation, skew, given: rotation_given })
}

/// Finite joints of `q` (named `name`), each |q| ≤ `max_abs`.
fn joints(q: &[f64], name: Name, max_abs: f64) -> Result<Joints, String> {
    if let Some((j, v)) = q.iter().enumerate().find(|(_, v)| !(v.is_finite() && v.abs() <= max_abs)) {
        return Err(if v.is_finite() {
            format!("{name}: joint {} is {} rad, not a usable hint (|q| <= {max_abs} rad)", j + 1, Shown(*v))
        } else {
            format!("{name}: joint {} is {}, expected a finite number (rad)", j + 1, Shown(*v))
        });
    }
    Ok(Joints::from_row_slice(q))
}

impl Robot {
    /// The joints `q` reproduce `pose` by forward kinematics: position within [`IK_VERIFY_POSITION_M`],
    /// rotation within [`IK_VERIFY_ORIENTATION_RAD`] plus twice the input's distance from orthonormal
    /// (largest element of R_FK − R).
    fn reproduces(&self, q: &Joints, pose: &Pose) -> Result<(), String> {
        let (p, r) = self.model.forward_matrix(q);
        let pe = (p - pose.position).norm();
        let re = (r.matrix() - pose.given).abs().max();
        if pe <= IK_VERIFY_POSITION_M && re <= IK_VERIFY_ORIENTATION_RAD + 2.0 * pose.skew {
            Ok(())
        } else {
            Err(format!("the solution does not reproduce the pose (position error {pe:e} m, rotation error {re:e})"))
        }
    }

    /// The continuity solution of one pose near `hint`, verified.
    fn nearest(&self, t: &[f64], hint: &Joints, name: Name) -> Result<Joints, PyErrKind> {
        let pose = pose(t, name).map_err(PyErrKind::Value)?;
        let q = self
            .model
            .inverse_near_matrix(&pose.position, &pose.rotation, hint)
            .map_err(|e| PyErrKind::Ik(format!("{name}: no inverse kinematics: {e}")))?;
        self.reproduces(&q, &pose).map_err(|e| PyErrKind::Ik(format!("{name}: {e}")))?;
        Ok(q)
    }
}

#[pymethods]
impl Robot {
    /// The preset called `name` (`wristpass.robots()` lists them).
    #[new]
    fn new(name: &str) -> PyResult<Self> {
        let model = presets::by_name(name).ok_or_else(|| {
            value_error(format!("name: unknown robot preset `{name}` (known: {})", robots().join(", ")))
        })?;
        Ok(Self { name: name.to_string(), model })
    }

    /// The robot of a TOML document (`source_name` names it in messages): the `robot` entry of a
    /// trajectory file, same schema.
    #[staticmethod]
    fn from_toml_text(py: Python<'_>, text: String, source_name: String) -> PyResult<Self> {
        let source = Source { name: source_name, text, dir: None };
        let (name, model) = py.detach(|| spec::load_robot(&source)).map_err(|e| value_error(e.message))?;
        Ok(Self { name, model })
    }

    /// Preset name, or `custom` (or the preset a `[robot]` table starts from).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// Table-I lengths L1..L5 (m).
    #[getter]
    fn lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let p = self.model.parameters();
        vec![p.l1, p.l2, p.l3, p.l4, p.l5].into_pyarray(py)
    }

    /// Joint position limits, `(2, 6)`: lower and upper (rad, Table-I convention).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let l = self.model.limits();
        l.lower.iter().chain(&l.upper).copied().collect::<Vec<f64>>().into_pyarray(py).reshape([2, 6])
    }

    /// Forward kinematics of `q` `(n, 6)` → `(n, 4, 4)`.
    fn fk_batch<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        single: bool,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let q = q.as_slice().map_err(|e| value_error(format!("q: {e}")))?;
        let n = q.len() / 6;
        let out = py
            .detach(|| -> Result<Vec<f64>, String> {
                let mut out = Vec::with_capacity(16 * n);
                for (i, row) in q.chunks_exact(6).enumerate() {
                    let q = joints(row, Name { arg: "q", single, i }, f64::INFINITY)?;
                    let (p, r) = self.model.forward_matrix(&q);
                    let m = r.matrix();
                    for a in 0..3 {
                        out.extend([m[(a, 0)], m[(a, 1)], m[(a, 2)], p[a]]);
                    }
                    out.extend([0.0, 0.0, 0.0, 1.0]);
                }
                Ok(out)
            })
            .map_err(value_error)?;
        out.into_pyarray(py).reshape([n, 4, 4])
    }

    /// Every IK solution of `t` `(n, 4, 4)`: `(n, 8, 6)`, padded with NaN rows. Solutions are verified by
    /// FK; `within_limits` keeps only those inside the joint limits. `nan_on_error`: a pose without
    /// solution gets only NaN rows instead of raising `IkError`.
    fn ik_all_batch<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArray3<'py, f64>,
        within_limits: bool,
        nan_on_error: bool,
        single: bool,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let t = t.as_slice().map_err(|e| value_error(format!("T: {e}")))?;
        let n = t.len() / 16;
        let out = py.detach(|| {
            batched(t, MAX_SOLUTIONS * 6, |i, m, out| {
                let name = Name { arg: "T", single, i };
                let pose = pose(m, name).map_err(PyErrKind::Value)?;
                let mut all = IkSolutions::new();
                let found = self.model.inverse_matrix(&pose.position, &pose.rotation, &mut all);
                let mut k = 0;
                if found.is_ok() {
                    let limits = self.model.limits();
                    // Principal values, turned into the limits where a joint's range reaches past ±π.
                    for q in all.iter().filter_map(|q| if within_limits { limits.turned_within(q) } else { Some(*q) }) {
                        out[6 * k..6 * k + 6].copy_from_slice(q.as_slice());
                        k += 1;
                    }
                }
                if k == 0 && !nan_on_error {
                    return Err(PyErrKind::Ik(match found {
                        Err(e) => format!("{name}: no inverse kinematics: {e}"),
                        Ok(()) => format!("{name}: every solution is outside the joint limits of {}", self.name),
                    }));
                }
                Ok(())
            })
        })?;
        out.into_pyarray(py).reshape([n, MAX_SOLUTIONS, 6])
    }

    /// The continuity IK solution of each pose of `t` `(n, 4, 4)`, `(n, 6)`, verified by FK.
    ///
    /// The hint of pose i is `near[i]` (`near` is `(n, 6)`), or `near[0]` for all when `near` is `(1, 6)`;
    /// with `chain`, pose 0 uses `near[0]` and pose i the solution of pose i − 1 (a path). Hints must be
    /// finite with |q| ≤ [`MAX_HINT_RAD`]. `nan_on_error`: a pose without solution gives a NaN row (and a
    /// chain keeps its last hint) instead of raising `IkError`.
    fn ik_near_batch<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArray3<'py, f64>,
        near: PyReadonlyArray2<'py, f64>,
        chain: bool,
        nan_on_error: bool,
        single: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let t = t.as_slice().map_err(|e| value_error(format!("T: {e}")))?;
        let near = near.as_slice().map_err(|e| value_error(format!("near: {e}")))?;
        let n = t.len() / 16;
        if n == 0 {
            return Ok(PyArray2::zeros(py, [0, 6], false));
        }
        let shared = near.len() == 6;
        if !shared && near.len() != 6 * n {
            return Err(value_error(format!("near: expected 6 or {n}×6 joint values, got {}", near.len())));
        }
        let solve = |i: usize, m: &[f64], hint: &Joints, out: &mut [f64]| -> Result<Option<Joints>, PyErrKind> {
            match self.nearest(m, hint, Name { arg: "T", single, i }) {
                Ok(q) => {
                    out.copy_from_slice(q.as_slice());
                    Ok(Some(q))
                }
                Err(PyErrKind::Ik(_)) if nan_on_error => Ok(None),
                Err(e) => Err(e),
            }
        };
        let out = py.detach(|| -> Result<Vec<f64>, PyErrKind> {
            let first = joints(&near[..6], Name { arg: "near", single: single || shared, i: 0 }, MAX_HINT_RAD)
                .map_err(PyErrKind::Value)?;
            if chain {
                // A path: each solution is the next hint, so this one runs in order.
                let mut out = vec![f64::NAN; 6 * n];
                let mut hint = first;
                for (i, (m, o)) in t.chunks_exact(16).zip(out.chunks_exact_mut(6)).enumerate() {
                    if let Some(q) = solve(i, m, &hint, o)? {
                        hint = q;
                    }
                }
                return Ok(out);
            }
            batched(t, 6, |i, m, o| {
                let hint = if shared {
                    first
                } else {
                    joints(&near[6 * i..6 * i + 6], Name { arg: "near", single, i }, MAX_HINT_RAD)
                        .map_err(PyErrKind::Value)?
                };
                solve(i, m, &hint, o).map(|_| ())
            })
        })?;
        out.into_pyarray(py).reshape([n, 6])
    }

    fn __repr__(&self) -> String {
        format!("Robot({:?})", self.name)
    }
}

/// Runs `solve(i, pose i, output row i)` on every 4×4 pose of `t` (row-major, 16 numbers each) with
/// outputs of `width` numbers (NaN-filled beforehand), in parallel tasks of [`BATCH_TASK`] poses. The error
/// is that of the lowest failing index, whatever the scheduling.
fn batched<F>(t: &[f64], width: usize, solve: F) -> Result<Vec<f64>, PyErrKind>
where
    F: Fn(usize, &[f64], &mut [f64]) -> Result<(), PyErrKind> + Sync,
{
    let n = t.len() / 16;
    let mut out = vec![f64::NAN; width * n];
    let results: Vec<Result<(), PyErrKind>> = t
        .par_chunks(16 * BATCH_TASK)
        .zip(out.par_chunks_mut(width * BATCH_TASK))
        .enumerate()
        .map(|(task, (poses, outs))| {
            for (j, (m, o)) in poses.chunks_exact(16).zip(outs.chunks_exact_mut(width)).enumerate() {
                solve(task * BATCH_TASK + j, m, o)?;
            }
            Ok(())
        })
        .collect();
    results.into_iter().collect::<Result<(), _>>()?;
    Ok(out)
}

/// An error computed without the GIL, turned into the right exception after.
pub enum PyErrKind {
    /// Bad input: `ValueError`.
    Value(String),
    /// No IK solution: `IkError`.
    Ik(String),
}

impl From<PyErrKind> for PyErr {
    fn from(e: PyErrKind) -> Self {
        match e {
            PyErrKind::Value(m) => value_error(m),
            PyErrKind::Ik(m) => IkError::new_err(m),
        }
    }
}
