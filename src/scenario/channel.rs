//! `[channel]`: the acoustic channel a scenario sets (docs/scenarios.md,
//! "Channel"), read into a [`shoal_sim::Channel`].
//!
//! Two ways, which may be combined: the keys `latency`, `propagation`,
//! `sound_speed`, `loss`, `noise_pos`, `noise_vel` turn on the built-in
//! stages in that fixed order (as every scenario before the list did), and
//! `[[channel.stages]]` lists stages by `kind`, in the order they act,
//! after those. Each listed kind is declared once (`crate::stages`): its
//! name, its keys and its construction; its ranges are the stage's own
//! (`Stage::validate` in shoal-sim), located here at
//! `channel.stages.K.key`.

use crate::input::{InputError, Locator};
use crate::table::{self, Kind};
use shoal_sim::channel::link_budget::Modulation;
use shoal_sim::channel::modems;
use shoal_sim::channel::network::{Access, LeaderLink, Network, Prediction};
use shoal_sim::channel::stages::{ChannelError, SOUND_SPEED};
use shoal_sim::{Channel, ChannelConfig};
use toml::Value;

/// The scenario's channel, and for each of its stages the table it came
/// from (`channel` or `channel.stages.K`), to locate its errors.
pub(super) struct Read {
    pub channel: Channel,
    tables: Vec<String>,
}

impl Read {
    /// Where a stage's refusal of its settings is in the file
    /// (`channel.loss`, `channel.stages.1.p_bg`).
    pub fn field(&self, e: &ChannelError) -> String {
        let table = self.tables.get(e.index).map_or("channel", String::as_str);
        format!("{table}.{}", e.error.field)
    }
}

/// Reads `[channel]`, its listed stages of the kinds `stages` declares.
pub(super) fn channel(
    l: &Locator<'_>,
    c: &super::schema::ChannelSpec,
    stages: &[Kind<Channel>],
) -> Result<Read, InputError> {
    let keys: Channel = ChannelConfig {
        loss: c.loss.unwrap_or(0.0),
        latency: c.latency.unwrap_or(0.0),
        propagation: c.propagation.unwrap_or(false),
        sound_speed: c.sound_speed.unwrap_or(SOUND_SPEED),
        noise_pos: c.noise_pos.unwrap_or(0.0),
        noise_vel: c.noise_vel.unwrap_or(0.0),
    }
    .into();
    let mut tables = vec!["channel".to_string(); keys.len()];
    let mut channel = keys;
    let base = "channel.stages";
    match &c.stages {
        None => {}
        Some(Value::Array(items)) => {
            for (k, item) in items.iter().enumerate() {
                let at = format!("{base}.{k}");
                let Some(t) = item.as_table() else {
                    return Err(l.err(&at, "must be a table with `kind`"));
                };
                let stage = table::read(l, &at, t, stages)?;
                tables.extend(std::iter::repeat_n(at, stage.len()));
                channel = channel.and(stage);
            }
        }
        Some(_) => {
            return Err(l.err(
                base,
                format!(
                    "must be an array of tables ([[channel.stages]]) with `kind` (one of: {})",
                    table::names(stages)
                ),
            ))
        }
    }
    if let Some(net) = network(l, c)? {
        channel = channel.with_network(net);
    }
    Ok(Read { channel, tables })
}

