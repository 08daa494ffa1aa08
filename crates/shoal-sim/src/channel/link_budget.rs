//! The acoustic link budget (docs/theory.md §5, "Link budget"): how likely
//! a frame sent over a range `d` is to be decoded.
//!
//! With `f` in kHz and `d` in metres (Urick 1983; Stojanovic 2007):
//!
//! * transmission loss `TL = k·10·log10(d) + (d/1000)·a(f)` dB re 1 m,
//!   spreading exponent `k` (1 cylindrical, 2 spherical, 1.5 "practical"),
//!   and Thorp's absorption
//!   `a(f) = 0.11f²/(1+f²) + 44f²/(4100+f²) + 2.75·10⁻⁴f² + 0.003` dB/km;
//! * ambient noise power spectral density (dB re µPa²/Hz): turbulence
//!   `17 − 30·log10 f`, shipping (activity `s ∈ [0, 1]`)
//!   `40 + 20(s − 0.5) + 26·log10 f − 60·log10(f + 0.03)`, wind (`w` m/s)
//!   `50 + 7.5·√w + 20·log10 f − 40·log10(f + 0.4)`, thermal
//!   `−15 + 20·log10 f`, summed in power; the noise level in the band is
//!   `NL = N(f_c) + 10·log10 B` (B in Hz, the density taken flat at the
//!   carrier `f_c`);
//! * `SNR = SL − TL − NL − margin` (source level SL in dB re µPa at 1 m);
//!   the margin stands for what the passive sonar equation leaves out
//!   (multipath, Doppler, processing): the equation alone gives 40–90 dB at
//!   0.1–2 km for a 185 dB source at 25 kHz, where real links lose frames;
//! * bit error at `Eb/N0 = SNR·B/R` (linear, bit rate R): coherent PSK
//!   `½·erfc(√(Eb/N0))`, non-coherent FSK `½·exp(−(Eb/N0)/2)`; with
//!   Rayleigh fading, their means over the fade, `½·(1 − √(γ/(1+γ)))` and
//!   `1/(2 + γ)` (γ the mean `Eb/N0`; Proakis, *Digital Communications*,
//!   §14.3);
//! * frame error `1 − (1 − BER)^(8·bytes)` (independent bit errors, no
//!   coding gain: a modem's FEC is in its margin).
//!
//! Not modelled: the sound-speed profile and its shadow zones, multipath
//! spread, Doppler; a deterministic SNR per range (with fading, a mean one).

/// How the bits are modulated (which bit-error formula applies).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Modulation {
    /// Coherent phase-shift keying: `½·erfc(√(Eb/N0))`.
    Psk,
    /// Non-coherent frequency-shift keying: `½·exp(−(Eb/N0)/2)`.
    Fsk,
}

impl Modulation {
    /// The bit error rate at `ebn0` (linear `Eb/N0`), without fading or,
    /// with `fading`, averaged over Rayleigh fading of mean `ebn0`.
    pub fn ber(self, ebn0: f64, fading: bool) -> f64 {
        let g = ebn0.max(0.0);
        match (self, fading) {
            (Modulation::Psk, false) => 0.5 * libm::erfc(g.sqrt()),
            (Modulation::Fsk, false) => 0.5 * (-g / 2.0).exp(),
            (Modulation::Psk, true) => 0.5 * (1.0 - (g / (1.0 + g)).sqrt()),
            (Modulation::Fsk, true) => 1.0 / (2.0 + g),
        }
    }
}

/// Thorp's absorption at `f_khz` (dB/km).
pub fn thorp(f_khz: f64) -> f64 {
    let f2 = f_khz * f_khz;
    0.11 * f2 / (1.0 + f2) + 44.0 * f2 / (4100.0 + f2) + 2.75e-4 * f2 + 0.003
}

/// Transmission loss over `d` metres at `f_khz` with spreading exponent `k`
/// (dB re 1 m; 0 within the first metre).
pub fn transmission_loss(d: f64, f_khz: f64, k: f64) -> f64 {
    let d = d.max(1.0);
    k * 10.0 * d.log10() + d / 1000.0 * thorp(f_khz)
}

/// The ambient noise's conditions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ambient {
    /// Shipping activity `s` in `[0, 1]`.
    pub shipping: f64,
    /// Wind speed at the surface `w` (m/s).
    pub wind: f64,
}

