//! Law S (eq. 36, second order, swarm): `[law] kind = "S"`, gains α ≥ 0,
//! β > 0, γ > 0, the sensing radius and the weights `b`, `b⁰` (default 1)
//! of the graph it builds from the positions.

use super::{gain, LawDecl, LawSetup, Weights};
use crate::input::{InputError, Locator};
use serde::Deserialize;
use shoal_consensus::LawS;

/// Law S's declaration.
#[derive(Debug)]
pub struct S;

/// `[law]` for law S.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    alpha: f64,
    gamma: f64,
    radius: f64,
    b: Option<f64>,
    b0: Option<f64>,
    beta: f64,
    sign: Option<String>,
    epsilon: Option<f64>,
}

impl LawDecl for S {
    const NAME: &'static str = "S";
    type Spec = Spec;
    type Law = LawS;
    fn build(s: Spec, l: &Locator<'_>) -> Result<LawSetup<LawS>, InputError> {
        let (b, b0) = gain::weights(l, s.b, s.b0)?;
        let beta = gain::beta(l, s.beta)?;
        let alpha = gain::alpha(l, s.alpha)?;
        let gamma = gain::gamma(l, s.gamma)?;
        let radius = gain::radius(l, s.radius)?;
        let sign = gain::sign(l, s.sign.as_deref(), s.epsilon)?;
        Ok(LawSetup {
            law: LawS {
                alpha,
                beta,
                gamma,
                sign,
            },
            gains: vec![
                ("alpha", alpha),
                ("beta", beta),
                ("gamma", gamma),
                ("radius", radius),
            ],
            sign,
            radius,
            weights: Weights {
                b,
                b0,
                hysteresis: 0.0,
            },
            tuned_weights: &["b", "b0"],
        })
    }
}
