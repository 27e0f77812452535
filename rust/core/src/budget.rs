//! The time budget of one planning call (`time_budget_ms`).
//!
//! move_base calls the planner while it holds the costmap lock, so a call
//! must end in bounded time whatever the map and the parameters. The budget
//! runs from the start of the call and every step that can take long — the
//! footprint dilations, the A\* searches, the RRT, the objective, relinking —
//! looks at the clock between bounded chunks of work. Steps that produce
//! something usable when cut short (the RRT, the objective, relinking) stop
//! and the call goes on with what they have; steps without which there is
//! no plan (the footprint dilations, A\*) end the call with
//! [`crate::PlanError::TimeBudget`], which names the step.
//!
//! A call can also be cancelled from another thread (Move Base Flex's
//! `cancel`): a [`CancelToken`] raised while the call runs makes every
//! check below answer "time is up", so the call winds down at the same
//! points the budget would stop it, and the planner then reports
//! [`crate::PlanError::Cancelled`] and forgets what the call did.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A flag shared with the thread that may cancel a planning call.
#[derive(Debug, Clone, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    /// A token not raised.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks the call in progress (if any) to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Lowers the flag (before a new call).
    pub fn clear(&self) {
        self.0.store(false, Ordering::SeqCst);
    }

    /// Whether the flag is raised.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// The moment a step must stop: an instant of the budget, or a cancel.
/// Cheap to clone (an `Instant` and an `Arc`).
#[derive(Debug, Clone, Default)]
pub struct Until {
    at: Option<Instant>,
    cancel: Option<CancelToken>,
}

impl Until {
    /// Never: the step runs to completion.
    pub fn never() -> Self {
        Self::default()
    }

    /// At `at` (None: never); no cancel.
    pub fn at(at: Option<Instant>) -> Self {
        Self { at, cancel: None }
    }

    /// Whether the step must stop now.
    pub fn reached(&self) -> bool {
        self.cancel.as_ref().is_some_and(CancelToken::is_cancelled)
            || self.at.is_some_and(|u| Instant::now() >= u)
    }
}

/// When the current planning call must end.
#[derive(Debug, Clone)]
pub struct Deadline {
    start: Instant,
    budget: Option<Duration>,
    cancel: Option<CancelToken>,
}

impl Deadline {
    /// No budget: every step runs to completion.
    pub fn none() -> Self {
        Self {
            start: Instant::now(),
            budget: None,
            cancel: None,
        }
    }

    /// A budget of `ms` milliseconds from now; 0 (or anything not a
    /// positive finite number) for none. A budget too large to represent
    /// counts as none rather than panicking.
    pub fn after_ms(ms: f64) -> Self {
        let budget = (ms.is_finite() && ms > 0.0)
            .then(|| Duration::try_from_secs_f64(ms * 1e-3).ok())
            .flatten();
        let start = Instant::now();
        Self {
            start,
            budget: budget.filter(|b| start.checked_add(*b).is_some()),
            cancel: None,
        }
    }

    /// The same deadline, also reached as soon as `token` is raised.
    pub fn cancellable(mut self, token: Option<CancelToken>) -> Self {
        self.cancel = token;
        self
    }

    /// Whether the call was cancelled.
    pub fn cancelled(&self) -> bool {
        self.cancel.as_ref().is_some_and(CancelToken::is_cancelled)
    }

    /// Whether a budget is set.
    pub fn is_set(&self) -> bool {
        self.budget.is_some()
    }

    /// The instant at which `fraction` of the budget is used (None: no budget).
    pub fn at(&self, fraction: f64) -> Option<Instant> {
        let b = self.budget?;
        self.start.checked_add(b.mul_f64(fraction.clamp(0.0, 1.0)))
    }

    /// When a step given `fraction` of the budget must stop.
    pub fn until(&self, fraction: f64) -> Until {
        Until {
            at: self.at(fraction),
            cancel: self.cancel.clone(),
        }
    }

    /// Whether `fraction` of the budget is used up (or the call cancelled).
    pub fn passed(&self, fraction: f64) -> bool {
        self.until(fraction).reached()
    }

    /// Whether the whole budget is used up (or the call cancelled).
    pub fn expired(&self) -> bool {
        self.passed(1.0)
    }
}

/// A step of the planning call that the budget ended before it was done.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutOfTime(pub &'static str);

/// Milliseconds since `since`: what the reports' timings are measured in.
pub fn elapsed_ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absurd_budgets_do_not_panic() {
        for ms in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e22, 1e300, f64::MAX] {
            let d = Deadline::after_ms(ms);
            assert!(!d.expired());
        }
        assert!(!Deadline::after_ms(1e22).is_set());
        assert!(Deadline::after_ms(100.0).is_set());
        assert!(!Deadline::none().is_set());
    }

    #[test]
    fn a_cancel_ends_every_step_at_once() {
        let token = CancelToken::new();
        let d = Deadline::none().cancellable(Some(token.clone()));
        let until = d.until(0.5);
        assert!(!d.expired() && !until.reached() && !d.cancelled());
        token.cancel();
        assert!(d.expired() && d.passed(0.0) && until.reached() && d.cancelled());
        token.clear();
        assert!(!d.expired() && !until.reached());
        assert!(!Until::never().reached());
    }

    #[test]
    fn a_tiny_budget_expires() {
        let d = Deadline::after_ms(1e-3);
        std::thread::sleep(Duration::from_millis(2));
        assert!(d.expired() && d.passed(0.5));
    }
}
