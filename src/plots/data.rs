//! What the plotting layer receives: every series decimated by a min/max
//! envelope, never by dropping samples, so that no extreme is hidden.
//!
//! A run records up to millions of frames; a 1000-px plot cannot show more
//! than about two points per pixel column. Each series is cut into
//! buckets of `stride` consecutive samples and each bucket keeps its
//! smallest and its largest value, in the order they occurred (the "M4"
//! idea without the first/last points, which a polyline through the
//! extremes does not need): the drawn line then reaches every extreme of
//! the data, and a signal chattering ±2 m every sample is drawn as a ±2 m
//! band, not as the smooth curve that every k-th sample happens to trace.
//! Plan-view paths keep, per bucket, the points of smallest and largest x
//! and y (the bucket's bounding box is drawn exactly).
//!
//! Snapshots (the formation at a few instants, the GIF's frames) are
//! instants, not series: they are taken every k-th frame, which is right.

use shoal_sim::Frame;

/// Buckets per series: two points per pixel column of a 1000-px plot.
pub const BUCKETS: usize = 1000;

/// Most snapshots kept (GIF frames, formation instants).
pub const SNAPSHOTS: usize = 200;

/// A time series decimated to the smallest and largest value of each
/// bucket of `stride` samples. Non-finite samples are left out.
#[derive(Debug, Clone)]
pub struct Envelope {
    stride: usize,
    seen: usize,
    lo: Option<(usize, f64, f64)>,
    hi: Option<(usize, f64, f64)>,
    pts: Vec<(f64, f64)>,
}

impl Envelope {
    /// An empty series of buckets of `stride` samples (at least 1).
    pub fn new(stride: usize) -> Self {
        Self {
            stride: stride.max(1),
            seen: 0,
            lo: None,
            hi: None,
            pts: Vec::new(),
        }
    }

    /// Adds the sample `(t, v)`.
    pub fn push(&mut self, t: f64, v: f64) {
        let k = self.seen;
        self.seen += 1;
        if v.is_finite() {
            if self.lo.is_none_or(|(_, _, lo)| v < lo) {
                self.lo = Some((k, t, v));
            }
            if self.hi.is_none_or(|(_, _, hi)| v > hi) {
                self.hi = Some((k, t, v));
            }
        }
        if self.seen % self.stride == 0 {
            let pending = self.pending();
            self.pts.extend(pending);
            self.lo = None;
            self.hi = None;
        }
    }

    /// The open bucket's points, in time order.
    fn pending(&self) -> Vec<(f64, f64)> {
        match (self.lo, self.hi) {
            (Some(a), Some(b)) if a.0 == b.0 => vec![(a.1, a.2)],
            (Some(a), Some(b)) if a.0 < b.0 => vec![(a.1, a.2), (b.1, b.2)],
            (Some(a), Some(b)) => vec![(b.1, b.2), (a.1, a.2)],
            _ => Vec::new(),
        }
    }

    /// The decimated series: every bucket's extremes, in time order.
    pub fn points(&self) -> Vec<(f64, f64)> {
        let mut p = self.pts.clone();
        p.extend(self.pending());
        p
    }
}

/// A plan-view path decimated to the points of smallest and largest x and
/// y of each bucket of `stride` samples, in order.
#[derive(Debug, Clone)]
pub struct PathEnvelope {
    stride: usize,
    bucket: Vec<(usize, [f64; 2])>,
    seen: usize,
    pts: Vec<[f64; 2]>,
    ends: Option<([f64; 2], [f64; 2])>,
}

impl PathEnvelope {
    /// An empty path of buckets of `stride` samples (at least 1).
    pub fn new(stride: usize) -> Self {
        Self {
            stride: stride.max(1),
            bucket: Vec::with_capacity(4),
            seen: 0,
            pts: Vec::new(),
            ends: None,
        }
    }

    /// Adds the point `p`.
    pub fn push(&mut self, p: [f64; 2]) {
        let k = self.seen;
        self.seen += 1;
        if p.iter().all(|v| v.is_finite()) {
            self.ends = Some(self.ends.map_or((p, p), |(a, _)| (a, p)));
            if self.bucket.is_empty() {
                self.bucket.extend([(k, p); 4]);
            } else {
                let b = &mut self.bucket;
                let better = [
                    p[0] < b[0].1[0],
                    p[0] > b[1].1[0],
                    p[1] < b[2].1[1],
                    p[1] > b[3].1[1],
                ];
                for (slot, yes) in b.iter_mut().zip(better) {
                    if yes {
                        *slot = (k, p);
                    }
                }
            }
        }
        if self.seen % self.stride == 0 {
            let pending = self.pending();
            self.pts.extend(pending);
            self.bucket.clear();
        }
    }

