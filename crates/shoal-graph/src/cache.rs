//! Analyses cached by graph: the spectrum of a graph is computed once per
//! process however many times it is asked for (`run` analyses the graph
//! and then records `λ_min(M̂)` of the same graph at `t = 0`; a sweep over
//! gains, or `shoal tune`'s candidates, analyse one graph hundreds of
//! times).
//!
//! An entry is keyed by the graph's [`Fingerprint`] (its size and a 128-bit
//! hash of its canonical CSR content: sorted rows, weights and leader links
//! bit for bit) and by what was computed. Only pure functions of the graph
//! are cached, so a hit returns exactly what recomputing would: results do
//! not depend on the cache, the order of requests or the thread count.
//! At most [`CAPACITY`] entries are kept (the oldest dropped first); each
//! is small (extreme eigenvalues, or every eigenvalue of a graph of at
//! most [`crate::spectrum::DENSE_LIMIT`] nodes).
//!
//! Not guaranteed: two different graphs with the same fingerprint would
//! share an entry. With 128 bits of hash the chance over a process's life
//! is far below that of a hardware fault.

use std::any::Any;
use std::sync::{Arc, Mutex};

/// Entries kept (oldest evicted first): a sweep or a tuning run alternates
/// between a handful of graphs at most.
pub const CAPACITY: usize = 32;

/// A graph's identity for the cache: size, number of words hashed and a
/// 128-bit hash of the content.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Fingerprint {
    n: usize,
    words: usize,
    hash: [u64; 2],
}

impl Fingerprint {
    /// The fingerprint of a graph of `n` nodes whose canonical content
    /// `for_each_word` visits, word by word (`Graph::fingerprint` hashes
    /// its CSR arrays once and keeps the result).
    pub(crate) fn hash(n: usize, for_each_word: impl FnOnce(&mut dyn FnMut(u64))) -> Self {
        // Two independent multiply–rotate lanes (seeds and multipliers
        // from the splitmix64 / wyhash families), finished by splitmix64.
        let mut a: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut b: u64 = 0xc2b2_ae3d_27d4_eb4f;
        let mut words = 0usize;
        for_each_word(&mut |w| {
            a = (a ^ w).wrapping_mul(0xa076_1d64_78bd_642f).rotate_left(31);
            b = (b ^ w.rotate_left(17))
                .wrapping_mul(0xe703_7ed1_a0b4_28db)
                .rotate_left(29);
            words += 1;
        });
        Self {
            n,
            words,
            hash: [finish(a), finish(b)],
        }
    }
}

/// A graph's fingerprint once computed: a field of `Graph` that never
/// takes part in comparing graphs (two equal graphs are equal whether or
/// not either has been hashed yet).
#[derive(Clone, Default)]
pub(crate) struct Once(pub(crate) std::sync::OnceLock<Fingerprint>);

impl PartialEq for Once {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for Once {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("..")
    }
}

fn finish(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

type Entry = (Fingerprint, &'static str, Arc<dyn Any + Send + Sync>);

static CACHE: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

fn entries() -> std::sync::MutexGuard<'static, Vec<Entry>> {
    // A panic while the lock was held cannot leave a half-written entry
    // (entries are pushed whole), so a poisoned cache is still sound.
    CACHE.lock().unwrap_or_else(|e| e.into_inner())
}

/// The value cached for `(g, what)`, if any.
pub(crate) fn peek<T: Clone + Send + Sync + 'static>(
    key: &Fingerprint,
    what: &'static str,
) -> Option<T> {
    entries()
        .iter()
        .find(|(k, w, _)| k == key && *w == what)
        .and_then(|(_, _, v)| v.downcast_ref::<T>().cloned())
}

/// `compute()` for `g`, or the value cached under `(g, what)`. The lock is
/// not held while computing (two threads asking at once may both compute;
/// both get the same value).
pub(crate) fn memo<T: Clone + Send + Sync + 'static>(
    key: &Fingerprint,
    what: &'static str,
    compute: impl FnOnce() -> T,
) -> T {
    if let Some(v) = peek(key, what) {
        return v;
    }
    let v = compute();
    let mut e = entries();
    if !e.iter().any(|(k, w, _)| k == key && *w == what) {
        if e.len() >= CAPACITY {
            e.remove(0);
        }
        e.push((*key, what, Arc::new(v.clone())));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generators;

    #[test]
    fn fingerprints_see_every_part_of_the_graph() {
        let base = generators::ring(6, 1.0, vec![1.0; 6]).unwrap();
        let same = generators::ring(6, 1.0, vec![1.0; 6]).unwrap();
        assert_eq!(base.fingerprint(), same.fingerprint());
        let mut leader = vec![1.0; 6];
        leader[3] = 1.0 + f64::EPSILON;
        let others = [
            generators::ring(6, 1.0, leader).unwrap(),
            generators::ring(6, 2.0, vec![1.0; 6]).unwrap(),
            generators::path(6, 1.0, vec![1.0; 6]).unwrap(),
            generators::ring(7, 1.0, vec![1.0; 7]).unwrap(),
        ];
        for g in &others {
            assert_ne!(base.fingerprint(), g.fingerprint(), "{g:?}");
        }
    }

    #[test]
    fn the_kept_fingerprint_is_the_hash_and_does_not_affect_equality() {
        let hashed = generators::ring(8, 1.0, vec![0.5; 8]).unwrap();
        let fresh = generators::ring(8, 1.0, vec![0.5; 8]).unwrap();
        let first = hashed.fingerprint();
        assert_eq!(first, hashed.hash());
        assert_eq!(hashed.fingerprint(), first, "asked again");
        assert_eq!(hashed, fresh, "hashed or not, equal graphs are equal");
        assert_eq!(hashed.clone().fingerprint(), first);
        assert_eq!(fresh.fingerprint(), first);
    }

    #[test]
    fn memo_computes_once_per_graph_and_kind() {
        let g = generators::ring(9, 1.0, vec![0.5; 9]).unwrap();
        let key = g.fingerprint();
        let mut calls = 0;
        let a = memo(&key, "test: once", || {
            calls += 1;
            41
        });
        let b = memo(&key, "test: once", || {
            calls += 1;
            0
        });
        assert_eq!((a, b, calls), (41, 41, 1));
        // Another kind on the same graph is another entry.
        assert_eq!(memo(&key, "test: other", || 7), 7);
    }
}
