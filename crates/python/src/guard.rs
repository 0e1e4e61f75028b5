//! What keeps Rust failures on the Rust side: panics become `RuntimeError`, long jobs
//! answer Ctrl-C with `KeyboardInterrupt`.

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Duration;

/// Runs `f`, turning a panic into a `RuntimeError` that says it is a bug.
pub fn no_panic<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        Err(PyRuntimeError::new_err(format!(
            "twinlab internal error (a bug, please report it): {what}"
        )))
    })
}

/// How often a waiting call looks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Runs `job` on its own thread without the GIL, looking for signals meanwhile. On Ctrl-C
/// the running simulation is asked to stop at its next control tick (the same mechanism as
/// the command line's), the job is waited for, and the `KeyboardInterrupt` is raised. The
/// stop reaches every running job (the mechanism is the process's): a job on another thread
/// that an interruption may have cut short raises `KeyboardInterrupt` too, never returning
/// part of a result as if it were whole.
pub fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    job: impl FnOnce() -> PyResult<T> + Send + 'static,
) -> PyResult<T> {
    let before = twinlab_lab::twin::interrupts();
    let (tx, rx) = std::sync::mpsc::channel();
    let worker = std::thread::spawn(move || {
        let _ = tx.send(no_panic(job));
    });
    let mut rx = Some(rx);
    loop {
        // The receiver is moved into the GIL-free closure and back (it is not `Sync`).
        let (received, back) = py.detach(move || {
            let rx = rx
                .take()
                .expect("the receiver is put back after every wait");
            (rx.recv_timeout(SIGNAL_POLL), rx)
        });
        let rx_now = back;
        match received {
            Ok(result) => {
                let _ = worker.join();
                if twinlab_lab::twin::interrupts() != before {
                    return Err(PyKeyboardInterrupt::new_err(
                        "a Ctrl-C (in this thread or another) stopped the simulation this call was running",
                    ));
                }
                return result;
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if let Err(interrupt) = py.check_signals() {
                    twinlab_lab::twin::request_interrupt();
                    let _ = py.detach(move || rx_now.recv());
                    let _ = worker.join();
                    twinlab_lab::twin::clear_interrupt();
                    return Err(interrupt);
                }
                rx = Some(rx_now);
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                drop(rx_now);
                let _ = worker.join();
                return Err(PyRuntimeError::new_err(
                    "twinlab: the job ended without a result",
                ));
            }
        }
    }
}
