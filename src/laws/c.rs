//! Law C (eq. 44, second order, connectivity maintenance): `[law] kind =
//! "C"`, gains α ≥ 0, β > 0, the sensing radius, its hysteresis (default a
//! tenth of the radius, below it) and the weights `b`, `b⁰` (default 1).

use super::{gain, LawDecl, LawSetup, Weights};
use crate::input::{nonneg, InputError, Locator};
use serde::Deserialize;
use shoal_consensus::LawC;

/// Law C's declaration.
#[derive(Debug)]
pub struct C;

/// `[law]` for law C.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    alpha: f64,
    radius: f64,
    hysteresis: Option<f64>,
    b: Option<f64>,
    b0: Option<f64>,
    beta: f64,
    sign: Option<String>,
    epsilon: Option<f64>,
}

impl LawDecl for C {
    const NAME: &'static str = "C";
    type Spec = Spec;
    type Law = LawC;
    fn build(s: Spec, l: &Locator<'_>) -> Result<LawSetup<LawC>, InputError> {
        let (b, b0) = gain::weights(l, s.b, s.b0)?;
        let hysteresis = nonneg(l, "law.hysteresis", s.hysteresis, 0.1 * s.radius)?;
        let beta = gain::beta(l, s.beta)?;
        let alpha = gain::alpha(l, s.alpha)?;
        let radius = gain::radius(l, s.radius)?;
        if hysteresis >= radius {
            return Err(l.err(
                "law.hysteresis",
                format!("{hysteresis} must be below law.radius = {radius}"),
            ));
        }
        let sign = gain::sign(l, s.sign.as_deref(), s.epsilon)?;
        Ok(LawSetup {
            law: LawC {
                alpha,
                beta,
                radius,
                sign,
            },
            gains: vec![("alpha", alpha), ("beta", beta), ("radius", radius)],
            sign,
            radius,
            weights: Weights { b, b0, hysteresis },
            // Law C is invariant under (α, β, ε, b, b⁰) → (α/k, β/k, kε,
            // kb, kb⁰): its command is α M̂ η + β M̂ sat(M̂ η/ε) with M̂
            // linear in the weights. Searching both weights would search
            // that line for nothing; b⁰ stays as the file has it and sets
            // the scale.
            tuned_weights: &["b"],
        })
    }
}
