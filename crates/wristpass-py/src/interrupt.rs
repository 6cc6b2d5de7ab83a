//! Long calls that Ctrl-C can stop.
//!
//! [`interruptible`] runs the work on a scoped worker thread while the calling thread waits with the GIL
//! released, in slices of [`SLICE`]; between slices it takes the GIL and runs Python's signal handlers
//! (`Python::check_signals`). When a handler raises (Ctrl-C: `KeyboardInterrupt`), it sets the cancel flag
//! that the work polls, waits for the worker to stop, and returns that exception.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// How long the calling thread waits with the GIL released between two signal checks.
pub const SLICE: Duration = Duration::from_millis(50);

/// The cancel flag of an [`interruptible`] work.
pub struct Cancel(AtomicBool);

impl Cancel {
    /// The caller has been interrupted: the work should stop as soon as it can (its result is dropped).
    pub fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Runs `work` on a worker thread, the GIL released, and returns its result; or the exception of a Python
/// signal handler (`KeyboardInterrupt`) raised while it runs, once `work` has returned (it should poll
/// [`Cancel::is_set`]). A panic of `work` is resumed on the calling thread (pyo3 makes it a
/// `PanicException`, as for a panic under `Python::detach`).
pub fn interruptible<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&Cancel) -> T + Send,
{
    let cancel = Cancel(AtomicBool::new(false));
    std::thread::scope(|scope| {
        let (tx, mut rx) = mpsc::channel();
        let cancel = &cancel;
        let worker = scope.spawn(move || {
            // The receiver may be gone only if the calling thread unwinds; then nobody wants the result.
            let _ = tx.send(work(cancel));
        });
        let outcome = loop {
            // A `Receiver` is not `Sync`: it goes into the GIL-free closure and comes back.
            let (back, received) = py.detach(move || {
                let received = rx.recv_timeout(SLICE);
                (rx, received)
            });
            rx = back;
            match received {
                Ok(value) => break Ok(value),
                Err(RecvTimeoutError::Disconnected) => break Err(None),
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(e) = py.check_signals() {
                        cancel.0.store(true, Ordering::Relaxed);
                        break Err(Some(e));
                    }
                }
            }
        };
        // The worker has sent its result, panicked, or is stopping: wait for it without the GIL.
        let joined = py.detach(move || worker.join());
        match (outcome, joined) {
            (_, Err(panic)) => std::panic::resume_unwind(panic),
            (Ok(value), Ok(())) => Ok(value),
            (Err(Some(e)), Ok(())) => Err(e),
            (Err(None), Ok(())) => Err(PyRuntimeError::new_err("the worker returned without its result")),
        }
    })
}
