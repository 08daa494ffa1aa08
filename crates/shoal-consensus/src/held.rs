//! Sampled-data stability when neighbours are heard only now and then
//! (docs/theory.md §13, "What `check` says of a network").
//!
//! On an acoustic network a follower hears each neighbour once per cycle,
//! not every control sample: its law runs every `h` on the last copy it
//! holds, or on that copy propagated with its velocity. The ZOH test of §6
//! (per eigenvalue of `M`) then no longer applies: copies refresh at
//! different samples for different senders, so the loop is a periodic (or
//! quasi-periodic, when the cycle is not a multiple of `h`) linear system
//! that does not decompose on `M`'s eigenvectors.
//!
//! This module measures its growth directly: the linear part of law B
//! (eq. 22 without its sign term), per coordinate,
//! `u_i = −Σ_j a_ij(x_i − x̃_j) − b_i x_i − α(Σ_j a_ij(v_i − ṽ_j) + b_i v_i)`,
//! `x`, `v` the tracking and velocity errors, `x̃_j`, `ṽ_j` the copy of `j`
//! that `i` holds (`x̃_j = x_j(m) + v_j(m)·(k − m)h` with constant-velocity
//! prediction, `x_j(m)` without; `m` the sample the copy is from), the
//! leader known at every sample (its plan); `x ← x + hv + h²u/2`,
//! `v ← v + hu` (zero-order hold). The state is the errors, their last
//! `max_lag` samples (a frame carries an older sample than the one it is
//! read at) and the copies. Its top Lyapunov exponent, from one trajectory
//! renormalised at every sample, is the mean growth per sample: below 0
//! the loop decays, above it diverges.
//!
//! With prediction and a leader of constant velocity the copies' error is
//! exactly what the copy predicts; without prediction the leader's motion
//! since the copy's sample adds a forcing `v_0·age` that this test does
//! not see (a standing error, not an instability: docs/theory.md §13).
//!
//! Not guaranteed: losses are not in the schedule (a lost frame holds the
//! copy one more cycle: test the cycle that losses make); one copy per
//! sender is shared by all receivers (propagation differences within a
//! sample ignored); the sign term and actuator limits are left out, as in
//! §6; an estimate over `samples`, so a loop within about `1/samples` of
//! the boundary may be misjudged.

use shoal_graph::Graph;

/// When copies refresh: at sample `k`, every sender whose frame is read,
/// with the sample its content is from.
pub trait Schedule {
    /// Fills `out` with `(sender, sample)` pairs read at sample `k`.
    fn refreshed(&self, k: u64, out: &mut Vec<(usize, u64)>);
}

impl<F: Fn(u64, &mut Vec<(usize, u64)>)> Schedule for F {
    fn refreshed(&self, k: u64, out: &mut Vec<(usize, u64)>) {
        self(k, out)
    }
}

/// A law whose linear part is `u = −Eξ − αEv` (law B's, eq. 22, without
/// its sign term): what [`HeldLoop`] needs of it
/// (`Theorem::linear_part`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearPart {
    /// The velocity gain α.
    pub alpha: f64,
}

/// The law and its sampling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldLoop<'a> {
    /// Who hears whom, and the leader's links.
    pub graph: &'a Graph,
    /// Law B's velocity gain α.
    pub alpha: f64,
    /// Control period `h` (s).
    pub h: f64,
    /// Whether receivers propagate copies with their velocity.
    pub predict: bool,
    /// The oldest sample a frame may carry, in samples before it is read.
    pub max_lag: usize,
}

/// The measured growth of a [`HeldLoop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Growth {
    /// Mean growth factor per sample (`< 1`: decays).
    pub per_sample: f64,
    /// Samples measured (after a burn-in of a quarter as many).
    pub samples: u64,
}

impl Growth {
    /// The growth over `seconds` of a loop at period `h`.
    pub fn over(&self, seconds: f64, h: f64) -> f64 {
        self.per_sample.powf(seconds / h)
    }

    /// Whether the loop decays.
    pub fn decays(&self) -> bool {
        self.per_sample < 1.0
    }
}

