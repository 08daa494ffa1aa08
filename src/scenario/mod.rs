//! Scenario files: TOML in, validated library objects out.
//!
//! Two phases, each in its own file: `schema` says what a file may
//! contain (one struct per table, one per variant of a tagged table, every
//! one refusing unknown keys), `convert` turns it into the libraries'
//! types and checks the ranges and cross-field rules, each error located
//! to `file:line:column` and its field. Follower indices in files are
//! 1-based (the paper's numbering); the libraries are 0-based. The schema
//! is documented field by field in `docs/scenarios.md`.

mod channel;
mod convert;
mod current;
pub(crate) mod schema;

use crate::input::{InputError, Locator};
use crate::laws::ChosenLaw;
use crate::registry::{Builtin, Readers, Registry};
use crate::vehicles::ChosenVehicle;
use shoal_consensus::trajectory::{Circle, ConstantVelocity, Sinusoid, WaypointPath};
use shoal_consensus::{Formation, Trajectory};
use shoal_graph::Graph;
use shoal_sim::{SimConfig, TopologySpec};
use std::path::{Path, PathBuf};
use toml::de::DeTable;

/// The leader trajectory, rebuildable: a planar path and, for 3-D
/// missions, a depth profile.
#[derive(Debug, Clone)]
pub struct Leader {
    /// The planar path.
    pub path: LeaderPath,
    /// The depth profile (`None`: planar, depth 0).
    pub depth: Option<shoal_consensus::DepthProfile>,
}

impl Leader {
    /// A boxed trajectory for the engine.
    pub fn boxed(&self) -> Box<dyn Trajectory> {
        let plan = self.path.boxed();
        match self.depth {
            None => plan,
            Some(profile) => Box::new(shoal_consensus::AtDepth { plan, profile }),
        }
    }

    /// The kind's name (the planar path's).
    pub fn name(&self) -> &'static str {
        self.path.name()
    }
}

/// The leader's planar path.
#[derive(Debug, Clone)]
pub enum LeaderPath {
    /// Constant velocity.
    Constant(ConstantVelocity),
    /// Sinusoid family.
    Sinusoid(Sinusoid),
    /// Circle.
    Circle(Circle),
    /// Waypoints.
    Waypoints(WaypointPath),
}

impl LeaderPath {
    /// A boxed trajectory for the engine.
    pub fn boxed(&self) -> Box<dyn Trajectory> {
        match self {
            LeaderPath::Constant(t) => Box::new(*t),
            LeaderPath::Sinusoid(t) => Box::new(*t),
            LeaderPath::Circle(t) => Box::new(*t),
            LeaderPath::Waypoints(t) => Box::new(t.clone()),
        }
    }

    /// The kind's name.
    pub fn name(&self) -> &'static str {
        match self {
            LeaderPath::Constant(_) => "constant_velocity",
            LeaderPath::Sinusoid(_) => "sinusoid",
            LeaderPath::Circle(_) => "circle",
            LeaderPath::Waypoints(_) => "waypoints",
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name (file stem unless given).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Source file.
    pub path: PathBuf,
    /// Law and gains.
    pub law: ChosenLaw,
    /// Vehicle model.
    pub vehicle: ChosenVehicle,
    /// Initial poses and velocities, padded to 3 coordinates.
    pub initial: Vec<([f64; 3], [f64; 3])>,
    /// Who hears whom.
    pub topology: TopologySpec,
    /// The graph the theorem checks use (for S and C: at t = 0).
    pub graph: Graph,
    /// Leader trajectory.
    pub leader: Leader,
    /// Formation offsets.
    pub formation: Formation,
    /// Engine configuration.
    pub config: SimConfig,
    /// The safety filter (`[safety] filter`; `None`: off).
    pub filter: Option<shoal_sim::Barrier>,
    /// `check`'s tolerance on ‖x‖ for the predicted convergence time.
    pub tolerance: f64,
}

impl Scenario {
    /// Reads and validates a scenario file, with `overrides` (`key=value`,
    /// dotted keys) applied first.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, InputError> {
        Self::load_in::<Builtin>(path, overrides)
    }

