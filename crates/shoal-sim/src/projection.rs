//! The small QP of the safety filter, solved exactly: the point of a
//! polyhedron nearest a given point.
//!
//! ```text
//!   minimise ‖u − u₀‖²   over u ∈ ℝᴰ   subject to   aₖᵀu ≤ bₖ,  k = 1..m
//! ```
//!
//! **Method.** `u₀` itself when it meets every row (one pass: the usual
//! case in a filter). Otherwise the dual active-set method of Goldfarb and
//! Idnani (1983) for an identity Hessian ([`Rows::dual_active_set`]): from
//! `u₀`, the most violated row enters and its multiplier grows, moving `u`
//! within the active rows' intersection, until the row is met or an active
//! multiplier reaches zero (that row leaves); every iterate is optimal for
//! the rows it has met, so the first that meets all is the answer, and a
//! violated row no step can reduce proves the polyhedron empty. A few
//! iterations of `O(m)` each in 2 or 3 unknowns.
//!
//! Should it stall (nearly dependent active normals), the exhaustive search
//! ([`Rows::exhaustive`]): for a set `S` of at most `D` independent rows, the
//! point nearest `u₀` on `{aₖᵀu = bₖ, k ∈ S}` is `u_S = u₀ − A_Sᵀλ` with
//! `(A_S A_Sᵀ)λ = A_S u₀ − b_S`; if `λ ≥ 0`, `u_S` is the projection onto
//! the polyhedron of `S`'s rows alone, which contains the feasible set, so
//! if `u_S` meets every other row it is the answer. Sets are tried by size
//! (1, …, `D`); the optimum's active set, reduced by Carathéodory to at most
//! `D` independent rows with positive multipliers, is among them. `O(m^{D+1})`.
//! The exhaustive search refines its active rows once (nearly dependent
//! rows); the tests check both against each other and against clarabel.
//!
//! **Not guaranteed**: the tolerance of "meets a row" is `FEASIBLE_TOL`
//! relative to the row's scale; rows are expected normalised (`‖aₖ‖ = 1`),
//! which [`Rows::push`] does. An empty polyhedron gives `None`; the filter
//! then relaxes its soft rows ([`Rows::solve_relaxed`]).

use arrayvec::ArrayVec;

/// Most rows a problem holds: the filter's 2·D box rows and 34–36 barrier
/// rows (a vehicle seldom hears more neighbours whose rows reach into its
/// box; the filter keeps the most demanding and reports the sample when it
/// must drop one). Held on the stack, uninitialised until pushed.
pub const MAX_ROWS: usize = 40;

/// How far past a row a point may be and still meet it (m/s or m/s² for
/// the filter's normalised rows): rounding of the solves, not a modelling
/// margin.
const FEASIBLE_TOL: f64 = 1e-10;

/// One row `aᵀu ≤ b`, normalised; `soft` rows may be relaxed when the
/// polyhedron is empty (the barriers), the others not (the limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row<const D: usize> {
    /// The unit normal `a`.
    pub a: [f64; D],
    /// The bound `b`.
    pub b: f64,
    /// Whether [`Rows::solve_relaxed`] may raise `b`.
    pub soft: bool,
}

/// What [`Rows::dual_active_set`] ended with.
// Returned by value once per solve on the filter's hot path: boxing the
// solution would allocate there.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dual<const D: usize> {
    /// The nearest point.
    Solved(Solution<D>),
    /// The rows have no common point.
    Empty,
    /// Degenerate rows (nearly dependent active normals) or the iteration
    /// cap: no answer from this method.
    Stalled,
}

/// The solution and its multipliers, one per row (0 off the active set).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution<const D: usize> {
    /// The nearest feasible point.
    pub u: [f64; D],
    /// KKT multipliers `λₖ ≥ 0`: `u − u₀ + Σ λₖ aₖ = 0`.
    pub lambda: [f64; MAX_ROWS],
    /// How much every soft row's bound was raised to find `u` (0 when the
    /// problem was feasible as given).
    pub slack: f64,
}

