//! Stopping runs under way: a count of the interrupt requests made in the
//! process. A run notes the count when it starts and stops, with
//! [`crate::SimError::Interrupted`], once the count has moved on; runs
//! started after a request are not affected by it. The Python bindings
//! request it when Ctrl-C arrives while a run or a campaign computes (the
//! command line exits on the signal instead).
//!
//! Tested in `tests/interrupt.rs`, a process of its own: a request stops
//! every run under way in the process, other tests' too.

use std::sync::atomic::{AtomicU64, Ordering};

static REQUESTS: AtomicU64 = AtomicU64::new(0);

/// Asks every run under way in the process to stop.
pub fn request() {
    REQUESTS.fetch_add(1, Ordering::Relaxed);
}

/// The count of requests so far: what a run starting now notes.
#[must_use]
pub fn epoch() -> u64 {
    REQUESTS.load(Ordering::Relaxed)
}

/// Whether a request came after `epoch` (an [`epoch`] taken earlier).
#[must_use]
pub fn since(epoch: u64) -> bool {
    REQUESTS.load(Ordering::Relaxed) != epoch
}