    /// [`Scenario::load`] with the laws and vehicles of registry `R`.
    pub fn load_in<R: Registry>(path: &Path, overrides: &[String]) -> Result<Self, InputError> {
        let src = std::fs::read_to_string(path)
            .map_err(|e| InputError::in_file(path, format!("cannot read: {e}")))?;
        Self::parse_in::<R>(path, &src, overrides)
    }

    /// Validates scenario text (`path` names it in errors).
    pub fn parse(path: &Path, src: &str, overrides: &[String]) -> Result<Self, InputError> {
        Self::parse_in::<Builtin>(path, src, overrides)
    }

    /// [`Scenario::parse`] with the laws and vehicles of registry `R`.
    pub fn parse_in<R: Registry>(
        path: &Path,
        src: &str,
        overrides: &[String],
    ) -> Result<Self, InputError> {
        let readers = Readers::of::<R>();
        let l = Locator { file: path, src };
        if overrides.is_empty() {
            let doc = DeTable::parse(src).map_err(|e| l.toml_error(&e))?;
            return convert::build(&l, doc.get_ref(), true, &readers);
        }
        // With overrides the document is the file's table with the
        // overrides applied, written out again: its spans are not the
        // file's. They name the field in the rewritten text, and the field
        // is then located in the file.
        let mut table: toml::Table = toml::from_str(src).map_err(|e| l.toml_error(&e))?;
        for o in overrides {
            crate::overrides::apply(&mut table, o).map_err(|m| InputError {
                file: path.to_path_buf(),
                at: None,
                field: o.split('=').next().map(|k| k.trim().to_string()),
                message: format!("--set {o}: {m}"),
            })?;
        }
        let text = toml::to_string(&table)
            .map_err(|e| InputError::in_file(path, format!("after --set overrides: {e}")))?;
        let doc = DeTable::parse(&text).map_err(|e| {
            let mut err = l.toml_error(&e);
            err.at = None;
            err
        })?;
        let rewritten = Locator {
            file: path,
            src: &text,
        };
        convert::build(&rewritten, doc.get_ref(), false, &readers).map_err(|mut e| {
            e.at = e
                .field
                .as_deref()
                .and_then(|f| crate::input::locate(src, f));
            e.message = format!("{} (after --set overrides)", e.message);
            e
        })
    }

    /// Initial states in `P` coordinates.
    pub fn initial_p<const P: usize>(&self) -> Vec<([f64; P], [f64; P])> {
        self.initial
            .iter()
            .map(|(p, v)| (std::array::from_fn(|k| p[k]), std::array::from_fn(|k| v[k])))
            .collect()
    }

    /// Number of followers.
    pub fn n(&self) -> usize {
        self.initial.len()
    }

    /// How large `timeseries.csv` will be.
    pub fn output_estimate(&self) -> crate::limits::OutputEstimate {
        crate::limits::timeseries(
            self.n(),
            self.vehicle.p(),
            self.config.duration,
            self.config.record_interval,
        )
    }

    /// Refuses a run whose `timeseries.csv` would exceed `max_bytes`,
    /// naming `time.record_interval` in the file.
    pub fn check_output_size(&self, max_bytes: f64) -> Result<(), InputError> {
        let e = self.output_estimate();
        if e.bytes <= max_bytes {
            return Ok(());
        }
        let src = std::fs::read_to_string(&self.path).unwrap_or_default();
        let l = Locator {
            file: &self.path,
            src: &src,
        };
        Err(l.err(
            "time.record_interval",
            format!(
                "timeseries.csv would hold about {} rows ({}), beyond the output limit of {}: record less often (a larger time.record_interval), shorten time.duration, or raise the limit with --max-output-gb",
                crate::limits::count(e.rows),
                crate::limits::bytes(e.bytes),
                crate::limits::bytes(max_bytes)
            ),
        ))
    }
}
