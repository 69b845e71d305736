//! Who still wants a computation, and whether it was asked to stop: the part a table's job
//! (`jobs.rs`) and a family's (`families.rs`) share.
//!
//! A computation is *wanted* while someone waits for its outcome, or asked about it (joined,
//! polled, stopped waiting) within the grace period (`--job-grace-s`); one that is not is
//! cancelled by its owner. Cancellation is asked for once, with the first reason given, and
//! wakes whoever waits on [`Interest::cancelled`].

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use tokio::sync::{Notify, futures::Notified};

/// Interest in one computation, and its cancellation.
#[derive(Debug)]
pub struct Interest {
    /// Waiting for the outcome now.
    waiters: AtomicUsize,
    /// When someone last asked about it.
    last: Mutex<Instant>,
    cancel: AtomicBool,
    /// The first reason given for cancelling.
    reason: Mutex<Option<String>>,
    cancel_notify: Notify,
}

impl Default for Interest {
    fn default() -> Self {
        Self {
            waiters: AtomicUsize::new(0),
            last: Mutex::new(Instant::now()),
            cancel: AtomicBool::new(false),
            reason: Mutex::new(None),
            cancel_notify: Notify::new(),
        }
    }
}

impl Interest {
    /// Someone asked about it now.
    pub fn touch(&self) {
        *self.last.lock().unwrap_or_else(|e| e.into_inner()) = Instant::now();
    }

    /// Whether anyone waits for it, or asked about it within `grace`.
    pub fn wanted(&self, grace: Duration) -> bool {
        self.waiters.load(Ordering::Relaxed) > 0
            || self
                .last
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .elapsed()
                < grace
    }

    /// Counts a waiter until the guard is dropped (however the wait ends: a request past its
    /// time limit drops it); the grace period then runs from that moment.
    pub fn waiting(&self) -> Waiting<'_> {
        self.waiters.fetch_add(1, Ordering::Relaxed);
        Waiting(self)
    }

    /// Asks it to stop; the first reason given is kept.
    pub fn request_cancel(&self, reason: &str) {
        {
            let mut r = self.reason.lock().unwrap_or_else(|e| e.into_inner());
            if r.is_none() {
                *r = Some(reason.to_string());
            }
        }
        self.cancel.store(true, Ordering::Relaxed);
        self.cancel_notify.notify_waiters();
    }

    /// Whether cancellation was asked for.
    pub fn cancel_requested(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Why it was cancelled ("cancelled" if no reason was given).
    pub fn cancel_reason(&self) -> String {
        self.reason
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
            .unwrap_or_else(|| "cancelled".into())
    }

    /// Completes at the next [`Interest::request_cancel`] (create it before checking
    /// [`Interest::cancel_requested`], so that a request in between is not missed).
    pub fn cancelled(&self) -> Notified<'_> {
        self.cancel_notify.notified()
    }
}

/// A waiter, counted while it lives.
pub struct Waiting<'a>(&'a Interest);

impl Drop for Waiting<'_> {
    fn drop(&mut self) {
        self.0.waiters.fetch_sub(1, Ordering::Relaxed);
        self.0.touch();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_waiter_keeps_it_wanted_and_leaving_starts_the_grace_period() {
        let i = Interest::default();
        std::thread::sleep(Duration::from_millis(30));
        assert!(!i.wanted(Duration::from_millis(10)));
        {
            let _w = i.waiting();
            std::thread::sleep(Duration::from_millis(30));
            assert!(i.wanted(Duration::from_millis(10)));
        }
        // Left just now: within the grace period again.
        assert!(i.wanted(Duration::from_millis(10)));
    }

    #[test]
    fn the_first_reason_for_cancelling_is_kept() {
        let i = Interest::default();
        assert!(!i.cancel_requested());
        assert_eq!(i.cancel_reason(), "cancelled");
        i.request_cancel("DELETE");
        i.request_cancel("nobody asked");
        assert!(i.cancel_requested());
        assert_eq!(i.cancel_reason(), "DELETE");
    }
}