    fn pending(&self) -> Vec<[f64; 2]> {
        let mut b = self.bucket.clone();
        b.sort_by_key(|(k, _)| *k);
        b.dedup_by_key(|(k, _)| *k);
        b.into_iter().map(|(_, p)| p).collect()
    }

    /// The decimated path.
    pub fn points(&self) -> Vec<[f64; 2]> {
        let mut p = self.pts.clone();
        p.extend(self.pending());
        p
    }

    /// The first and the last (finite) point pushed, exactly: the start
    /// and end markers.
    pub fn ends(&self) -> Option<([f64; 2], [f64; 2])> {
        self.ends
    }
}

/// The fleet at one recorded instant.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Time (s).
    pub t: f64,
    /// Leader position (m).
    pub leader: [f64; 2],
    /// Followers' positions (m), the plotted ones.
    pub pos: Vec<[f64; 2]>,
}

/// Everything the plots draw, decimated as the module says.
#[derive(Debug, Clone)]
pub struct PlotData {
    /// Followers plotted (the first ones).
    pub n: usize,
    /// Followers in the run.
    pub n_total: usize,
    /// Coordinates per vehicle (2 point masses, 3 vessels).
    pub p: usize,
    /// First and last recorded time (s).
    pub t_range: Option<(f64, f64)>,
    /// Leader's path.
    pub leader: PathEnvelope,
    /// Followers' paths.
    pub pos: Vec<PathEnvelope>,
    /// Position errors `[x, y]` per follower.
    pub err: Vec<[Envelope; 2]>,
    /// Velocity errors `[x, y]` per follower.
    pub verr: Vec<[Envelope; 2]>,
    /// Body forces `[τ_u, τ_v, τ_r]` per follower (vessels).
    pub force: Vec<[Envelope; 3]>,
    /// The true current `[c_x, c_y]` where each follower is.
    pub current: Vec<[Envelope; 2]>,
    /// Each follower's on-board estimate `[ĉ_x, ĉ_y]` (empty without one).
    pub estimate: Vec<[Envelope; 2]>,
    /// Whether any frame had a current other than still water.
    pub moving_water: bool,
    /// 3-D runs (`x, y, z`): the leader's depth.
    pub leader_depth: Envelope,
    /// 3-D runs: each follower's depth and its vertical error `e_z`.
    pub depth: Vec<[Envelope; 2]>,
    /// 3-D runs: the leader's path in the x–z and y–z planes.
    pub leader_sections: [PathEnvelope; 2],
    /// 3-D runs: each follower's path in the x–z and y–z planes.
    pub sections: Vec<[PathEnvelope; 2]>,
    /// Whether the third coordinate is a depth (set by the runner).
    pub spatial: bool,
    /// Torpedoes: each follower's `[φ, θ, ψ]` and actual `[δ_r, δ_s]` in
    /// degrees and `n` in rpm (empty envelopes for other vehicles).
    pub body: Vec<[Envelope; 6]>,
    /// The actuators' limits `[δ_r, δ_s, n]` (rad, rad, rpm; set by the
    /// runner for vehicles that have them).
    pub actuator_limits: Option<[f64; 3]>,
    /// `‖x(t)‖`.
    pub norm_x: Envelope,
    /// Law S: `λ_min(M̂)` at the evaluated records.
    pub lambda: Envelope,
    /// Law C: least slack `R − d`.
    pub slack: Envelope,
    /// The least separation of two followers at the samples since each
    /// frame's previous one (separation watched: docs/theory.md §14).
    pub separation: Envelope,
    /// The closest approach of the run (drawn as a marker).
    pub closest: Option<shoal_sim::Closest>,
    /// The safety distance (m; set by the runner when watched).
    pub safety_distance: Option<f64>,
    /// The fleet every `snap_every` frames.
    snapshots: Vec<Snapshot>,
    /// The fleet at the latest frame.
    latest: Option<Snapshot>,
    /// When the plan view draws the formation (s), and the frames caught.
    formation_at: Vec<f64>,
    formation: Vec<Snapshot>,
    snap_every: usize,
    frames: usize,
}

