//! Commands set from outside the engine, between steps: the command-filter
//! step's way for a program (a learning controller, a person at a
//! notebook) to fly chosen followers while the others keep their law.
//!
//! [`External`] wraps the scenario's own filter `F`. At every control
//! sample, a follower with a command set in its [`ExternalCommands`] takes
//! that command instead of its law's (law output and formation
//! feed-forward both replaced: the command is the whole of it, in the
//! law's own kind — an acceleration for second-order laws, a velocity for
//! first-order ones); `F` then filters it as it filters a law's (a safety
//! filter keeps an externally flown follower clear of the others too). A
//! follower without one is untouched.
//!
//! The commands are atomics read with relaxed ordering: the engine reads
//! them from its worker threads during a step, the owner writes them only
//! between steps (it holds the world then), so every step sees the
//! commands set before it. Not guaranteed: commands changed *during* a
//! step (from another thread) take effect at some sample of it.

use crate::filter::{CommandFilter, FilterInput, Filtered};
use shoal_consensus::Inbox;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// Per-follower commands set from outside (see the module docs).
#[derive(Debug)]
pub struct ExternalCommands {
    width: usize,
    set: Vec<AtomicBool>,
    values: Vec<AtomicU64>,
}

impl ExternalCommands {
    /// None set, for `n` followers of `width` coordinates.
    pub fn new(n: usize, width: usize) -> Self {
        Self {
            width,
            set: (0..n).map(|_| AtomicBool::new(false)).collect(),
            values: (0..n * width).map(|_| AtomicU64::new(0)).collect(),
        }
    }

    /// The number of followers.
    pub fn len(&self) -> usize {
        self.set.len()
    }

    /// Whether there are no followers.
    pub fn is_empty(&self) -> bool {
        self.set.is_empty()
    }

    /// Coordinates per command.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Sets follower `i`'s (0-based) command; `None` when `i` is out of
    /// range or `command` has the wrong length.
    pub fn set(&self, i: usize, command: &[f64]) -> Option<()> {
        if i >= self.len() || command.len() != self.width {
            return None;
        }
        for (c, v) in command.iter().enumerate() {
            self.values[i * self.width + c].store(v.to_bits(), Ordering::Relaxed);
        }
        self.set[i].store(true, Ordering::Relaxed);
        Some(())
    }

    /// Gives follower `i` back to its law.
    pub fn release(&self, i: usize) {
        if let Some(s) = self.set.get(i) {
            s.store(false, Ordering::Relaxed);
        }
    }

    /// Follower `i`'s command, if one is set.
    pub fn get<const P: usize>(&self, i: usize) -> Option<[f64; P]> {
        if P != self.width || !self.set.get(i)?.load(Ordering::Relaxed) {
            return None;
        }
        Some(std::array::from_fn(|c| {
            f64::from_bits(self.values[i * P + c].load(Ordering::Relaxed))
        }))
    }
}

/// The scenario's filter `F` after the commands set from outside (see the
/// module docs).
#[derive(Debug, Clone)]
pub struct External<F> {
    /// The commands; shared with whoever sets them.
    pub commands: Arc<ExternalCommands>,
    /// What filters every command afterwards.
    pub then: F,
}

impl<const P: usize, F: CommandFilter<P>> CommandFilter<P> for External<F> {
    #[inline]
    fn filter<I: Inbox<P>>(&self, cx: &FilterInput<'_, I, P>, command: &mut [f64; P]) -> Filtered {
        // A command set from outside is not filter activity: the figures
        // are `then`'s alone.
        if let Some(c) = self.commands.get::<P>(cx.i) {
            *command = c;
        }
        self.then.filter(cx, command)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_are_set_read_and_released_per_follower() {
        let c = ExternalCommands::new(3, 2);
        assert_eq!(c.get::<2>(1), None);
        assert_eq!(c.set(1, &[0.5, -0.25]), Some(()));
        assert_eq!(c.get::<2>(1), Some([0.5, -0.25]));
        assert_eq!(c.get::<2>(0), None);
        assert_eq!(c.get::<3>(1), None, "wrong width");
        assert_eq!(c.set(3, &[0.0, 0.0]), None, "out of range");
        assert_eq!(c.set(0, &[0.0]), None, "wrong length");
        c.release(1);
        assert_eq!(c.get::<2>(1), None);
    }
}
