//! `[law]`: the law and its gains, the sign function, and the topology
//! parameters the law's neighbourhood rule takes.

use super::*;

pub(super) fn sign(
    l: &Locator<'_>,
    sign: Option<&str>,
    epsilon: Option<f64>,
) -> Result<SignFn, InputError> {
    match sign.unwrap_or("exact") {
        "exact" => {
            refuse(l, "law.epsilon", &epsilon, "with sign = \"exact\"")?;
            Ok(SignFn::Exact)
        }
        "boundary_layer" => {
            let eps = epsilon.ok_or_else(|| {
                l.err("law.epsilon", "is required with sign = \"boundary_layer\"")
            })?;
            Ok(SignFn::BoundaryLayer {
                eps: pos(l, "law.epsilon", Some(eps), 0.0)?,
            })
        }
        other => Err(l.err(
            "law.sign",
            format!("`{other}` is not one of: exact, boundary_layer"),
        )),
    }
}

pub(super) fn law_choice(
    l: &Locator<'_>,
    s: &LawSpec,
) -> Result<(LawChoice, TopologyParams), InputError> {
    let none = TopologyParams {
        b: 0.0,
        b0: 0.0,
        hysteresis: 0.0,
    };
    // (kind, alpha, beta, gamma, radius, sign, epsilon, topology)
    let (kind, alpha, beta, gamma, radius, sg, eps, topo) = match s {
        LawSpec::F(x) => (
            LawKind::F,
            x.alpha,
            x.beta,
            0.0,
            0.0,
            &x.sign,
            x.epsilon,
            none,
        ),
        LawSpec::A(x) => (LawKind::A, 0.0, x.beta, 0.0, 0.0, &x.sign, x.epsilon, none),
        LawSpec::B(x) => (
            LawKind::B,
            x.alpha,
            x.beta,
            x.gamma,
            0.0,
            &x.sign,
            x.epsilon,
            none,
        ),
        LawSpec::S(x) => (
            LawKind::S,
            x.alpha,
            x.beta,
            x.gamma,
            x.radius,
            &x.sign,
            x.epsilon,
            TopologyParams {
                b: pos(l, "law.b", x.b, 1.0)?,
                b0: pos(l, "law.b0", x.b0, 1.0)?,
                hysteresis: 0.0,
            },
        ),
        LawSpec::C(x) => (
            LawKind::C,
            x.alpha,
            x.beta,
            0.0,
            x.radius,
            &x.sign,
            x.epsilon,
            TopologyParams {
                b: pos(l, "law.b", x.b, 1.0)?,
                b0: pos(l, "law.b0", x.b0, 1.0)?,
                hysteresis: nonneg(l, "law.hysteresis", x.hysteresis, 0.1 * x.radius)?,
            },
        ),
    };
    if !(beta.is_finite() && beta > 0.0) {
        return Err(l.err("law.beta", format!("must be finite and > 0, got {beta}")));
    }
    if !(alpha.is_finite() && alpha >= 0.0) {
        return Err(l.err("law.alpha", format!("must be finite and >= 0, got {alpha}")));
    }
    if matches!(kind, LawKind::B | LawKind::S) && !(gamma.is_finite() && gamma > 0.0) {
        return Err(l.err("law.gamma", format!("must be finite and > 0, got {gamma}")));
    }
    if matches!(kind, LawKind::S | LawKind::C) && !(radius.is_finite() && radius > 0.0) {
        return Err(l.err(
            "law.radius",
            format!("must be finite and > 0, got {radius}"),
        ));
    }
    if kind == LawKind::C && topo.hysteresis >= radius {
        return Err(l.err(
            "law.hysteresis",
            format!("{} must be below law.radius = {radius}", topo.hysteresis),
        ));
    }
    let choice = LawChoice {
        kind,
        alpha,
        beta,
        gamma,
        sign: sign(l, sg.as_deref(), eps)?,
        radius,
    };
    Ok((choice, topo))
}
