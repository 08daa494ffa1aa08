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
    Ok(Read { channel, tables })
}
