//! How big a sweep may be: counted from the file before any run list is
//! built.

use super::{RunSpec, SweepFile};
use crate::input::{InputError, Locator};

/// Most runs one sweep file may hold: a million runs are minutes to hold
/// and check, days to simulate on a cluster; past that a sweep is a
/// mistyped count (`steps = 1e9`), or several sweeps.
pub const MAX_RUNS: u64 = 1_000_000;

/// Refuses a sweep whose grid or seed count exceeds [`MAX_RUNS`], naming
/// the field, the count and the memory its run list would take, before
/// any of it is built.
pub(super) fn check_size(l: &Locator<'_>, f: &SweepFile) -> Result<(), InputError> {
    // Bytes per run held in memory: the spec and one short value string
    // per axis.
    let per_run =
        |axes: usize| std::mem::size_of::<RunSpec>() + axes * (std::mem::size_of::<String>() + 24);
    let too_many = |field: &str, what: String, runs: f64| {
        let bytes = runs * per_run(f.axis.len()) as f64;
        l.err(
            field,
            format!(
                "{what} would make {runs:.0} runs (about {:.1} GB to list them); a sweep holds at most {MAX_RUNS}: coarsen the grid or split it into several sweeps",
                bytes / 1e9
            ),
        )
    };
    let mut runs = 1.0_f64;
    for (k, a) in f.axis.iter().enumerate() {
        let (count, field) = match (&a.values, a.steps) {
            (Some(v), _) => (v.len() as f64, format!("axis.{k}.values")),
            (None, Some(n)) => (n as f64, format!("axis.{k}.steps")),
            (None, None) => continue,
        };
        if count > MAX_RUNS as f64 {
            return Err(too_many(&field, format!("{count:.0} values"), count));
        }
        runs *= count;
        if runs > MAX_RUNS as f64 {
            return Err(too_many(
                &field,
                format!("with {count:.0} values here, the grid"),
                runs,
            ));
        }
    }
    let seeds = match (f.seeds, &f.seed_list) {
        (Some(n), _) => n as f64,
        (None, Some(v)) => v.len() as f64,
        (None, None) => 1.0,
    };
    if runs * seeds > MAX_RUNS as f64 {
        let field = if f.seeds.is_some() {
            "seeds"
        } else {
            "seed_list"
        };
        return Err(too_many(
            field,
            format!("{seeds:.0} seeds over {runs:.0} grid points"),
            runs * seeds,
        ));
    }
    Ok(())
}
