//! What watches a run between its chunks of steps (the engine asks every
//! [`shoal_sim::STOP_LATENCY`] or so): the caller's stop flag, and the
//! run's wall time estimated from its own first [`PILOT`](crate::PILOT) of loop time.
//!
//! The estimate is `elapsed × total_steps / steps_taken`: the loop's cost
//! per step is taken to stay what it was over the pilot. It is not
//! guaranteed: a switching neighbourhood whose graph thickens later, a run
//! that diverges, or a machine that gets busier all move it. `shoal check`
//! runs the pilot alone and reports the estimate; `shoal run` goes on past
//! the pilot unless the estimate is over its limit (`--max-hours`), and
//! then stops and refuses the run, having spent [`PILOT`](crate::PILOT) on it.

use crate::limits::{LoopEstimate, PILOT};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Asked by the engine whether to stop (see the module docs).
pub(crate) struct Watch<'a> {
    stop: Option<&'a AtomicBool>,
    /// Stop once the estimate is made (`check`'s pilot).
    pilot_only: bool,
    /// Stop when the estimate is above this many seconds.
    limit_s: Option<f64>,
    started: Cell<Option<(Instant, u64)>>,
    estimate: Cell<Option<LoopEstimate>>,
    over: Cell<bool>,
}

impl<'a> Watch<'a> {
    /// Stops when `stop` is set, and refuses a run estimated over `limit_s`.
    pub(crate) fn run(stop: Option<&'a AtomicBool>, limit_s: Option<f64>) -> Self {
        Self {
            stop,
            pilot_only: false,
            limit_s,
            started: Cell::new(None),
            estimate: Cell::new(None),
            over: Cell::new(false),
        }
    }

    /// Stops after the pilot, with the estimate made.
    pub(crate) fn pilot() -> Self {
        Self {
            pilot_only: true,
            ..Self::run(None, None)
        }
    }

    /// The loop of `total` steps starts now.
    pub(crate) fn begin(&self, total: u64) {
        self.started.set(Some((Instant::now(), total)));
    }

    /// Whether to stop after `steps` steps.
    pub(crate) fn stop(&self, steps: u64) -> bool {
        if self.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            return true;
        }
        let Some((t0, total)) = self.started.get() else {
            return false;
        };
        if self.estimate.get().is_some() || t0.elapsed() < PILOT {
            return false;
        }
        let e = LoopEstimate::of(steps, total, t0.elapsed().as_secs_f64());
        self.estimate.set(Some(e));
        let over = self.limit_s.is_some_and(|l| e.loop_s > l);
        self.over.set(over);
        self.pilot_only || over
    }

    /// The estimate: made after the pilot, or the loop's own time when it
    /// ended before (`steps` taken in all).
    pub(crate) fn estimate(&self, steps: u64) -> Option<LoopEstimate> {
        self.estimate.get().or_else(|| {
            let (t0, total) = self.started.get()?;
            Some(LoopEstimate::of(steps, total, t0.elapsed().as_secs_f64()))
        })
    }

    /// Whether the run was stopped for an estimate over the limit.
    pub(crate) fn over_limit(&self) -> bool {
        self.over.get()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_scales_the_pilot_to_every_step() {
        let e = LoopEstimate::of(250, 1000, 0.3);
        assert!((e.loop_s - 1.2).abs() < 1e-12);
        // Before any step it does not divide by zero.
        assert!(LoopEstimate::of(0, 10, 0.3).loop_s.is_finite());
    }

    #[test]
    fn a_watch_waits_for_the_pilot_then_judges_once() {
        let w = Watch::run(None, Some(1.0));
        assert!(!w.stop(1), "not begun: nothing to judge");
        w.begin(1_000_000);
        assert!(!w.stop(1), "inside the pilot");
        std::thread::sleep(PILOT);
        // 10 steps in 0.3 s of a million: hours, over the 1 s limit.
        assert!(w.stop(10));
        assert!(w.over_limit());
        let e = w.estimate(10).unwrap();
        assert_eq!((e.steps, e.total), (10, 1_000_000));
        assert!(e.loop_s > 1e4, "{}", e.loop_s);
        // A pilot stops whatever the estimate; a run under its limit goes on.
        let p = Watch::pilot();
        p.begin(20);
        std::thread::sleep(PILOT);
        assert!(p.stop(10) && !p.over_limit());
        let r = Watch::run(None, Some(1e9));
        r.begin(20);
        std::thread::sleep(PILOT);
        assert!(!r.stop(10) && !r.over_limit());
        assert!(r.estimate(10).is_some());
    }

    #[test]
    fn the_stop_flag_stops_at_once() {
        let flag = AtomicBool::new(true);
        let w = Watch::run(Some(&flag), None);
        w.begin(10);
        assert!(w.stop(1) && !w.over_limit());
    }
}
