//! The neighbourhood rules a law may follow ([`Law::neighbourhood`]), one
//! declaration each: how a scenario builds the rule's topology and initial
//! graph, which field a graph mistake is reported at, the weights `tune`
//! may search and the connectivity figure the plots show. Nothing else in
//! the runner names a rule.
//!
//! | rule | file | graph from | tunable weights | plotted margin |
//! |---|---|---|---|---|
//! | fixed graph | `fixed.rs` | the `[graph]` table | none | none |
//! | radius (law S) | `radius.rs` | `law.radius`, `law.b`, `law.b0` | `b`, `b0` | `λ_min(M^(t))` |
//! | maintained (law C) | `maintained.rs` | `law.radius`, `law.hysteresis`, weights | `b`, `b0` | least slack `R − d` |
//!
//! [`Law::neighbourhood`]: shoal_consensus::Law::neighbourhood

use crate::input::{InputError, Locator};
use crate::laws::ChosenLaw;
use shoal_consensus::Neighbourhood;
use shoal_graph::Graph;
use shoal_sim::TopologySpec;

mod fixed;
mod maintained;
mod radius;

/// What a rule's construction may read.
pub(crate) struct Start<'a> {
    /// Locates errors in the scenario file.
    pub l: &'a Locator<'a>,
    /// The scenario's law (radius and weights).
    pub law: &'a ChosenLaw,
    /// The followers' initial plan positions (m).
    pub raw: &'a [[f64; 2]],
    /// The leader's initial plan position (m).
    pub leader: [f64; 2],
    /// Whether the file has a `[graph]` table.
    pub has_graph: bool,
    /// Builds the `[graph]` table's graph (`None`: the file has none).
    pub graph: &'a dyn Fn() -> Option<Result<Graph, InputError>>,
}

/// The margin a switching rule keeps, as the engine's connectivity
/// observations report it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Margin {
    /// `λ_min(M^(t))` of the current graph.
    LambdaMin,
    /// The least slack `R − d` over the maintained edges (m).
    Slack,
}

/// The connectivity panel of a rule.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Panel {
    /// Which margin is plotted.
    pub margin: Margin,
    /// The panel's title.
    pub title: &'static str,
    /// Its y-axis label (with units).
    pub ylabel: &'static str,
}

/// One neighbourhood rule, as the runner knows it.
pub(crate) trait Rule: Sync {
    /// The rule a law names.
    fn rule(&self) -> Neighbourhood;
    /// The topology the engine runs and the initial graph the theorems
    /// are checked on.
    fn start(&self, s: &Start<'_>) -> Result<(TopologySpec, Graph), InputError>;
    /// The field a graph that cannot reach the leader is reported at.
    fn graph_field(&self) -> &'static str;
    /// The follower and leader weights `(b, b0)` `tune` may search.
    fn weights(&self, t: &TopologySpec) -> Option<(f64, f64)>;
    /// The connectivity panel, if the rule has a margin to show.
    fn panel(&self) -> Option<Panel>;
    /// The graph, when the rule keeps one fixed for the whole run.
    fn fixed_graph<'a>(&self, _t: &'a TopologySpec) -> Option<&'a Graph> {
        None
    }
}

/// Refuses a `[graph]` table for a rule that builds its own graph.
fn no_graph_table(s: &Start<'_>) -> Result<(), InputError> {
    if s.has_graph {
        return Err(s.l.err(
            "graph",
            format!(
                "law {} builds its graph from law.radius (sensing radius); remove the [graph] table",
                s.law.name()
            ),
        ));
    }
    Ok(())
}

/// The rules, once each.
const RULES: &[&dyn Rule] = &[&fixed::Fixed, &radius::Radius, &maintained::Maintained];

/// The declaration of rule `n`.
pub(crate) fn of(n: Neighbourhood) -> &'static dyn Rule {
    RULES
        .iter()
        .copied()
        .find(|r| r.rule() == n)
        .expect("every neighbourhood rule is declared in RULES")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rule_is_declared_once() {
        for r in RULES {
            assert_eq!(RULES.iter().filter(|o| o.rule() == r.rule()).count(), 1);
            assert_eq!(of(r.rule()).rule(), r.rule());
        }
        // Exactly the switching rules show a margin.
        for r in RULES {
            assert_eq!(r.panel().is_some(), r.rule().is_switching());
        }
    }
}
