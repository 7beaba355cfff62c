//! The bounded reorder buffer between the sweep's workers and its writer: chunks evaluated
//! out of order wait here until the writer takes them in index order, and a worker blocks
//! while its chunk is a window or more ahead of the writer (so memory stays bounded).

use super::ChunkOut;
use std::collections::BTreeMap;
use std::sync::{Condvar, Mutex};

/// Stops the reorder buffer when dropped (also while unwinding).
pub(super) struct StopOnDrop<'a, O>(pub(super) &'a Reorder<O>);

impl<O> Drop for StopOnDrop<'_, O> {
    fn drop(&mut self) {
        self.0.stop();
    }
}

/// Chunks evaluated out of order, waiting to be written in order.
struct ReorderState<O> {
    /// The next chunk the writer needs.
    next: u64,
    /// Finished chunks not yet written.
    ready: BTreeMap<u64, ChunkOut<O>>,
    /// The writer has stopped (done or failed).
    stopped: bool,
}

impl<O> Default for ReorderState<O> {
    fn default() -> Self {
        ReorderState {
            next: 0,
            ready: BTreeMap::new(),
            stopped: false,
        }
    }
}

/// The bounded reorder buffer between the workers and the writer.
pub(super) struct Reorder<O> {
    state: Mutex<ReorderState<O>>,
    changed: Condvar,
}

impl<O> Reorder<O> {
    /// An empty buffer, the writer at chunk 0.
    pub(super) fn new() -> Self {
        Reorder {
            state: Mutex::new(ReorderState::default()),
            changed: Condvar::new(),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, ReorderState<O>> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Blocks while chunk `c` is `window` or more chunks ahead of the writer; false if the
    /// writer has stopped.
    pub(super) fn wait_for_room(&self, c: u64, window: u64) -> bool {
        let mut st = self.lock();
        while !st.stopped && c >= st.next + window {
            st = self.changed.wait(st).unwrap_or_else(|e| e.into_inner());
        }
        !st.stopped
    }

    pub(super) fn put(&self, c: u64, out: ChunkOut<O>) {
        self.lock().ready.insert(c, out);
        self.changed.notify_all();
    }

    /// Waits for chunk `c` (the next in order) and removes it.
    pub(super) fn take(&self, c: u64) -> Option<ChunkOut<O>> {
        let mut st = self.lock();
        loop {
            if let Some(out) = st.ready.remove(&c) {
                st.next = c + 1;
                drop(st);
                self.changed.notify_all();
                return Some(out);
            }
            if st.stopped {
                return None;
            }
            st = self.changed.wait(st).unwrap_or_else(|e| e.into_inner());
        }
    }

    pub(super) fn stop(&self) {
        self.lock().stopped = true;
        self.changed.notify_all();
    }
}