impl PlotData {
    /// Keeps the first `n` of `n_total` followers, for a run of about
    /// `frames` recorded frames over `duration` seconds.
    pub fn new(n: usize, n_total: usize, frames: usize, duration: f64) -> Self {
        let stride = frames.div_ceil(BUCKETS).max(1);
        let e = || Envelope::new(stride);
        Self {
            n,
            n_total,
            p: 2,
            t_range: None,
            leader: PathEnvelope::new(stride),
            pos: vec![PathEnvelope::new(stride); n],
            err: (0..n).map(|_| [e(), e()]).collect(),
            verr: (0..n).map(|_| [e(), e()]).collect(),
            force: (0..n).map(|_| [e(), e(), e()]).collect(),
            current: (0..n).map(|_| [e(), e()]).collect(),
            estimate: (0..n).map(|_| [e(), e()]).collect(),
            moving_water: false,
            leader_depth: e(),
            depth: (0..n).map(|_| [e(), e()]).collect(),
            leader_sections: [PathEnvelope::new(stride), PathEnvelope::new(stride)],
            sections: vec![[PathEnvelope::new(stride), PathEnvelope::new(stride)]; n],
            spatial: false,
            body: (0..n).map(|_| [e(), e(), e(), e(), e(), e()]).collect(),
            actuator_limits: None,
            norm_x: e(),
            lambda: e(),
            slack: e(),
            separation: e(),
            closest: None,
            safety_distance: None,
            snapshots: Vec::new(),
            latest: None,
            formation_at: formation_instants(duration),
            formation: Vec::new(),
            snap_every: frames.div_ceil(SNAPSHOTS).max(1),
            frames: 0,
        }
    }

    /// Adds a frame.
    pub fn push<const P: usize>(&mut self, f: &Frame<'_, P>) {
        self.p = P;
        let t = f.t;
        self.t_range = Some(self.t_range.map_or((t, t), |(a, _)| (a, t)));
        self.leader.push([f.leader_pos[0], f.leader_pos[1]]);
        if self.spatial && P == 3 {
            let l = f.leader_pos;
            self.leader_depth.push(t, l[2]);
            self.leader_sections[0].push([l[0], l[2]]);
            self.leader_sections[1].push([l[1], l[2]]);
        }
        for (i, a) in f.agents.iter().take(self.n).enumerate() {
            self.pos[i].push([a.pos[0], a.pos[1]]);
            if self.spatial && P == 3 {
                self.depth[i][0].push(t, a.pos[2]);
                self.depth[i][1].push(t, a.err[2]);
                self.sections[i][0].push([a.pos[0], a.pos[2]]);
                self.sections[i][1].push([a.pos[1], a.pos[2]]);
            }
            for c in 0..2 {
                self.err[i][c].push(t, a.err[c]);
                self.verr[i][c].push(t, a.verr[c]);
            }
            for c in 0..3 {
                self.force[i][c].push(t, a.force[c]);
            }
            if let Some(b) = a.body {
                let deg = b
                    .attitude
                    .iter()
                    .chain(&b.actuators[..2])
                    .map(|v| v.to_degrees());
                for (e, v) in self.body[i].iter_mut().zip(deg.chain([b.actuators[2]])) {
                    e.push(t, v);
                }
            }
            self.moving_water |= a.current != [0.0, 0.0];
            for c in 0..2 {
                self.current[i][c].push(t, a.current[c]);
                if let Some(e) = a.estimate {
                    self.estimate[i][c].push(t, e[c]);
                }
            }
        }
        self.norm_x.push(t, f.norm_x);
        if let Some(l) = f.lambda_min {
            self.lambda.push(t, l);
        }
        if let Some(s) = f.min_slack {
            self.slack.push(t, s);
        }
        if let Some(c) = f.closest {
            self.separation.push(c.t, c.distance);
            if self.closest.is_none_or(|b| c.distance < b.distance) {
                self.closest = Some(c);
            }
        }
        let mut snap = self.latest.take().unwrap_or(Snapshot {
            t,
            leader: [0.0; 2],
            pos: Vec::with_capacity(self.n),
        });
        snap.t = t;
        snap.leader = [f.leader_pos[0], f.leader_pos[1]];
        snap.pos.clear();
        snap.pos
            .extend(f.agents.iter().take(self.n).map(|a| [a.pos[0], a.pos[1]]));
        if self.frames % self.snap_every == 0 {
            self.snapshots.push(snap.clone());
        }
        let due = self.formation_at.get(self.formation.len());
        if due.is_some_and(|at| t >= at - 1e-9) {
            self.formation.push(snap.clone());
        }
        self.latest = Some(snap);
        self.frames += 1;
    }

    /// The fleet every few frames, up to [`SNAPSHOTS`], and at the last.
    pub fn snapshots(&self) -> Vec<Snapshot> {
        let mut s = self.snapshots.clone();
        if let Some(l) = &self.latest {
            if s.last().is_none_or(|x| x.t < l.t) {
                s.push(l.clone());
            }
        }
        s
    }

    /// The fleet at the instants of [`formation_instants`] (the last one
    /// is the end of the run, however it ended).
    pub fn formation(&self) -> Vec<Snapshot> {
        let mut f = self.formation.clone();
        if let Some(l) = &self.latest {
            if f.last().is_none_or(|x| x.t < l.t) {
                f.push(l.clone());
            }
        }
        f
    }

