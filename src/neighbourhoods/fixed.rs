//! A fixed graph with leader links, from the scenario's `[graph]` table.

use super::{Panel, Rule, Start};
use crate::input::InputError;
use shoal_consensus::Neighbourhood;
use shoal_graph::Graph;
use shoal_sim::TopologySpec;

/// The fixed-graph rule (laws F, A, B).
pub(crate) struct Fixed;

impl Rule for Fixed {
    fn rule(&self) -> Neighbourhood {
        Neighbourhood::Fixed
    }

    fn start(&self, s: &Start<'_>) -> Result<(TopologySpec, Graph), InputError> {
        let g = (s.graph)().ok_or_else(|| {
            s.l.err(
                "graph",
                format!("law {} needs a [graph] table", s.law.name()),
            )
        })??;
        Ok((TopologySpec::Fixed(g.clone()), g))
    }

    fn graph_field(&self) -> &'static str {
        "graph"
    }

    fn weights(&self, _: &TopologySpec) -> Option<(f64, f64)> {
        None
    }

    fn panel(&self) -> Option<Panel> {
        None
    }

    fn fixed_graph<'a>(&self, t: &'a TopologySpec) -> Option<&'a Graph> {
        match t {
            TopologySpec::Fixed(g) => Some(g),
            _ => None,
        }
    }
}
