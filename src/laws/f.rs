//! Law F (eq. 8, first order): `[law] kind = "F"`, gains α ≥ 0 and β > 0.

use super::{gain, LawDecl, LawSetup};
use crate::input::{InputError, Locator};
use serde::Deserialize;
use shoal_consensus::LawF;

/// Law F's declaration.
#[derive(Debug)]
pub struct F;

/// `[law]` for law F.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    alpha: f64,
    beta: f64,
    sign: Option<String>,
    epsilon: Option<f64>,
}

impl LawDecl for F {
    const NAME: &'static str = "F";
    type Spec = Spec;
    type Law = LawF;
    fn build(s: Spec, l: &Locator<'_>) -> Result<LawSetup<LawF>, InputError> {
        let beta = gain::beta(l, s.beta)?;
        let alpha = gain::alpha(l, s.alpha)?;
        let sign = gain::sign(l, s.sign.as_deref(), s.epsilon)?;
        Ok(LawSetup::fixed(
            LawF { alpha, beta, sign },
            vec![("alpha", alpha), ("beta", beta)],
            sign,
        ))
    }
}
