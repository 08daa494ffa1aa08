//! The time series of a run: [`Recorder`] streams every recorded frame to
//! `timeseries.csv` (one row per agent and instant, leader = agent 0, the
//! columns the vehicle has), or keeps it in memory as contiguous columns
//! ([`Series`]: the same numbers), and keeps the decimated copy the plots
//! draw.

use super::*;

/// Streams frames to `timeseries.csv` and keeps a decimated copy for plots.
pub(super) struct Recorder {
    pub(super) csv: Option<BufWriter<File>>,
    pub(super) series: Option<Series>,
    pub(super) water: Columns,
    pub(super) error: Option<std::io::Error>,
    pub(super) plot: Option<PlotData>,
}

impl Recorder {
    /// A recorder that keeps nothing (the summary is the engine's).
    pub(super) fn none() -> Self {
        Self {
            csv: None,
            series: None,
            water: Columns::default(),
            error: None,
            plot: None,
        }
    }
}

/// A run's time series in memory: `timeseries.csv`'s numbers, bit for bit,
/// as one contiguous row-major block of shape `(frames, agents, columns)`
/// (agent 0 the leader, then the followers in order; the columns those of
/// the CSV after `t` and `agent`).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The columns' names (`x`, `y`, `vx`, …), as the CSV's header has them.
    pub columns: Vec<&'static str>,
    /// The recorded instants (s).
    pub t: Vec<f64>,
    /// Agents per instant: the leader and the followers.
    pub agents: usize,
    /// The values, `values[(frame * agents + agent) * columns.len() + c]`.
    pub values: Vec<f64>,
}

impl Series {
    fn new(columns: Vec<&'static str>, agents: usize, frames: usize) -> Self {
        let width = columns.len();
        Self {
            columns,
            t: Vec::with_capacity(frames),
            agents,
            values: Vec::with_capacity(frames * agents * width),
        }
    }

    /// `(frames, agents, columns)`.
    pub fn shape(&self) -> (usize, usize, usize) {
        (self.t.len(), self.agents, self.columns.len())
    }

    /// The index of the column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| *c == name)
    }

    /// One agent's row at one frame.
    pub fn row(&self, frame: usize, agent: usize) -> &[f64] {
        let w = self.columns.len();
        let start = (frame * self.agents + agent) * w;
        &self.values[start..start + w]
    }
}

/// Keeps the whole time series of a scenario's run in memory.
pub(super) fn series(sc: &Scenario) -> Series {
    let water = Columns::of(sc);
    let columns = header(sc.vehicle.p(), water)[2..].to_vec();
    let frames = (sc.config.duration / sc.config.record_interval).ceil() as usize + 2;
    Series::new(columns, sc.n() + 1, frames)
}

/// Followers formatted per parallel task when a frame is written (big
/// enough to amortise the task, small enough to share 2 cores evenly).
pub(super) const ROWS_PER_TASK: usize = 4096;

/// Appends one CSV row (`t, agent, fields…`) to `out`. Fields are numbers,
/// so no quoting is needed; each is the shortest representation that reads
/// back to the same `f64` (deterministic across platforms), `-0` written
/// as `0`.
pub(super) fn push_row(out: &mut Vec<u8>, t: f64, agent: usize, fields: &[f64]) {
    push_f(out, t);
    let _ = write!(out, ",{agent}");
    for &v in fields {
        out.push(b',');
        push_f(out, v);
    }
    out.push(b'\n');
}

pub(super) fn push_f(out: &mut Vec<u8>, v: f64) {
    if v == 0.0 {
        out.push(b'0');
    } else {
        let _ = write!(out, "{v}");
    }
}

/// Most CSV fields after `t, agent`: 18 for vessels and torpedoes, a
/// torpedo's body state (12), then the current and its estimate.
const FIELDS: usize = 34;

/// A torpedo's body-state columns: attitude, body velocities, actual
/// actuators ([`shoal_sim::Body`]).
const BODY: usize = 12;

/// Which columns the time series has: the third coordinate's (`psi` for
/// vessels, `z` in 3-D), the actuators' (vessels' forces, REMUS's fins and
/// rpm; none for point masses), REMUS's body state (attitude `phi, theta,
/// psi`, body velocities `u, v, w, p, q, r`, actual fins and rpm; the
/// virtual leader's: its path's course, roll 0, its speed as `u`, zeros
/// elsewhere), the true current where each vehicle is
/// (when the scenario sets one, or a vehicle estimates it) and the on-board
/// estimate (when the vehicles run an estimator).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Columns {
    spatial: bool,
    actuators: bool,
    current: bool,
    estimate: bool,
}

impl Columns {
    pub(super) fn of(sc: &Scenario) -> Self {
        let estimate = sc.vehicle.estimator().is_some();
        Self {
            spatial: sc.vehicle.spatial(),
            actuators: sc.vehicle.p() == 3 && !sc.vehicle.point_mass(),
            current: estimate || !sc.config.current.is_still(),
            estimate,
        }
    }

    /// Position, velocity, error, velocity error, command (and actuator)
    /// fields per agent.
    fn motion(&self, p: usize) -> usize {
        5 * p + if self.actuators { 3 } else { 0 } + if self.body() { BODY } else { 0 }
    }

    /// Whether the rows carry the body state (the torpedo: 3-D with
    /// actuators).
    fn body(&self) -> bool {
        self.spatial && self.actuators
    }
}

