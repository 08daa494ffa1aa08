//! Acoustic modems: what a frame costs in airtime and how far it carries
//! ([`Modem`]), and named presets from public datasheets and papers
//! ([`PRESETS`]; docs/scenarios.md, "Channel", lists them with sources).
//!
//! A frame of `bytes` takes `T_f = preamble + 8·bytes/R` seconds on the
//! water at bit rate R. Each preset's implementation margin is calibrated
//! ([`Budget::margin_for`]) so that its frame error reaches 10 % at its
//! rated range in the default ambient noise: the bare sonar equation
//! would otherwise decode frames at ranges no such modem reaches.
//!
//! What is cited and what is assumed, per preset: bit rate, band (carrier
//! and bandwidth), frame size and rated range are the sources'; the
//! source level is the sources' where they give one and otherwise a
//! typical value for the class (said so in each preset's `note`); the
//! preamble (acquisition signal before the data) is an assumption of the
//! order the sources describe.

use super::link_budget::{Ambient, Budget, Modulation};

/// One modem's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modem {
    /// The preset it came from (its settings may since have changed).
    pub name: &'static str,
    /// The link budget's settings (its margin calibrated for presets).
    pub budget: Budget,
    /// Frame size (bytes): a packet of sender, send time, state and sign
    /// term fits in 32 (docs/theory.md §5, "Packets").
    pub frame_bytes: u32,
    /// Acquisition preamble before the data (s).
    pub preamble: f64,
    /// The range at which a frame is lost one time in ten (m).
    pub rated_range: f64,
}

impl Modem {
    /// Airtime of one frame, `preamble + 8·bytes/R` (s).
    pub fn airtime(&self) -> f64 {
        self.preamble + 8.0 * self.frame_bytes as f64 / self.budget.bit_rate
    }

    /// Acoustic power radiated while sending (W):
    /// `10^((SL − 170.8)/10)` for an omnidirectional source (Urick).
    pub fn acoustic_power(&self) -> f64 {
        10f64.powf((self.budget.source_level - 170.8) / 10.0)
    }

    /// This modem with its margin set so that a frame is lost with
    /// probability 0.1 at its rated range.
    pub fn calibrated(mut self) -> Self {
        self.budget.margin_db = self
            .budget
            .margin_for(self.rated_range, self.frame_bytes, 0.1);
        self
    }
}

/// A named modem.
#[derive(Debug, Clone, Copy)]
pub struct Preset {
    /// The name a scenario gives (`modem = "…"`).
    pub name: &'static str,
    /// Where its figures come from, and which are assumed.
    pub note: &'static str,
    /// Its settings before calibration (margin 0).
    modem: Modem,
}

impl Preset {
    /// The preset's modem, its margin calibrated to its rated range.
    pub fn modem(&self) -> Modem {
        self.modem.calibrated()
    }
}

const fn budget(sl: f64, fc: f64, b: f64, r: f64, m: Modulation) -> Budget {
    Budget {
        source_level: sl,
        carrier_khz: fc,
        bandwidth_hz: b,
        bit_rate: r,
        modulation: m,
        spreading: 1.5,
        margin_db: 0.0,
        fading: false,
        ambient: Ambient {
            shipping: 0.5,
            wind: 5.0,
        },
    }
}

/// The bundled presets.
pub const PRESETS: [Preset; 4] = [
    Preset {
        name: "whoi-fsk-80",
        note: "WHOI Micro-Modem FH-FSK, 80 bit/s, one 32-byte frame, 25 kHz band of 4 kHz \
               (Freitag et al., OCEANS 2005; acomms.whoi.edu/micro-modem: FSK BW = 4 kHz); \
               rated range 3 km and source level 185 dB re uPa @ 1 m assumed (typical of \
               its 25 kHz transducers)",
        modem: Modem {
            name: "whoi-fsk-80",
            budget: budget(185.0, 25.0, 4000.0, 80.0, Modulation::Fsk),
            frame_bytes: 32,
            preamble: 0.5,
            rated_range: 3000.0,
        },
    },
    Preset {
        name: "whoi-psk-500",
        note: "WHOI Micro-Modem PSK at about 500 bit/s in its 25 kHz band of 5 kHz \
               (acomms.whoi.edu/micro-modem: PSK rates 80-5400 bit/s, PSK BW = 5 kHz); \
               32-byte frames; rated range 2 km and source level 185 dB re uPa @ 1 m \
               assumed",
        modem: Modem {
            name: "whoi-psk-500",
            budget: budget(185.0, 25.0, 5000.0, 500.0, Modulation::Psk),
            frame_bytes: 32,
            preamble: 0.5,
            rated_range: 2000.0,
        },
    },
    Preset {
        name: "whoi-psk-5000",
        note: "WHOI Micro-Modem PSK rate 5, about 5000 bit/s burst rate in 5 kHz at 25 kHz \
               (acomms.whoi.edu/micro-modem); 32-byte frames; rated range 1.5 km and source \
               level 185 dB re uPa @ 1 m assumed",
        modem: Modem {
            name: "whoi-psk-5000",
            budget: budget(185.0, 25.0, 5000.0, 5000.0, Modulation::Psk),
            frame_bytes: 32,
            preamble: 0.5,
            rated_range: 1500.0,
        },
    },
    Preset {
        name: "evologics-s2c-18-34",
        note: "EvoLogics S2C R 18/34: 18-34 kHz band (carrier 26 kHz, 16 kHz wide), up to \
               13.9 kbit/s, range 3.5 km (EvoLogics datasheet); modulated as coherent PSK \
               here (S2C is a spread-spectrum scheme of its own); source level 185 dB re \
               uPa @ 1 m and preamble 0.1 s assumed",
        modem: Modem {
            name: "evologics-s2c-18-34",
            budget: budget(185.0, 26.0, 16000.0, 13900.0, Modulation::Psk),
            frame_bytes: 32,
            preamble: 0.1,
            rated_range: 3500.0,
        },
    },
];

/// The preset named `name`.
pub fn preset(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

/// The presets' names, for messages.
pub fn names() -> String {
    PRESETS
        .iter()
        .map(|p| p.name)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_lose_one_frame_in_ten_at_their_rated_range() {
        for p in &PRESETS {
            let m = p.modem();
            let fer = m.budget.frame_error(m.rated_range, m.frame_bytes);
            assert!((fer - 0.1).abs() < 1e-9, "{}: {fer}", p.name);
            // Well inside, nearly every frame; at twice the range, few.
            assert!(m.budget.frame_error(0.25 * m.rated_range, m.frame_bytes) < 0.01);
            assert!(m.budget.frame_error(2.0 * m.rated_range, m.frame_bytes) > 0.5);
            // The margin is what the bare equation overstates: positive.
            assert!(m.budget.margin_db > 0.0, "{}", p.name);
        }
    }

    #[test]
    fn airtime_is_preamble_plus_bits_over_rate() {
        let m = preset("whoi-fsk-80").unwrap().modem();
        assert!((m.airtime() - (0.5 + 256.0 / 80.0)).abs() < 1e-12);
        let m = preset("whoi-psk-500").unwrap().modem();
        assert!((m.airtime() - (0.5 + 256.0 / 500.0)).abs() < 1e-12);
        // 185 dB re µPa at 1 m is about 26 W acoustic.
        assert!(
            (m.acoustic_power() - 26.3).abs() < 0.1,
            "{}",
            m.acoustic_power()
        );
        assert!(preset("nope").is_none());
        assert!(names().contains("whoi-psk-500"));
    }
}
