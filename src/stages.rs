//! The channel stages `[[channel.stages]]` can list (docs/scenarios.md,
//! "Channel"), each declared once as a [`Kind`]: its `kind`, its keys and
//! its construction; its ranges are the stage's own `Stage::validate`
//! (shoal-sim), located by the scenario reader at `channel.stages.K.key`.
//!
//! Adding a stage is one entry here (with its `Stage` in shoal-sim); a
//! program adds its own stage to its `Registry`'s `stages` instead
//! (`examples/shadowing_stage.rs`).

use crate::table::Kind;
use shoal_sim::channel::stages::{
    GilbertElliott, Latency, Loss, PositionNoise, Propagation, VelocityNoise, SOUND_SPEED,
};
use shoal_sim::Channel;

/// The stages `[[channel.stages]]` can list, each declared once.
pub const BUILTIN: &[Kind<Channel>] = &[
    Kind {
        name: "latency",
        keys: &["latency"],
        read: |r| Ok(one(Latency(r.number("latency")?))),
    },
    Kind {
        name: "propagation",
        keys: &["sound_speed"],
        read: |r| {
            Ok(one(Propagation {
                sound_speed: r.number_or("sound_speed", SOUND_SPEED)?,
            }))
        },
    },
    Kind {
        name: "loss",
        keys: &["loss"],
        read: |r| Ok(one(Loss(r.number("loss")?))),
    },
    Kind {
        name: "gilbert_elliott",
        keys: &["p_gb", "p_bg", "loss_good", "loss_bad"],
        read: |r| {
            Ok(one(GilbertElliott {
                p_gb: r.number("p_gb")?,
                p_bg: r.number("p_bg")?,
                loss_good: r.number_or("loss_good", 0.0)?,
                loss_bad: r.number_or("loss_bad", 1.0)?,
            }))
        },
    },
    Kind {
        name: "noise_pos",
        keys: &["noise_pos"],
        read: |r| Ok(one(PositionNoise(r.number("noise_pos")?))),
    },
    Kind {
        name: "noise_vel",
        keys: &["noise_vel"],
        read: |r| Ok(one(VelocityNoise(r.number("noise_vel")?))),
    },
];

/// A channel of the one stage `stage`.
pub fn one(stage: impl shoal_sim::channel::stages::Stage + 'static) -> Channel {
    Channel::perfect().then(stage)
}
