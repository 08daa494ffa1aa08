//! Law C's maintained edge set: edges within the sensing radius
//! `R = law.radius` at the start are kept while shorter than `R`, new ones
//! join inside `R − δ` (`δ = law.hysteresis`), with distance-dependent
//! weights of bases `law.b`, `law.b0`.

use super::{Margin, Panel, Rule, Start};
use crate::input::InputError;
use shoal_consensus::{MaintainedEdges, Neighbourhood};
use shoal_graph::Graph;
use shoal_sim::TopologySpec;

/// The maintained-edges rule.
pub(crate) struct Maintained;

impl Rule for Maintained {
    fn rule(&self) -> Neighbourhood {
        Neighbourhood::Maintained
    }

    fn start(&self, s: &Start<'_>) -> Result<(TopologySpec, Graph), InputError> {
        super::no_graph_table(s)?;
        let radius = s.law.radius;
        let w = s.law.weights;
        let me = MaintainedEdges::initial(s.raw, s.leader, radius, w.hysteresis, w.b, w.b0);
        let g = me
            .graph(s.raw, s.leader)
            .map_err(|e| s.l.err("law.radius", e.to_string()))?;
        let t = TopologySpec::Maintained {
            radius,
            hysteresis: w.hysteresis,
            b0: w.b,
            b0_leader: w.b0,
        };
        Ok((t, g))
    }

    fn graph_field(&self) -> &'static str {
        "law.radius"
    }

    fn weights(&self, t: &TopologySpec) -> Option<(f64, f64)> {
        match *t {
            TopologySpec::Maintained { b0, b0_leader, .. } => Some((b0, b0_leader)),
            _ => None,
        }
    }

    fn panel(&self) -> Option<Panel> {
        Some(Panel {
            margin: Margin::Slack,
            title: "minimum slack R - d over maintained edges (law C)",
            ylabel: "R - d (m)",
        })
    }
}
