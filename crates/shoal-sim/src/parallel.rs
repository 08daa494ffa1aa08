//! Per-agent passes over the fleet, on rayon's pool for large fleets.
//!
//! Determinism: each element is processed independently and in groups that
//! do not depend on the thread count, so a pass gives the same result
//! serial or parallel, on any number of threads.

use rayon::prelude::*;

/// Followers above which per-agent work is spread over rayon's threads
/// (below it the fork/join overhead outweighs the work).
pub const PARALLEL_THRESHOLD: usize = 4096;

/// Runs `f(i, &mut v[i])` for every element, in parallel if asked.
pub(crate) fn each_mut<T: Send>(
    v: &mut [T],
    parallel: bool,
    f: impl Fn(usize, &mut T) + Sync + Send,
) {
    if parallel {
        v.par_iter_mut().enumerate().for_each(|(i, x)| f(i, x));
    } else {
        v.iter_mut().enumerate().for_each(|(i, x)| f(i, x));
    }
}

/// Rayon tasks per thread in [`each_group_mut2`]: enough to even out a
/// thread that falls behind, few enough that scheduling costs nothing.
const TASKS_PER_THREAD: usize = 8;

/// Runs `group(i, [&mut a[i], …, &mut a[i+G-1]], [&mut b[i], …])` over the
/// groups `(0‥G−1), (G‥2G−1), …` and `one(i, &mut a[i], &mut b[i])` on the
/// last `len % G` elements, in parallel (contiguous tasks of a multiple of
/// `G` elements, [`TASKS_PER_THREAD`] per thread) if asked, so the groups are
/// the same whatever the thread count. `group` must compute exactly what
/// `G` calls of `one` would.
pub(crate) fn each_group_mut2<const G: usize, A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    parallel: bool,
    one: impl Fn(usize, &mut A, &mut B) + Sync + Send,
    group: impl Fn(usize, [&mut A; G], [&mut B; G]) + Sync + Send,
) {
    let run = |i0: usize, a: &mut [A], b: &mut [B]| {
        let mut ga = a.chunks_exact_mut(G);
        let mut gb = b.chunks_exact_mut(G);
        let mut i = i0;
        for (x, y) in (&mut ga).zip(&mut gb) {
            if let (Ok(x), Ok(y)) = (<&mut [A; G]>::try_from(x), <&mut [B; G]>::try_from(y)) {
                group(i, x.each_mut(), y.each_mut());
            }
            i += G;
        }
        for (x, y) in ga.into_remainder().iter_mut().zip(gb.into_remainder()) {
            one(i, x, y);
            i += 1;
        }
    };
    if parallel {
        // A task size that is a multiple of G, so that groups never
        // straddle two tasks.
        let tasks = TASKS_PER_THREAD * rayon::current_num_threads();
        let chunk = a.len().div_ceil(tasks).max(G).next_multiple_of(G);
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(c, (x, y))| run(c * chunk, x, y));
    } else {
        run(0, a, b);
    }
}