    /// Whether anything was recorded.
    pub fn is_empty(&self) -> bool {
        self.t_range.is_none()
    }
}

/// Where the plan view draws the formation: the start, a third and two
/// thirds of the run rounded to two significant figures, and the end.
pub fn formation_instants(duration: f64) -> Vec<f64> {
    if !(duration > 0.0) {
        return vec![0.0];
    }
    let round2 = |v: f64| {
        let p = 10f64.powf(v.log10().floor() - 1.0);
        (v / p).round() * p
    };
    vec![
        0.0,
        round2(duration / 3.0),
        round2(2.0 * duration / 3.0),
        duration,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn chattering_is_drawn_as_a_band_not_as_a_smooth_curve() {
        // The case: ±2 m alternating every sample on a slow drift,
        // 3001 samples into 751 buckets of 4. Dropping samples (every 4th) sees
        // only one sign; the envelope keeps both in every bucket.
        let v = |k: usize| 1e-4 * k as f64 + if k % 2 == 0 { 2.0 } else { -2.0 };
        let mut e = Envelope::new(3001usize.div_ceil(BUCKETS));
        for k in 0..3001 {
            e.push(k as f64 * 0.1, v(k));
        }
        let p = e.points();
        assert!(p.len() <= 2 * BUCKETS + 2);
        let dropped: Vec<f64> = (0..3001).step_by(4).map(v).collect();
        assert!(
            dropped.iter().all(|x| *x > 0.0),
            "the old decimation hides it"
        );
        let lows = p.iter().filter(|q| q.1 < -1.5).count();
        let highs = p.iter().filter(|q| q.1 > 1.5).count();
        // Every full bucket shows both signs (the last holds one sample).
        assert!(lows == 750 && highs == 751, "{lows} {highs}");
        // Time order is kept.
        assert!(p.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn the_formation_is_drawn_at_round_instants() {
        assert_eq!(formation_instants(300.0), vec![0.0, 100.0, 200.0, 300.0]);
        assert_eq!(formation_instants(120.0), vec![0.0, 40.0, 80.0, 120.0]);
        assert_eq!(formation_instants(1000.0), vec![0.0, 330.0, 670.0, 1000.0]);
    }

    #[test]
    fn non_finite_samples_are_left_out() {
        let mut e = Envelope::new(2);
        for (k, v) in [1.0, f64::NAN, f64::INFINITY, 3.0, 2.0]
            .into_iter()
            .enumerate()
        {
            e.push(k as f64, v);
        }
        assert_eq!(e.points(), vec![(0.0, 1.0), (3.0, 3.0), (4.0, 2.0)]);
    }

    proptest! {
        #[test]
        fn every_bucket_keeps_its_extremes(
            vals in prop::collection::vec(-1e3f64..1e3, 1..400),
            stride in 1usize..17,
        ) {
            let mut e = Envelope::new(stride);
            for (k, v) in vals.iter().enumerate() {
                e.push(k as f64, *v);
            }
            let p = e.points();
            prop_assert!(p.len() <= 2 * vals.len().div_ceil(stride));
            for (b, chunk) in vals.chunks(stride).enumerate() {
                let (t0, t1) = ((b * stride) as f64, (b * stride + chunk.len() - 1) as f64);
                let inside: Vec<f64> = p.iter().filter(|q| q.0 >= t0 && q.0 <= t1).map(|q| q.1).collect();
                let lo = chunk.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = chunk.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                prop_assert!(inside.contains(&lo) && inside.contains(&hi));
                prop_assert!(inside.len() <= 2);
            }
        }

        #[test]
        fn a_path_keeps_each_buckets_bounding_box(
            pts in prop::collection::vec((-1e3f64..1e3, -1e3f64..1e3), 1..300),
            stride in 1usize..13,
        ) {
            let mut e = PathEnvelope::new(stride);
            for (x, y) in &pts {
                e.push([*x, *y]);
            }
            let kept = e.points();
            prop_assert!(kept.len() <= 4 * pts.len().div_ceil(stride));
            for chunk in pts.chunks(stride) {
                let xs = chunk.iter().map(|p| p.0);
                let x_hi = xs.clone().fold(f64::NEG_INFINITY, f64::max);
                let x_lo = xs.fold(f64::INFINITY, f64::min);
                prop_assert!(kept.iter().any(|k| k[0] == x_hi));
                prop_assert!(kept.iter().any(|k| k[0] == x_lo));
            }
            let (a, b) = (pts[0], pts[pts.len() - 1]);
            prop_assert_eq!(e.ends(), Some(([a.0, a.1], [b.0, b.1])));
        }
    }
}
