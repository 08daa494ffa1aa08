//! The scenario file's schema: what a file may say, table by table
//! (documented field by field in docs/scenarios.md).
//!
//! Plain tables (`[time]`, `[channel]`, …) are structs. Tables whose fields
//! depend on a tag — `[leader]` by `kind`, `[graph]` by `kind`,
//! `[followers]` by `layout` — are enums with one struct per variant, each
//! refusing unknown fields, so a field that a variant does not take is
//! refused by the schema itself (no hand-kept field lists). `[law]` by
//! `kind` and `[vehicle]` by `model` are read the same way, each variant's
//! struct declared beside its law or model (`crate::laws`,
//! `crate::vehicles`) and listed by the registry.
//!
//! The variant is chosen by [`tagged`] rather than by serde's
//! `#[serde(tag = "…")]`: serde buffers internally tagged enums into an
//! untyped `Content` and toml then loses every span inside them
//! (toml-rs/toml#535), while deserializing the chosen variant's struct
//! straight from the table's spanned value keeps `file:line:column` for
//! every error. Nothing here checks ranges or cross-field rules: that is
//! the conversion (`convert.rs`).

use crate::input::{line_col, InputError, Locator};
use serde::de::{IgnoredAny, IntoDeserializer};
use serde::Deserialize;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// The whole file. Tagged tables are taken apart by [`tagged`]; here they
/// only have to be present (or may be absent).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSpec {
    pub name: Option<String>,
    pub description: Option<String>,
    pub seed: Option<u64>,
    pub time: TimeSpec,
    #[serde(rename = "vehicle")]
    pub _vehicle: Option<IgnoredAny>,
    #[serde(rename = "followers")]
    pub _followers: IgnoredAny,
    #[serde(rename = "graph")]
    pub _graph: Option<IgnoredAny>,
    #[serde(rename = "law")]
    pub _law: IgnoredAny,
    #[serde(rename = "leader")]
    pub _leader: IgnoredAny,
    pub formation: Option<FormationSpec>,
    #[serde(default)]
    pub channel: ChannelSpec,
    #[serde(default)]
    pub environment: EnvironmentSpec,
    #[serde(default)]
    pub metrics: MetricsSpec,
    #[serde(default)]
    pub safety: SafetySpec,
}

