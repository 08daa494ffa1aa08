//! Radius neighbourhoods (law S): every vehicle within the sensing radius
//! `R = law.radius` now, with weights `b = law.b`, `b0 = law.b0`.

use super::{Margin, Panel, Rule, Start};
use crate::input::InputError;
use shoal_consensus::{Neighbourhood, RadiusNeighbours};
use shoal_graph::Graph;
use shoal_sim::TopologySpec;

/// The radius rule.
pub(crate) struct Radius;

impl Rule for Radius {
    fn rule(&self) -> Neighbourhood {
        Neighbourhood::Radius
    }

    fn start(&self, s: &Start<'_>) -> Result<(TopologySpec, Graph), InputError> {
        super::no_graph_table(s)?;
        let (radius, b, b0) = (s.law.radius, s.law.weights.b, s.law.weights.b0);
        let mut rn = RadiusNeighbours::new(radius, b, b0);
        rn.update(s.raw, s.leader);
        let g = rn
            .graph()
            .map_err(|e| s.l.err("law.radius", e.to_string()))?;
        Ok((TopologySpec::Radius { radius, b, b0 }, g))
    }

    fn graph_field(&self) -> &'static str {
        "law.radius"
    }

    fn weights(&self, t: &TopologySpec) -> Option<(f64, f64)> {
        match *t {
            TopologySpec::Radius { b, b0, .. } => Some((b, b0)),
            _ => None,
        }
    }

    fn panel(&self) -> Option<Panel> {
        Some(Panel {
            margin: Margin::LambdaMin,
            title: "lambda_min(M^(t)) (law S connectivity)",
            ylabel: "lambda_min",
        })
    }
}
