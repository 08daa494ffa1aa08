//! The Lanczos iteration that seeds the brackets of [`super`]: the top
//! Ritz value of a symmetric operator and its residual, from the
//! tridiagonal matrix of the iteration. Only seeds: the bracketing tests
//! are what is rigorous.

/// Top eigenvalue of a symmetric tridiagonal matrix (diagonal `a`,
/// off-diagonal `b`, `b.len() = a.len() − 1`) by Sturm-sequence bisection.
pub(super) fn tridiagonal_top(a: &[f64], b: &[f64]) -> f64 {
    let k = a.len();
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for i in 0..k {
        let r = if i > 0 { b[i - 1].abs() } else { 0.0 } + if i + 1 < k { b[i].abs() } else { 0.0 };
        lo = lo.min(a[i] - r);
        hi = hi.max(a[i] + r);
    }
    // count(x) = number of eigenvalues < x.
    let count = |x: f64| {
        let mut c = 0;
        let mut d = 1.0;
        for i in 0..k {
            let off = if i > 0 { b[i - 1] * b[i - 1] } else { 0.0 };
            d = a[i] - x - if i > 0 { off / d } else { 0.0 };
            if d == 0.0 {
                d = -f64::EPSILON * (x.abs() + 1.0);
            }
            if d < 0.0 {
                c += 1;
            }
        }
        c
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if count(mid) < k {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// An eigenvector of the symmetric tridiagonal matrix (diagonal `a`,
/// off-diagonal `b`) for its eigenvalue `theta`, by two steps of inverse
/// iteration (Thomas algorithm on `T − θI`, perturbed off singularity),
/// normalised to unit length.
pub(super) fn tridiagonal_vector(a: &[f64], b: &[f64], theta: f64) -> Vec<f64> {
    let k = a.len();
    let scale = a
        .iter()
        .chain(b)
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-300);
    let shift = theta + 1e-10 * scale;
    let mut x = vec![1.0; k];
    for _ in 0..2 {
        // Forward elimination of (T − shift·I) y = x, then back-substitution.
        let mut c = vec![0.0; k];
        let mut d = vec![0.0; k];
        for i in 0..k {
            let sub = if i > 0 { b[i - 1] } else { 0.0 };
            let mut piv = a[i] - shift - sub * if i > 0 { c[i - 1] } else { 0.0 };
            if piv.abs() < f64::EPSILON * scale {
                piv = f64::EPSILON * scale;
            }
            c[i] = if i + 1 < k { b[i] / piv } else { 0.0 };
            d[i] = (x[i] - sub * if i > 0 { d[i - 1] } else { 0.0 }) / piv;
        }
        for i in (0..k).rev() {
            x[i] = d[i] - if i + 1 < k { c[i] * x[i + 1] } else { 0.0 };
        }
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return vec![f64::NAN; k];
        }
        x.iter_mut().for_each(|v| *v /= norm);
    }
    x
}

/// The top Ritz value of a symmetric positive semi-definite operator by
/// plain Lanczos (three-term recurrence, O(n) memory, deterministic start
/// vector), stopping when it moves by less than 1e-10 relative over
/// `check_every` steps (1 where a step is dear: a shift-invert step is a
/// pair of triangular solves), when the residual below or the distance to `ceiling` (a known
/// upper bound of the spectrum) falls to `residual_tol` relative (what the
/// caller's tolerance needs: 0 never stops on it) or after `steps`,
/// with the norm of its Ritz vector's residual
/// `‖A y − θ y‖ = β_k |s_k|` (some eigenvalue lies within it of `θ`). The
/// value is an estimate from below of the largest eigenvalue, the residual
/// a guess of its distance (exact bound when the nearest eigenvalue is the
/// largest); both only seed `narrow` (in the parent module), whose tests are what is rigorous.
pub(super) fn lanczos_ritz(
    n: usize,
    steps: usize,
    check_every: usize,
    residual_tol: f64,
    ceiling: f64,
    start: Option<(Vec<f64>, Vec<f64>)>,
    mut apply: impl FnMut(&[f64], &mut [f64]),
) -> (f64, f64) {
    let check_every = check_every.max(1);
    // The start vector, and its product when the caller has it already.
    let (mut v, mut first) = match start {
        Some((s, product)) => (s, Some(product)),
        None => (
            (0..n)
                .map(|i| 1.0 + 0.5 * ((i as f64) * 0.618_033_988_75).fract())
                .collect(),
            None,
        ),
    };
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.iter_mut().for_each(|x| *x /= norm);
    let mut v_prev = vec![0.0; n];
    let mut w = vec![0.0; n];
    let (mut alphas, mut betas) = (Vec::new(), Vec::new());
    let mut beta_prev = 0.0;
    let mut last = f64::NEG_INFINITY;
    // β of the step the recurrence stopped at (0 when invariant).
    let mut beta_end = 0.0;
    for k in 0..steps.min(n).max(1) {
        match first.take() {
            Some(p) => w.iter_mut().zip(p).for_each(|(w, p)| *w = p / norm),
            None => apply(&v, &mut w),
        }
        let alpha: f64 = w.iter().zip(&v).map(|(a, b)| a * b).sum();
        for i in 0..n {
            w[i] -= alpha * v[i] + beta_prev * v_prev[i];
        }
        alphas.push(alpha);
        let beta = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        beta_end = beta;
        if !(beta > f64::EPSILON * alpha.abs().max(1e-300)) {
            beta_end = 0.0;
            break;
        }
        if (k + 1) % check_every == 0 {
            let theta = tridiagonal_top(&alphas, &betas);
            if (theta - last).abs() <= 1e-10 * theta.abs() {
                break;
            }
            if residual_tol > 0.0 {
                let s = tridiagonal_vector(&alphas, &betas, theta);
                let r = beta * s.last().map_or(f64::INFINITY, |v| v.abs());
                if r.min(ceiling - theta) <= residual_tol * theta {
                    break;
                }
            }
            last = theta;
        }
        betas.push(beta);
        for i in 0..n {
            v_prev[i] = v[i];
            v[i] = w[i] / beta;
        }
        beta_prev = beta;
    }
    betas.truncate(alphas.len().saturating_sub(1));
    let theta = tridiagonal_top(&alphas, &betas);
    let s = tridiagonal_vector(&alphas, &betas, theta);
    let residual = beta_end * s.last().map_or(f64::NAN, |v| v.abs());
    (theta, residual)
}