/// The CSV fields of one follower, in [`header`]'s order after `t, agent`.
pub(super) fn agent_fields<const P: usize>(
    a: &shoal_sim::AgentRecord<P>,
    water: Columns,
) -> ([f64; FIELDS], usize) {
    let mut v = [0.0; FIELDS];
    let mut m = if P == 2 {
        v[..10].copy_from_slice(&[
            a.pos[0], a.pos[1], a.vel[0], a.vel[1], a.err[0], a.err[1], a.verr[0], a.verr[1],
            a.cmd[0], a.cmd[1],
        ]);
        10
    } else {
        let blocks: [&[f64]; 6] = [&a.pos, &a.vel, &a.err, &a.verr, &a.cmd, &a.force];
        for (block, src) in blocks.into_iter().enumerate() {
            v[3 * block..3 * block + 3].copy_from_slice(&src[..3]);
        }
        if water.body() {
            let b = a.body.map_or([f64::NAN; BODY], |b| {
                let mut v = [0.0; BODY];
                v[..3].copy_from_slice(&b.attitude);
                v[3..9].copy_from_slice(&b.nu);
                v[9..].copy_from_slice(&b.actuators);
                v
            });
            v[18..18 + BODY].copy_from_slice(&b);
        }
        water.motion(3)
    };
    if water.current {
        v[m..m + 2].copy_from_slice(&a.current);
        m += 2;
    }
    if water.estimate {
        v[m..m + 2].copy_from_slice(&a.estimate.unwrap_or([f64::NAN; 2]));
        m += 2;
    }
    (v, m)
}

/// The leader's fields (agent 0): its state, zero errors and commands, the
/// current where it is and (it estimates nothing) the current again in the
/// estimate's columns; and how many there are.
fn leader_fields<const P: usize>(f: &Frame<'_, P>, water: Columns) -> ([f64; FIELDS], usize) {
    let mut lead = [0.0; FIELDS];
    lead[..P].copy_from_slice(&f.leader_pos);
    lead[P..2 * P].copy_from_slice(&f.leader_vel);
    if P == 3 && water.body() {
        // The virtual leader's course: yaw and pitch of its velocity, and
        // its speed along it.
        let v = &f.leader_vel;
        let course = [0.0, (-v[2]).atan2(v[0].hypot(v[1])), v[1].atan2(v[0])];
        lead[18..21].copy_from_slice(&course);
        lead[21] = v[0].hypot(v[1]).hypot(v[2]);
    }
    let mut width = water.motion(P);
    for on in [water.current, water.estimate] {
        if on {
            lead[width..width + 2].copy_from_slice(&f.leader_current);
            width += 2;
        }
    }
    (lead, width)
}

impl<const P: usize> Observer<P> for Recorder {
    fn record(&mut self, f: &Frame<'_, P>) {
        use rayon::prelude::*;
        if let Some(s) = self.series.as_mut() {
            let water = self.water;
            let (lead, width) = leader_fields(f, water);
            s.t.push(f.t);
            s.values.extend_from_slice(&lead[..width]);
            for a in f.agents {
                let (v, m) = agent_fields(a, water);
                s.values.extend_from_slice(&v[..m]);
            }
        }
        if let Some(w) = self.csv.as_mut() {
            let water = self.water;
            let (lead, width) = leader_fields(f, water);
            let mut head = Vec::with_capacity(256);
            push_row(&mut head, f.t, 0, &lead[..width]);
            // Rows are formatted in parallel, chunk by chunk, and written
            // in order: the file does not depend on the thread count.
            let chunks: Vec<Vec<u8>> = f
                .agents
                .par_chunks(ROWS_PER_TASK)
                .enumerate()
                .map(|(c, agents)| {
                    let mut out = Vec::with_capacity(agents.len() * 24 * (width + 2));
                    for (k, a) in agents.iter().enumerate() {
                        let (v, m) = agent_fields(a, water);
                        push_row(&mut out, f.t, c * ROWS_PER_TASK + k + 1, &v[..m]);
                    }
                    out
                })
                .collect();
            let written = std::iter::once(&head)
                .chain(&chunks)
                .try_for_each(|b| w.write_all(b));
            if let Err(e) = written {
                self.error.get_or_insert(e);
            }
        }
        if let Some(p) = self.plot.as_mut() {
            p.push(f);
        }
    }
}

pub(super) fn header(p: usize, water: Columns) -> Vec<&'static str> {
    let mut h = if p == 2 {
        vec![
            "t", "agent", "x", "y", "vx", "vy", "ex", "ey", "evx", "evy", "ux", "uy",
        ]
    } else if water.spatial {
        vec![
            "t", "agent", "x", "y", "z", "vx", "vy", "vz", "ex", "ey", "ez", "evx", "evy", "evz",
            "ux", "uy", "uz",
        ]
    } else {
        vec![
            "t", "agent", "x", "y", "psi", "vx", "vy", "r", "ex", "ey", "epsi", "evx", "evy", "er",
            "ux", "uy", "upsi", "fu", "fv", "fr",
        ]
    };
    if water.spatial && water.actuators {
        // REMUS: rudder and stern-plane commands (rad), propeller (rpm);
        // attitude (rad), body velocities (m/s, rad/s), actual actuators.
        h.extend([
            "delta_r",
            "delta_s",
            "rpm",
            "phi",
            "theta",
            "psi",
            "u",
            "v",
            "w",
            "p",
            "q",
            "r",
            "delta_r_actual",
            "delta_s_actual",
            "rpm_actual",
        ]);
    }
    if water.current {
        h.extend(["cx", "cy"]);
    }
    if water.estimate {
        h.extend(["cx_est", "cy_est"]);
    }
    h
}