/// Reads the network keys of `[channel]`: `None` with `access = "ideal"`
/// (the default), where setting any of them is a mistake.
fn network(l: &Locator<'_>, c: &super::schema::ChannelSpec) -> Result<Option<Network>, InputError> {
    let set = [
        ("modem", c.modem.is_some()),
        ("prediction", c.prediction.is_some()),
        ("leader", c.leader.is_some()),
        ("bit_rate", c.bit_rate.is_some()),
        ("bandwidth", c.bandwidth.is_some()),
        ("carrier", c.carrier.is_some()),
        ("source_level", c.source_level.is_some()),
        ("modulation", c.modulation.is_some()),
        ("frame_bytes", c.frame_bytes.is_some()),
        ("preamble", c.preamble.is_some()),
        ("margin", c.margin.is_some()),
        ("fading", c.fading.is_some()),
        ("spreading", c.spreading.is_some()),
        ("rated_range", c.rated_range.is_some()),
        ("max_range", c.max_range.is_some()),
        ("guard", c.guard.is_some()),
        ("shipping", c.shipping.is_some()),
        ("wind", c.wind.is_some()),
    ];
    match c.access.as_deref() {
        None | Some("ideal") => {
            if let Some((key, _)) = set.iter().find(|(_, on)| *on) {
                return Err(l.err(
                    &format!("channel.{key}"),
                    "is a setting of the acoustic network: set `access = \"tdma\"` (the default, \"ideal\", sends a packet per link per sample)",
                ));
            }
            return Ok(None);
        }
        Some("tdma") => {}
        Some(other) => {
            return Err(l.err(
                "channel.access",
                format!("unknown access `{other}` (one of: ideal, tdma)"),
            ))
        }
    }
    for (key, on) in [
        ("latency", c.latency.is_some_and(|v| v != 0.0)),
        ("propagation", c.propagation == Some(true)),
    ] {
        if on {
            return Err(l.err(
                &format!("channel.{key}"),
                "cannot be combined with `access = \"tdma\"`: the network has its own propagation delay (d/c) and slot waits",
            ));
        }
    }
    let Some(name) = c.modem.as_deref() else {
        return Err(l.err(
            "channel.modem",
            format!(
                "is required with `access = \"tdma\"` (one of: {})",
                modems::names()
            ),
        ));
    };
    let Some(preset) = modems::preset(name) else {
        return Err(l.err(
            "channel.modem",
            format!("unknown modem `{name}` (one of: {})", modems::names()),
        ));
    };
    let mut modem = preset.modem();
    let b = &mut modem.budget;
    let mut recalibrate = false;
    for (v, slot) in [
        (c.bit_rate, &mut b.bit_rate),
        (c.bandwidth, &mut b.bandwidth_hz),
        (c.carrier, &mut b.carrier_khz),
        (c.source_level, &mut b.source_level),
        (c.spreading, &mut b.spreading),
        (c.shipping, &mut b.ambient.shipping),
        (c.wind, &mut b.ambient.wind),
    ] {
        if let Some(v) = v {
            *slot = v;
            recalibrate = true;
        }
    }
    if let Some(m) = c.modulation.as_deref() {
        b.modulation = match m {
            "psk" => Modulation::Psk,
            "fsk" => Modulation::Fsk,
            other => {
                return Err(l.err(
                    "channel.modulation",
                    format!("unknown modulation `{other}` (one of: psk, fsk)"),
                ))
            }
        };
        recalibrate = true;
    }
    if let Some(f) = c.fading {
        b.fading = f;
        recalibrate = true;
    }
    if let Some(v) = c.frame_bytes {
        modem.frame_bytes = v;
        recalibrate = true;
    }
    if let Some(v) = c.rated_range {
        modem.rated_range = v;
        recalibrate = true;
    }
    if let Some(v) = c.preamble {
        modem.preamble = v;
    }
    let mut net = Network::tdma(modem);
    if let Some(v) = c.max_range {
        net.max_range = v;
    }
    if let Some(v) = c.guard {
        net.access = Access::Tdma { guard: v };
    }
    if let Some(v) = c.sound_speed {
        net.sound_speed = v;
    }
    net.prediction = match c.prediction.as_deref() {
        None | Some("none") => Prediction::None,
        Some("constant_velocity") => Prediction::ConstantVelocity,
        Some(other) => {
            return Err(l.err(
                "channel.prediction",
                format!("unknown prediction `{other}` (one of: none, constant_velocity)"),
            ))
        }
    };
    net.leader = match c.leader.as_deref() {
        None | Some("plan") => LeaderLink::Plan,
        Some("broadcast") => LeaderLink::Broadcast,
        Some(other) => {
            return Err(l.err(
                "channel.leader",
                format!("unknown leader link `{other}` (one of: plan, broadcast)"),
            ))
        }
    };
    // Settings first (the margin's calibration needs sane ones), then the
    // margin: the preset's rule (10 % frame error at the rated range)
    // re-applied to changed settings, unless the file sets it.
    net.validate()
        .map_err(|e| l.err(&format!("channel.{}", e.field), e.why))?;
    if recalibrate {
        net.modem = net.modem.calibrated();
    }
    if let Some(v) = c.margin {
        net.modem.budget.margin_db = v;
    }
    Ok(Some(net))
}
