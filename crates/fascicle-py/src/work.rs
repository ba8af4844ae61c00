//! Long work: a worker thread, signals and progress on the calling thread.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Duration;

use fascicle::Progress;
use pyo3::prelude::*;

use crate::{lib_fail, FascicleError};

/// What the worker reports; read by the calling thread.
#[derive(Default)]
struct Shared {
    cancelled: AtomicBool,
    stage: Mutex<String>,
    total: AtomicU64,
    done: AtomicU64,
    changed: AtomicBool,
}

impl Progress for Shared {
    fn begin(&self, stage: &str, total: u64) {
        *self.stage.lock().unwrap_or_else(|e| e.into_inner()) = stage.to_string();
        self.total.store(total, Ordering::Relaxed);
        self.done.store(0, Ordering::Relaxed);
        self.changed.store(true, Ordering::Release);
    }

    fn advance(&self, units: u64) {
        self.done.fetch_add(units, Ordering::Relaxed);
        self.changed.store(true, Ordering::Release);
    }

    fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}

/// How often the calling thread looks at signals and progress.
const POLL: Duration = Duration::from_millis(20);

/// Runs `work` on a worker thread without the GIL; meanwhile the calling thread checks for
/// signals (a pending `KeyboardInterrupt` cancels the work and is raised once it has stopped)
/// and calls `callback(stage, done, total)` when the progress changed.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    callback: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&dyn Progress) -> fascicle::Result<T> + Send,
) -> PyResult<T> {
    let shared = Shared::default();
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| work(&shared));
        let mut raised: Option<PyErr> = None;
        while !worker.is_finished() {
            py.detach(|| {
                let mut waited = Duration::ZERO;
                while waited < POLL && !worker.is_finished() {
                    std::thread::sleep(Duration::from_millis(2));
                    waited += Duration::from_millis(2);
                }
            });
            if raised.is_some() {
                continue;
            }
            if let Err(e) = py.check_signals() {
                shared.cancelled.store(true, Ordering::Relaxed);
                raised = Some(e);
                continue;
            }
            if let Some(cb) = callback {
                if shared.changed.swap(false, Ordering::Acquire) {
                    let stage = shared
                        .stage
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .clone();
                    let done = shared.done.load(Ordering::Relaxed);
                    let total = shared.total.load(Ordering::Relaxed);
                    if let Err(e) = cb.call1((stage, done, total)) {
                        shared.cancelled.store(true, Ordering::Relaxed);
                        raised = Some(e);
                    }
                }
            }
        }
        let result = worker
            .join()
            .map_err(|_| FascicleError::new_err("internal error: the worker thread panicked"))?;
        if let Some(e) = raised {
            return Err(e);
        }
        result.map_err(lib_fail)
    })
}