/// `[safety]`: what a run must keep besides tracking.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SafetySpec {
    /// The least distance two followers may come to (m); 0: not watched.
    pub distance: Option<f64>,
    /// The largest fraction of the samples an actuator may reverse across
    /// more than half its range in (vehicles with actuators).
    pub chatter: Option<f64>,
    /// Whether the safety filter keeps `distance` (point masses).
    pub filter: Option<bool>,
    /// The filter's barrier rate κ (1/s).
    pub rate: Option<f64>,
    /// The filter's command limit per coordinate (m/s² for acceleration
    /// commands, m/s for velocity commands).
    pub limit: Option<f64>,
    /// How the filter's vehicles give way in a crowd: `none` or
    /// `right_hand`.
    pub crowd: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TimeSpec {
    pub duration: f64,
    pub dt: f64,
    pub h: f64,
    pub record_interval: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FormationSpec {
    /// `earth` (the default) or `leader`.
    pub frame: Option<String>,
    /// `[x, y]`, or `[x, y, z]` for vehicles in 3-D.
    pub offsets: Option<Vec<Vec<f64>>>,
    pub from_initial: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ChannelSpec {
    pub loss: Option<f64>,
    pub latency: Option<f64>,
    pub propagation: Option<bool>,
    pub sound_speed: Option<f64>,
    pub noise_pos: Option<f64>,
    pub noise_vel: Option<f64>,
    /// The acoustic network (`access = "tdma"`; `channel::network` reads
    /// these and names the field of any mistake).
    pub access: Option<String>,
    pub modem: Option<String>,
    pub prediction: Option<String>,
    pub leader: Option<String>,
    pub bit_rate: Option<f64>,
    pub bandwidth: Option<f64>,
    pub carrier: Option<f64>,
    pub source_level: Option<f64>,
    pub modulation: Option<String>,
    pub frame_bytes: Option<u32>,
    pub preamble: Option<f64>,
    pub margin: Option<f64>,
    pub fading: Option<bool>,
    pub spreading: Option<f64>,
    pub rated_range: Option<f64>,
    pub max_range: Option<f64>,
    pub guard: Option<f64>,
    pub shipping: Option<f64>,
    pub wind: Option<f64>,
    /// `[[channel.stages]]`: stages in order, after the ones the keys
    /// above turn on (read by `channel::channel`, which names the field of
    /// any mistake).
    pub stages: Option<toml::Value>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EnvironmentSpec {
    /// `[x, y]`, one field's table, or an array of field tables (read by
    /// `convert::current`, which names the field of any mistake).
    pub current: Option<toml::Value>,
    pub depth: Option<f64>,
    /// A flat seabed's depth (m, positive down).
    pub seabed: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MetricsSpec {
    pub settle_band: Option<f64>,
    pub settle_after: Option<f64>,
    pub divergence_bound: Option<f64>,
    pub tolerance: Option<f64>,
    pub min_distance: Option<bool>,
    pub connectivity_every: Option<u64>,
}

/// Declares a variant struct: its own fields plus the fields every variant
/// of that table shares (serde cannot flatten under `deny_unknown_fields`).
macro_rules! variant {
    ($name:ident { $($field:ident : $ty:ty),* $(,)? } + $shared:ident) => {
        $shared!($name { $($field: $ty),* });
    };
}

// ---- [followers], tag `layout` ------------------------------------------

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PositionsSpec {
    pub positions: Vec<Vec<f64>>,
    pub n: Option<usize>,
    pub velocities: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GridSpec {
    pub n: usize,
    pub spacing: f64,
    pub origin: Option<[f64; 2]>,
    pub velocities: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RandomSpec {
    pub n: usize,
    pub width: f64,
    pub height: f64,
    pub origin: Option<[f64; 2]>,
    pub seed: Option<u64>,
    pub velocities: Option<Vec<Vec<f64>>>,
}

/// `[followers]` by `layout` (none: explicit `positions`).
#[derive(Debug)]
pub(super) enum FollowersSpec {
    Positions(PositionsSpec),
    Grid(GridSpec),
    Random(RandomSpec),
}

// ---- [graph], tag `kind` ------------------------------------------------

macro_rules! graph_fields {
    ($name:ident { $($field:ident : $ty:ty),* }) => {
        #[derive(Debug, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub(super) struct $name {
            $(pub $field: $ty,)*
            pub weight: Option<f64>,
            pub leader: Option<Vec<f64>>,
            pub leader_all: Option<f64>,
            pub leader_nearest: Option<usize>,
            pub leader_weight: Option<f64>,
        }
    };
}

variant!(PlainGraphSpec {} + graph_fields);
variant!(StarSpec { center: Option<usize> } + graph_fields);
variant!(KnnSpec { k: usize } + graph_fields);
variant!(RadiusGraphSpec { radius: f64 } + graph_fields);
variant!(RandomGraphSpec { extra: Option<usize>, weight_min: Option<f64>, weight_max: Option<f64>, seed: Option<u64> } + graph_fields);
variant!(EdgesSpec { edges: Vec<Vec<f64>> } + graph_fields);

/// `[graph]` by `kind`.
#[derive(Debug)]
pub(super) enum GraphSpec {
    Ring(PlainGraphSpec),
    Path(PlainGraphSpec),
    Complete(PlainGraphSpec),
    Star(StarSpec),
    Knn(KnnSpec),
    Radius(RadiusGraphSpec),
    Random(RandomGraphSpec),
    Edges(EdgesSpec),
}

impl GraphSpec {
    /// The leader-link fields every kind shares.
    pub fn links(&self) -> LeaderLinks<'_> {
        macro_rules! links {
            ($g:expr) => {
                LeaderLinks {
                    weight: $g.weight,
                    leader: $g.leader.as_deref(),
                    leader_all: $g.leader_all,
                    leader_nearest: $g.leader_nearest,
                    leader_weight: $g.leader_weight,
                }
            };
        }
        match self {
            GraphSpec::Ring(g) | GraphSpec::Path(g) | GraphSpec::Complete(g) => links!(g),
            GraphSpec::Star(g) => links!(g),
            GraphSpec::Knn(g) => links!(g),
            GraphSpec::Radius(g) => links!(g),
            GraphSpec::Random(g) => links!(g),
            GraphSpec::Edges(g) => links!(g),
        }
    }
}

/// The weight and leader-link fields of any `[graph]`.
#[derive(Debug, Clone, Copy)]
pub(super) struct LeaderLinks<'a> {
    pub weight: Option<f64>,
    pub leader: Option<&'a [f64]>,
    pub leader_all: Option<f64>,
    pub leader_nearest: Option<usize>,
    pub leader_weight: Option<f64>,
}

// ---- [leader], tag `kind` -----------------------------------------------

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PaperLeaderSpec {
    pub start: Option<[f64; 2]>,
    pub depth: Option<DepthSpec>,
}

/// `[leader.depth]`: the leader's depth profile (3-D missions), by `kind`
/// (`constant`, `ramp`, `change`; `convert::depth` names the fields each
/// takes).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DepthSpec {
    pub kind: String,
    pub z: Option<f64>,
    pub z0: Option<f64>,
    pub z1: Option<f64>,
    pub rate: Option<f64>,
    pub start: Option<f64>,
    pub until: Option<f64>,
    pub duration: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SinusoidSpec {
    pub start: Option<[f64; 2]>,
    pub drift: Option<[f64; 2]>,
    pub amplitude: Option<f64>,
    pub period: Option<f64>,
    pub depth: Option<DepthSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ConstantVelocitySpec {
    pub start: Option<[f64; 2]>,
    pub velocity: [f64; 2],
    pub depth: Option<DepthSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CircleSpec {
    pub center: Option<[f64; 2]>,
    pub radius: f64,
    pub speed: f64,
    pub phase: Option<f64>,
    pub depth: Option<DepthSpec>,
}

macro_rules! path_fields {
    ($name:ident { $($field:ident : $ty:ty),* }) => {
        #[derive(Debug, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub(super) struct $name {
            $(pub $field: $ty,)*
            pub turn_radius: Option<f64>,
            pub speed_min: Option<f64>,
            pub speed_max: Option<f64>,
            pub speed_period: Option<f64>,
            pub depth: Option<DepthSpec>,
        }
    };
}

variant!(WaypointsSpec { points: Vec<[f64; 2]> } + path_fields);
variant!(LawnmowerSpec { origin: Option<[f64; 2]>, length: f64, spacing: f64, legs: usize } + path_fields);

/// `[leader]` by `kind`.
#[derive(Debug)]
pub(super) enum LeaderSpec {
    Paper4344(PaperLeaderSpec),
    Paper4546(PaperLeaderSpec),
    Sinusoid(SinusoidSpec),
    ConstantVelocity(ConstantVelocitySpec),
    Circle(CircleSpec),
    Waypoints(WaypointsSpec),
    Lawnmower(LawnmowerSpec),
}

impl LeaderSpec {
    /// The depth profile, whatever the kind.
    pub fn depth(&self) -> Option<&DepthSpec> {
        match self {
            LeaderSpec::Paper4344(s) | LeaderSpec::Paper4546(s) => s.depth.as_ref(),
            LeaderSpec::Sinusoid(s) => s.depth.as_ref(),
            LeaderSpec::ConstantVelocity(s) => s.depth.as_ref(),
            LeaderSpec::Circle(s) => s.depth.as_ref(),
            LeaderSpec::Waypoints(s) => s.depth.as_ref(),
            LeaderSpec::Lawnmower(s) => s.depth.as_ref(),
        }
    }
}

// ---- choosing a variant -------------------------------------------------

/// One variant of a tagged table: its tag value and how to read it.
pub(super) type Variant<T> = (
    &'static str,
    fn(Spanned<DeValue<'_>>) -> Result<T, toml::de::Error>,
);

/// The variants of a tagged table, each read as its own struct.
macro_rules! variants {
    ($($tag:literal => $variant:expr, $spec:ty);* $(;)?) => {
        &[$(($tag, |v| <$spec>::deserialize(v.into_deserializer()).map($variant))),*]
    };
}

pub(super) const FOLLOWERS: &[Variant<FollowersSpec>] = variants![
    "positions" => FollowersSpec::Positions, PositionsSpec;
    "grid" => FollowersSpec::Grid, GridSpec;
    "random" => FollowersSpec::Random, RandomSpec;
];

pub(super) const GRAPHS: &[Variant<GraphSpec>] = variants![
    "ring" => GraphSpec::Ring, PlainGraphSpec;
    "path" => GraphSpec::Path, PlainGraphSpec;
    "star" => GraphSpec::Star, StarSpec;
    "complete" => GraphSpec::Complete, PlainGraphSpec;
    "knn" => GraphSpec::Knn, KnnSpec;
    "radius" => GraphSpec::Radius, RadiusGraphSpec;
    "random" => GraphSpec::Random, RandomGraphSpec;
    "edges" => GraphSpec::Edges, EdgesSpec;
];

pub(super) const LEADERS: &[Variant<LeaderSpec>] = variants![
    "paper_43_44" => LeaderSpec::Paper4344, PaperLeaderSpec;
    "paper_45_46" => LeaderSpec::Paper4546, PaperLeaderSpec;
    "sinusoid" => LeaderSpec::Sinusoid, SinusoidSpec;
    "constant_velocity" => LeaderSpec::ConstantVelocity, ConstantVelocitySpec;
    "circle" => LeaderSpec::Circle, CircleSpec;
    "waypoints" => LeaderSpec::Waypoints, WaypointsSpec;
    "lawnmower" => LeaderSpec::Lawnmower, LawnmowerSpec;
];

/// How a tagged table names its variant.
pub(super) struct Tag {
    /// The table (`law`).
    pub table: &'static str,
    /// The tag's key (`kind`).
    pub key: &'static str,
    /// The variant when the key is absent (`None`: the key is required).
    pub default: Option<&'static str>,
    /// Whether tag values match in either case (law names).
    pub any_case: bool,
}

/// Reads the tagged table `tag.table` of `doc` (`None` if absent): picks
/// the variant by the tag's value and deserializes the variant's struct
/// from the table without the tag, keeping spans. `spans` is false when
/// `doc` is not the file's own text (after `--set` overrides): errors are
/// then located by field name only.
pub(super) fn tagged<T>(
    l: &Locator<'_>,
    doc: &DeTable<'_>,
    spans: bool,
    tag: &Tag,
    variants: &[Variant<T>],
) -> Result<Option<T>, InputError> {
    let Some((key, value)) = doc.iter().find(|(k, _)| k.get_ref() == tag.table) else {
        return Ok(None);
    };
    let at = |offset: usize| spans.then(|| line_col(l.src, offset));
    let DeValue::Table(table) = value.get_ref() else {
        return Err(InputError {
            file: l.file.to_path_buf(),
            at: at(key.span().start),
            field: Some(tag.table.into()),
            message: "must be a table".into(),
        });
    };
    let names: Vec<&str> = variants.iter().map(|(n, _)| *n).collect();
    let field = format!("{}.{}", tag.table, tag.key);
    let given = table.iter().find(|(k, _)| k.get_ref() == tag.key);
    let name: String = match (given, tag.default) {
        (Some((_, v)), _) => match v.get_ref() {
            DeValue::String(s) => s.to_string(),
            _ => {
                return Err(located(
                    l,
                    spans,
                    &field,
                    v.span().start,
                    "must be a string".into(),
                ))
            }
        },
        (None, Some(d)) => d.to_string(),
        (None, None) => {
            return Err(located(
                l,
                spans,
                &field,
                key.span().start,
                format!("is required (one of: {})", names.join(", ")),
            ))
        }
    };
    let Some((_, read)) = variants.iter().find(|(n, _)| {
        if tag.any_case {
            n.eq_ignore_ascii_case(&name)
        } else {
            *n == name
        }
    }) else {
        let offset = given.map_or(key.span().start, |(_, v)| v.span().start);
        return Err(located(
            l,
            spans,
            &field,
            offset,
            format!("`{name}` is not one of: {}", names.join(", ")),
        ));
    };
    let rest: DeTable<'_> = table
        .iter()
        .filter(|(k, _)| k.get_ref() != tag.key)
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let value = Spanned::new(value.span(), DeValue::Table(rest));
    read(value).map(Some).map_err(|e| {
        let mut err = l.toml_error(&e);
        if !spans {
            err.at = None;
        }
        // Name the field in full (`law.gamma`), and the variant.
        let prefix = format!("{}.", tag.table);
        let field = match err.field.take() {
            Some(f) if f.starts_with(&prefix) => f,
            Some(f) => format!("{prefix}{f}"),
            None => tag.table.to_string(),
        };
        if !spans {
            err.at = crate::input::locate(l.src, &field);
        }
        err.field = Some(field);
        err.message = match given {
            Some(_) => format!("{} (with {} = \"{name}\")", err.message, tag.key),
            None => format!("{} (without `{}`)", err.message, tag.key),
        };
        err
    })
}

fn located(
    l: &Locator<'_>,
    spans: bool,
    field: &str,
    offset: usize,
    message: String,
) -> InputError {
    InputError {
        file: l.file.to_path_buf(),
        at: if spans {
            Some(line_col(l.src, offset))
        } else {
            crate::input::locate(l.src, field)
        },
        field: Some(field.into()),
        message,
    }
}
