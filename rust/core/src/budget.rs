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

use std::time::{Duration, Instant};

/// When the current planning call must end.
#[derive(Debug, Clone, Copy)]
pub struct Deadline {
    start: Instant,
    budget: Option<Duration>,
}

impl Deadline {
    /// No budget: every step runs to completion.
    pub fn none() -> Self {
        Self {
            start: Instant::now(),
            budget: None,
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
        }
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

    /// Whether `fraction` of the budget is used up.
    pub fn passed(&self, fraction: f64) -> bool {
        self.at(fraction).is_some_and(|d| Instant::now() >= d)
    }

    /// Whether the whole budget is used up.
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
    fn a_tiny_budget_expires() {
        let d = Deadline::after_ms(1e-3);
        std::thread::sleep(Duration::from_millis(2));
        assert!(d.expired() && d.passed(0.5));
    }
}
