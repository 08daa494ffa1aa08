//! Law A (eq. 15, second order): `[law] kind = "A"`, gain β > 0 (no α).

use super::{gain, LawDecl, LawSetup};
use crate::input::{InputError, Locator};
use serde::Deserialize;
use shoal_consensus::LawA;

/// Law A's declaration.
#[derive(Debug)]
pub struct A;

/// `[law]` for law A.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    beta: f64,
    sign: Option<String>,
    epsilon: Option<f64>,
}

impl LawDecl for A {
    const NAME: &'static str = "A";
    type Spec = Spec;
    type Law = LawA;
    fn build(s: Spec, l: &Locator<'_>) -> Result<LawSetup<LawA>, InputError> {
        let beta = gain::beta(l, s.beta)?;
        let sign = gain::sign(l, s.sign.as_deref(), s.epsilon)?;
        Ok(LawSetup::fixed(
            LawA { beta, sign },
            vec![("beta", beta)],
            sign,
        ))
    }
}