impl HeldLoop<'_> {
    /// The loop's growth over `samples` samples with copies refreshed by
    /// `schedule`.
    pub fn growth(&self, schedule: &impl Schedule, samples: u64) -> Growth {
        let g = self.graph;
        let n = g.n();
        let d = self.max_lag + 1;
        let h = self.h;
        // A fixed, generic start (every mode excited): deterministic.
        let mut hx: Vec<Vec<f64>> = vec![
            (0..n)
                .map(|i| (1.0 + i as f64 * 0.618_034).sin() + 0.3)
                .collect();
            d
        ];
        let mut hv: Vec<Vec<f64>> = vec![
            (0..n)
                .map(|i| (2.0 + i as f64 * 1.324_718).cos() - 0.2)
                .collect();
            d
        ];
        let mut cx = hx[0].clone();
        let mut cv = hv[0].clone();
        let mut stamp = vec![0u64; n];
        let mut head = 0usize; // hx[head] is the current sample
        let mut fresh = Vec::new();
        let mut u = vec![0.0; n];
        let burn = samples / 4;
        let mut log_sum = 0.0;
        for k in 0..burn + samples {
            fresh.clear();
            schedule.refreshed(k, &mut fresh);
            for &(j, m) in &fresh {
                let lag = (k.saturating_sub(m) as usize).min(d - 1).min(k as usize);
                let at = (head + d - lag) % d;
                cx[j] = hx[at][j];
                cv[j] = hv[at][j];
                stamp[j] = k - lag as u64;
            }
            let (x, v) = (&hx[head], &hv[head]);
            for (i, ui) in u.iter_mut().enumerate() {
                let b = g.leader()[i];
                let (mut ex, mut ev) = (b * x[i], b * v[i]);
                for (&j, &a) in g.row_neighbours(i).iter().zip(g.row_weights(i)) {
                    let j = j as usize;
                    let age = if self.predict {
                        (k - stamp[j]) as f64 * h
                    } else {
                        0.0
                    };
                    ex += a * (x[i] - (cx[j] + cv[j] * age));
                    ev += a * (v[i] - cv[j]);
                }
                *ui = -ex - self.alpha * ev;
            }
            let next = (head + 1) % d;
            for i in 0..n {
                let (xi, vi) = (hx[head][i], hv[head][i]);
                hx[next][i] = xi + h * vi + 0.5 * h * h * u[i];
                hv[next][i] = vi + h * u[i];
            }
            head = next;
            // Renormalise the whole state (errors, their history, copies).
            let norm = hx
                .iter()
                .chain(&hv)
                .flatten()
                .chain(&cx)
                .chain(&cv)
                .map(|z| z * z)
                .sum::<f64>()
                .sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                return Growth {
                    per_sample: if norm == 0.0 { 0.0 } else { f64::INFINITY },
                    samples: k + 1,
                };
            }
            let s = 1.0 / norm;
            for z in hx.iter_mut().chain(hv.iter_mut()) {
                z.iter_mut().for_each(|z| *z *= s);
            }
            cx.iter_mut().chain(cv.iter_mut()).for_each(|z| *z *= s);
            if k >= burn {
                log_sum += norm.ln();
            }
        }
        Growth {
            per_sample: (log_sum / samples as f64).exp(),
            samples,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shoal_graph::algebra::{zoh_radius_second_order, SpectralData};
    use shoal_graph::generators;

    fn every_sample(n: usize) -> impl Fn(u64, &mut Vec<(usize, u64)>) {
        move |k, out| out.extend((0..n).map(|j| (j, k)))
    }

    #[test]
    fn heard_every_sample_it_is_the_zoh_test() {
        // Copies refreshed at every sample with the current state: the
        // loop is the ZOH map of §6, whose growth is its largest modal
        // radius over the eigenvalues of M.
        let g = generators::ring(5, 1.0, vec![4.0, 6.0, 8.0, 10.0, 12.0]).unwrap();
        let spec = SpectralData::of(&g).unwrap();
        for (alpha, h) in [(0.3, 0.3), (1.0, 0.3), (0.3, 0.05)] {
            let l = HeldLoop {
                graph: &g,
                alpha,
                h,
                predict: false,
                max_lag: 2,
            };
            let gr = l.growth(&every_sample(5), 4000);
            let (_, rho) = spec.range_of(|lam| zoh_radius_second_order(lam, alpha, h));
            assert!(
                (gr.per_sample - rho).abs() < 2e-3 * rho.max(1.0),
                "alpha {alpha}, h {h}: {} vs {rho}",
                gr.per_sample
            );
            assert_eq!(gr.decays(), rho < 1.0);
        }
    }

    /// A TDMA-like schedule: sender j refreshed every `cycle` samples, in
    /// its own slot, its content `lag` samples old.
    fn tdma(n: usize, slot: u64, lag: u64) -> impl Fn(u64, &mut Vec<(usize, u64)>) {
        move |k, out| {
            let cycle = slot * n as u64;
            for j in 0..n {
                let read = j as u64 * slot + lag;
                if k >= read && (k - read) % cycle == 0 {
                    out.push((j, k - lag));
                }
            }
        }
    }

    #[test]
    fn held_copies_can_resonate_and_prediction_can_hurt() {
        // Five followers on a ring of unit weights, a weak leader (0.05),
        // α = 0.3, h = 0.1 s, frames read 2 samples after they are sent.
        // Heard at every sample the loop decays; held for a cycle of
        // 5 × 2 samples it grows (a parametric resonance), yet it decays
        // again on a 5 × 10 sample cycle: stability is not monotone in the
        // cycle, which is why `check` scans cycles instead of bisecting.
        // Propagating the copies with their velocity over that long cycle
        // makes the loop grow where holding them does not.
        let g = generators::ring(5, 1.0, vec![0.05; 5]).unwrap();
        let at = |predict, slot| {
            HeldLoop {
                graph: &g,
                alpha: 0.3,
                h: 0.1,
                predict,
                max_lag: 3,
            }
            .growth(&tdma(5, slot, 2), 8000)
        };
        let every = HeldLoop {
            graph: &g,
            alpha: 0.3,
            h: 0.1,
            predict: false,
            max_lag: 3,
        }
        .growth(&every_sample(5), 8000);
        assert!(every.decays(), "{every:?}");
        assert!(!at(false, 2).decays(), "{:?}", at(false, 2));
        assert!(at(false, 10).decays(), "{:?}", at(false, 10));
        assert!(!at(true, 10).decays(), "{:?}", at(true, 10));
        // Growth per second, for the record of the numbers above.
        assert!(at(false, 2).over(1.0, 0.1) > 1.03);
        assert!(at(true, 10).over(1.0, 0.1) > 1.1);
    }
}