impl Default for Ambient {
    /// Moderate shipping (0.5) and a 5 m/s wind.
    fn default() -> Self {
        Self {
            shipping: 0.5,
            wind: 5.0,
        }
    }
}

/// The four ambient noise terms at `f_khz` (dB re µPa²/Hz): turbulence,
/// shipping, wind, thermal.
pub fn noise_terms(f_khz: f64, a: Ambient) -> [f64; 4] {
    let lf = f_khz.log10();
    [
        17.0 - 30.0 * lf,
        40.0 + 20.0 * (a.shipping - 0.5) + 26.0 * lf - 60.0 * (f_khz + 0.03).log10(),
        50.0 + 7.5 * a.wind.sqrt() + 20.0 * lf - 40.0 * (f_khz + 0.4).log10(),
        -15.0 + 20.0 * lf,
    ]
}

/// The ambient noise density at `f_khz`: the four terms summed in power
/// (dB re µPa²/Hz).
pub fn noise_psd(f_khz: f64, a: Ambient) -> f64 {
    10.0 * noise_terms(f_khz, a)
        .iter()
        .map(|n| 10f64.powf(n / 10.0))
        .sum::<f64>()
        .log10()
}

/// A modem and the water it works in: everything the budget needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Source level SL (dB re µPa at 1 m).
    pub source_level: f64,
    /// Carrier `f_c` (kHz).
    pub carrier_khz: f64,
    /// Bandwidth B (Hz).
    pub bandwidth_hz: f64,
    /// Bit rate R (bit/s).
    pub bit_rate: f64,
    /// Modulation.
    pub modulation: Modulation,
    /// Spreading exponent `k`.
    pub spreading: f64,
    /// Implementation margin (dB) taken off the SNR.
    pub margin_db: f64,
    /// Whether bit errors are averaged over Rayleigh fading.
    pub fading: bool,
    /// Ambient noise conditions.
    pub ambient: Ambient,
}

impl Budget {
    /// The noise level in the band, `NL = N(f_c) + 10·log10 B` (dB re µPa²).
    pub fn noise_level(&self) -> f64 {
        noise_psd(self.carrier_khz, self.ambient) + 10.0 * self.bandwidth_hz.log10()
    }

    /// The SNR at range `d` (dB), the margin taken off.
    pub fn snr_db(&self, d: f64) -> f64 {
        self.source_level
            - transmission_loss(d, self.carrier_khz, self.spreading)
            - self.noise_level()
            - self.margin_db
    }

    /// The bit error rate at an SNR of `snr_db`.
    pub fn ber_at_snr(&self, snr_db: f64) -> f64 {
        let ebn0 = 10f64.powf(snr_db / 10.0) * self.bandwidth_hz / self.bit_rate;
        self.modulation.ber(ebn0, self.fading)
    }

    /// The probability that a frame of `bytes` is lost at an SNR of
    /// `snr_db`.
    pub fn frame_error_at_snr(&self, snr_db: f64, bytes: u32) -> f64 {
        let ber = self.ber_at_snr(snr_db);
        // 1 − (1 − p)^n without cancellation for small p.
        -f64::exp_m1(8.0 * bytes as f64 * f64::ln_1p(-ber.min(1.0 - 1e-300)))
    }

    /// The probability that a frame of `bytes` sent over range `d` is lost.
    pub fn frame_error(&self, d: f64, bytes: u32) -> f64 {
        self.frame_error_at_snr(self.snr_db(d), bytes)
    }

    /// The margin (dB) at which a frame of `bytes` is lost with probability
    /// `fer` at range `d`: how presets are calibrated to their rated range.
    pub fn margin_for(&self, d: f64, bytes: u32, fer: f64) -> f64 {
        let zero = Budget {
            margin_db: 0.0,
            ..*self
        };
        let snr0 = zero.snr_db(d);
        // The frame error falls with SNR: bisect the SNR at which it is
        // `fer`, then the margin is what separates it from the margin-free
        // SNR.
        let (mut lo, mut hi) = (-60.0, 80.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if zero.frame_error_at_snr(mid, bytes) > fer {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        snr0 - 0.5 * (lo + hi)
    }
}

#[cfg(test)]
mod tests;
