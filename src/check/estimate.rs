//! The run-time estimate as `shoal check` shows it (text and `--json`).

use crate::limits::{count, duration_text, RunEstimate, DEFAULT_MAX_WALL_S};
use serde_json::{json, Value};

/// Whether the pilot ran the whole loop (the estimate is then a timing).
fn whole(e: &RunEstimate) -> bool {
    e.pilot.steps >= e.pilot.total
}

/// One line: the estimate, what it rests on, and the limit of `shoal run`.
pub(super) fn text(e: &RunEstimate) -> String {
    let p = &e.pilot;
    let how = if e.diverged {
        format!(
            "the run diverges at t = {:.3} s, {} into the loop",
            e.reached_t,
            duration_text(p.elapsed_s)
        )
    } else if whole(e) {
        format!("the whole loop timed: {}", duration_text(p.elapsed_s))
    } else {
        format!(
            "its loop timed for {}: {} of {} steps, to t = {:.3} s",
            duration_text(p.elapsed_s),
            count(p.steps as f64),
            count(p.total as f64),
            e.reached_t
        )
    };
    let beyond = if e.setup_s + p.loop_s > DEFAULT_MAX_WALL_S {
        format!(
            "; beyond run's default limit of {}: see --max-hours",
            duration_text(DEFAULT_MAX_WALL_S)
        )
    } else {
        String::new()
    };
    format!(
        "about {} ({how}; setup {}, writing timeseries.csv {}; plots not included){beyond}",
        duration_text(e.total_s),
        duration_text(e.setup_s),
        duration_text(e.write_s)
    )
}

/// `check --json`'s `run_time_estimate` (seconds throughout).
pub(super) fn json(e: &RunEstimate) -> Value {
    json!({
        "total_s": e.total_s,
        "setup_s": e.setup_s,
        "loop_s": e.pilot.loop_s,
        "write_s": e.write_s,
        "pilot_s": e.pilot.elapsed_s,
        "pilot_steps": e.pilot.steps,
        "total_steps": e.pilot.total,
        "pilot_reached_t": e.reached_t,
        "whole_loop_timed": whole(e),
        "diverged_in_pilot": e.diverged,
        "limit_s": DEFAULT_MAX_WALL_S,
    })
}