/// The rows of one problem, held on the stack (uninitialised until
/// pushed: an empty problem costs nothing to make).
#[derive(Debug, Clone, Default)]
pub struct Rows<const D: usize> {
    rows: ArrayVec<Row<D>, MAX_ROWS>,
}

fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    (0..D).map(|k| a[k] * b[k]).sum()
}

impl<const D: usize> Rows<D> {
    /// The rows so far.
    pub fn as_slice(&self) -> &[Row<D>] {
        &self.rows
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Whether the rows are full.
    pub fn is_full(&self) -> bool {
        self.rows.is_full()
    }

    /// Adds `aᵀu ≤ b`, normalised; a zero normal is dropped (it constrains
    /// nothing, or, with `b < 0`, everything: the caller's rows never have
    /// one). Returns false when full.
    pub fn push(&mut self, a: [f64; D], b: f64, soft: bool) -> bool {
        let n = dot(&a, &a).sqrt();
        if n == 0.0 || !n.is_finite() {
            return true;
        }
        if self.is_full() {
            return false;
        }
        self.rows.push(Row {
            a: a.map(|x| x / n),
            b: b / n,
            soft,
        });
        true
    }

    /// Replaces row `k`.
    pub fn set(&mut self, k: usize, row: Row<D>) {
        self.rows[k] = row;
    }

    fn meets(&self, u: &[f64; D], raise: f64) -> bool {
        self.as_slice().iter().all(|r| {
            let b = if r.soft { r.b + raise } else { r.b };
            dot(&r.a, u) <= b + FEASIBLE_TOL * (1.0 + b.abs())
        })
    }

    /// The point nearest `u0` meeting every row (soft rows raised by
    /// `raise`), or `None` when there is none: `u0` itself when it meets
    /// them, else the dual active-set method ([`Rows::dual_active_set`]),
    /// else — should that stall on degenerate rows — the exhaustive search
    /// of active sets ([`Rows::exhaustive`]).
    pub fn solve(&self, u0: &[f64; D], raise: f64) -> Option<Solution<D>> {
        if self.meets(u0, raise) {
            return Some(Solution {
                u: *u0,
                lambda: [0.0; MAX_ROWS],
                slack: raise,
            });
        }
        match self.dual_active_set(u0, raise) {
            Dual::Solved(s) => Some(s),
            Dual::Empty => None,
            Dual::Stalled => self.exhaustive(u0, raise),
        }
    }

    fn bound(&self, k: usize, raise: f64) -> f64 {
        let r = &self.rows[k];
        if r.soft {
            r.b + raise
        } else {
            r.b
        }
    }

    /// The dual active-set method of Goldfarb and Idnani (1983) for an
    /// identity Hessian. From the unconstrained optimum `u0`, the most
    /// violated row `p` enters: its multiplier grows along
    /// `u ← u − t·z`, `z = a_p − N r`, `r = (NᵀN)⁻¹Nᵀa_p` (`N` the active
    /// normals), which keeps the active rows active; the step stops where
    /// `p` is met (a full step: `p` joins the active set) or where an active
    /// multiplier reaches zero (that row leaves, and `p` goes on). Every
    /// iterate is optimal for the rows met so far, so the first iterate
    /// meeting every row is the answer; a violated row that neither a
    /// primal nor a dual step can reduce proves the rows have no common
    /// point. At most `D` rows are active (they stay independent).
    pub fn dual_active_set(&self, u0: &[f64; D], raise: f64) -> Dual<D> {
        let mut u = *u0;
        let mut lambda = [0.0; MAX_ROWS];
        let mut active = [0usize; 3];
        let mut na = 0usize;
        for _ in 0..4 * MAX_ROWS {
            // The most violated row.
            let mut p = usize::MAX;
            let mut worst = 0.0;
            for k in 0..self.rows.len() {
                let b = self.bound(k, raise);
                let v = dot(&self.rows[k].a, &u) - b;
                if v > FEASIBLE_TOL * (1.0 + b.abs()) && v > worst {
                    worst = v;
                    p = k;
                }
            }
            if p == usize::MAX {
                return Dual::Solved(Solution {
                    u,
                    lambda,
                    slack: raise,
                });
            }
            let ap = self.rows[p].a;
            // Raise λ_p until row p is met, dropping rows whose multiplier
            // reaches zero on the way.
            loop {
                let mut g = [[0.0; 3]; 3];
                let mut rhs = [0.0; 3];
                for x in 0..na {
                    for y in 0..na {
                        g[x][y] = dot(&self.rows[active[x]].a, &self.rows[active[y]].a);
                    }
                    rhs[x] = dot(&self.rows[active[x]].a, &ap);
                }
                let Some(r) = solve_small(&g, &rhs, na) else {
                    return Dual::Stalled;
                };
                let mut z = ap;
                for x in 0..na {
                    for c in 0..D {
                        z[c] -= r[x] * self.rows[active[x]].a[c];
                    }
                }
                let zz = dot(&z, &z);
                // Dual step: the first active multiplier to reach zero.
                let mut t1 = f64::INFINITY;
                let mut leave = usize::MAX;
                for x in 0..na {
                    if r[x] > 1e-12 {
                        let t = lambda[active[x]] / r[x];
                        if t < t1 {
                            t1 = t;
                            leave = x;
                        }
                    }
                }
                let viol = dot(&ap, &u) - self.bound(p, raise);
                let t2 = if zz > 1e-14 { viol / zz } else { f64::INFINITY };
                let t = t1.min(t2);
                if !t.is_finite() {
                    return Dual::Empty;
                }
                for c in 0..D {
                    u[c] -= t * z[c];
                }
                for x in 0..na {
                    lambda[active[x]] = (lambda[active[x]] - t * r[x]).max(0.0);
                }
                lambda[p] += t;
                if t2 <= t1 {
                    if na == D.min(3) {
                        return Dual::Stalled;
                    }
                    active[na] = p;
                    na += 1;
                    break;
                }
                // Row `leave` leaves the active set.
                lambda[active[leave]] = 0.0;
                active.copy_within(leave + 1..na, leave);
                na -= 1;
            }
        }
        Dual::Stalled
    }

    /// The exhaustive search of active sets (see the module docs): exact
    /// whenever the rows have a common point, slower than
    /// [`Rows::dual_active_set`] — the fallback when that one stalls, and
    /// its check in the tests.
    pub fn exhaustive(&self, u0: &[f64; D], raise: f64) -> Option<Solution<D>> {
        let mut out = Solution {
            u: *u0,
            lambda: [0.0; MAX_ROWS],
            slack: raise,
        };
        if self.meets(u0, raise) {
            return Some(out);
        }
        let m = self.rows.len();
        let b = |k: usize| {
            let r = &self.rows[k];
            if r.soft {
                r.b + raise
            } else {
                r.b
            }
        };
        // A set whose rows u0 all meets projects u0 onto itself: only sets
        // holding a row u0 breaks are tried.
        let mut idx = [0usize; 3];
        for size in 1..=D.min(3) {
            let mut found: Option<([f64; D], [f64; 3], [usize; 3])> = None;
            combinations(m, size, &mut idx, &mut |s: &[usize]| {
                if found.is_some() || s.iter().all(|&k| dot(&self.rows[k].a, u0) <= b(k)) {
                    return;
                }
                if let Some((u, lam)) = self.affine_projection(u0, s, &b) {
                    if lam[..size].iter().all(|&l| l >= -1e-12) && self.meets(&u, raise) {
                        let mut ks = [0; 3];
                        ks[..size].copy_from_slice(s);
                        found = Some((u, lam, ks));
                    }
                }
            });
            if let Some((u, lam, ks)) = found {
                out.u = u;
                for (j, &k) in ks[..size].iter().enumerate() {
                    out.lambda[k] = lam[j].max(0.0);
                }
                return Some(out);
            }
        }
        None
    }

    /// The point nearest `u0` on `{aₖᵀu = bₖ, k ∈ s}` and its multipliers,
    /// or `None` when the rows of `s` are (nearly) dependent.
    fn affine_projection(
        &self,
        u0: &[f64; D],
        s: &[usize],
        b: &impl Fn(usize) -> f64,
    ) -> Option<([f64; D], [f64; 3])> {
        let k = s.len();
        let mut g = [[0.0; 3]; 3];
        let mut rhs = [0.0; 3];
        for p in 0..k {
            for q in 0..k {
                g[p][q] = dot(&self.rows[s[p]].a, &self.rows[s[q]].a);
            }
            rhs[p] = dot(&self.rows[s[p]].a, u0) - b(s[p]);
        }
        let mut lam = solve_small(&g, &rhs, k)?;
        let mut u = *u0;
        for p in 0..k {
            for c in 0..D {
                u[c] -= lam[p] * self.rows[s[p]].a[c];
            }
        }
        // One step of iterative refinement: nearly dependent rows leave
        // the active rows missed by rounding × the Gram matrix's condition.
        let mut res = [0.0; 3];
        for p in 0..k {
            res[p] = dot(&self.rows[s[p]].a, &u) - b(s[p]);
        }
        if let Some(dl) = solve_small(&g, &res, k) {
            for p in 0..k {
                lam[p] += dl[p];
                for c in 0..D {
                    u[c] -= dl[p] * self.rows[s[p]].a[c];
                }
            }
        }
        Some((u, lam))
    }

    /// The nearest point when the rows may have no common point: the soft
    /// rows' bounds raised by the least amount that leaves one (found by
    /// bisection to `1e-9` relative), with that amount as the slack.
    /// `None` only when the hard rows alone have no common point.
    pub fn solve_relaxed(&self, u0: &[f64; D]) -> Option<Solution<D>> {
        if let Some(s) = self.solve(u0, 0.0) {
            return Some(s);
        }
        // A point meeting the hard rows, and the raise it needs there.
        let mut only_hard = Rows::<D>::default();
        for r in self.as_slice().iter().filter(|r| !r.soft) {
            only_hard.rows.push(*r);
        }
        let base = only_hard.solve(u0, 0.0)?;
        let mut hi = self
            .as_slice()
            .iter()
            .filter(|r| r.soft)
            .map(|r| dot(&r.a, &base.u) - r.b)
            .fold(0.0_f64, f64::max)
            .max(1e-12);
        let mut lo = 0.0;
        while self.solve(u0, hi).is_none() {
            hi *= 2.0;
        }
        for _ in 0..80 {
            if hi - lo <= 1e-9 * hi.max(1e-12) {
                break;
            }
            let mid = 0.5 * (lo + hi);
            if self.solve(u0, mid).is_some() {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        self.solve(u0, hi)
    }
}

/// Calls `f` with every `size`-subset of `0..m` in lexicographic order.
fn combinations(m: usize, size: usize, idx: &mut [usize; 3], f: &mut impl FnMut(&[usize])) {
    fn rec(
        start: usize,
        depth: usize,
        m: usize,
        size: usize,
        idx: &mut [usize; 3],
        f: &mut impl FnMut(&[usize]),
    ) {
        if depth == size {
            f(&idx[..size]);
            return;
        }
        for k in start..m {
            idx[depth] = k;
            rec(k + 1, depth + 1, m, size, idx, f);
        }
    }
    rec(0, 0, m, size, idx, f);
}

/// Solves the `k × k` (k ≤ 3) symmetric system `g x = r` by Gaussian
/// elimination with partial pivoting; `None` when it is (nearly) singular
/// (a pivot below `1e-12` of a unit-row Gram matrix: rows within ~1e-6 rad
/// of parallel).
fn solve_small(g: &[[f64; 3]; 3], r: &[f64; 3], k: usize) -> Option<[f64; 3]> {
    let mut a = *g;
    let mut b = *r;
    for col in 0..k {
        let p = (col..k).max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))?;
        if a[p][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, p);
        b.swap(col, p);
        for row in col + 1..k {
            let f = a[row][col] / a[col][col];
            for c in col..k {
                a[row][c] -= f * a[col][c];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..k).rev() {
        let s: f64 = (row + 1..k).map(|c| a[row][c] * x[c]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows2(list: &[([f64; 2], f64)]) -> Rows<2> {
        let mut r = Rows::default();
        for (a, b) in list {
            r.push(*a, *b, true);
        }
        r
    }

    #[test]
    fn a_feasible_point_is_its_own_projection() {
        let r = rows2(&[([1.0, 0.0], 1.0), ([0.0, 1.0], 1.0)]);
        let s = r.solve(&[0.5, -3.0], 0.0).unwrap();
        assert_eq!(s.u, [0.5, -3.0]);
        assert_eq!(s.lambda[..2], [0.0, 0.0]);
    }

    #[test]
    fn one_violated_row_projects_onto_its_line() {
        let r = rows2(&[([1.0, 1.0], 0.0)]);
        let s = r.solve(&[1.0, 1.0], 0.0).unwrap();
        assert!(
            (s.u[0]).abs() < 1e-15 && (s.u[1]).abs() < 1e-15,
            "{:?}",
            s.u
        );
        // λ = distance along the unit normal: √2.
        assert!((s.lambda[0] - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_corner_needs_two_rows() {
        // u ≤ 0 and v ≤ 0 from (1, 2): the corner (0, 0).
        let r = rows2(&[([1.0, 0.0], 0.0), ([0.0, 1.0], 0.0)]);
        let s = r.solve(&[1.0, 2.0], 0.0).unwrap();
        assert_eq!(s.u, [0.0, 0.0]);
        assert_eq!(s.lambda[..2], [1.0, 2.0]);
    }

    #[test]
    fn the_projection_onto_one_violated_row_may_break_another() {
        // From (2, 0.5): u ≤ 1 alone gives (1, 0.5), which breaks
        // u + v ≤ 1; the answer is the corner... or the edge u + v = 1?
        // Nearest point of {u ≤ 1, u + v ≤ 1} to (2, 0.5): on u + v = 1,
        // (1.25, -0.25) breaks u ≤ 1; so the corner (1, 0).
        let r = rows2(&[([1.0, 0.0], 1.0), ([1.0, 1.0], 1.0)]);
        let s = r.solve(&[2.0, 0.5], 0.0).unwrap();
        assert!(
            (s.u[0] - 1.0).abs() < 1e-14 && s.u[1].abs() < 1e-14,
            "{:?}",
            s.u
        );
    }

    #[test]
    fn an_empty_polyhedron_has_no_solution_and_relaxes() {
        // u ≤ -1 (soft) and u ≥ 0 (hard).
        let mut r = Rows::<2>::default();
        r.push([1.0, 0.0], -1.0, true);
        r.push([-1.0, 0.0], 0.0, false);
        assert!(r.solve(&[0.5, 0.0], 0.0).is_none());
        let s = r.solve_relaxed(&[0.5, 0.0]).unwrap();
        assert!((s.slack - 1.0).abs() < 1e-8, "{}", s.slack);
        assert!(s.u[0].abs() < 1e-8, "{:?}", s.u);
    }

    #[test]
    fn dependent_rows_are_skipped() {
        // The same line twice: the projection still lands on it.
        let r = rows2(&[([1.0, 0.0], 0.0), ([2.0, 0.0], 0.0), ([0.0, 1.0], 5.0)]);
        let s = r.solve(&[3.0, 0.0], 0.0).unwrap();
        assert_eq!(s.u, [0.0, 0.0]);
    }
}
