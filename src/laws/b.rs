//! Law B (eq. 22, second order): `[law] kind = "B"`, gains α ≥ 0, β > 0,
//! γ > 0.

use super::{gain, LawDecl, LawSetup};
use crate::input::{InputError, Locator};
use serde::Deserialize;
use shoal_consensus::LawB;

/// Law B's declaration.
#[derive(Debug)]
pub struct B;

/// `[law]` for law B.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    alpha: f64,
    gamma: f64,
    beta: f64,
    sign: Option<String>,
    epsilon: Option<f64>,
}

impl LawDecl for B {
    const NAME: &'static str = "B";
    type Spec = Spec;
    type Law = LawB;
    fn build(s: Spec, l: &Locator<'_>) -> Result<LawSetup<LawB>, InputError> {
        let beta = gain::beta(l, s.beta)?;
        let alpha = gain::alpha(l, s.alpha)?;
        let gamma = gain::gamma(l, s.gamma)?;
        let sign = gain::sign(l, s.sign.as_deref(), s.epsilon)?;
        Ok(LawSetup::fixed(
            LawB {
                alpha,
                beta,
                gamma,
                sign,
            },
            vec![("alpha", alpha), ("beta", beta), ("gamma", gamma)],
            sign,
        ))
    }
}
