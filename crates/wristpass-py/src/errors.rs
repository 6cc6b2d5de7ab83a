//! The Python exceptions of the package.

use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

pyo3::create_exception!(
    _native,
    IkError,
    PyValueError,
    "No inverse-kinematics solution for a pose: unreachable, no candidate reproduces it, or an unusable \
     hint. A ValueError; the message names the argument and the index of the pose."
);

/// A `ValueError` with `message`.
pub fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}
