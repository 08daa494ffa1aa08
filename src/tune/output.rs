//! What `shoal tune` writes: `tuned.toml` (the original file, its comments
//! and layout kept by `toml_edit`, with the gains replaced and a comment
//! saying where they came from), `history.csv` (every candidate),
//! `tune.json` (the search and the before/after metrics), the convergence
//! plot, and the before/after table for the terminal. Nothing here holds
//! wall times: the same command writes the same bytes.

use super::evaluate::{Evaluation, Metrics, Status};
use super::{Record, TuneOptions, Tuned, SIGMA0};
use crate::sweep::{csv_field, write_atomic};
use serde_json::{json, Value};
use toml_edit::{DocumentMut, Item};

/// A gain's value as files and tables print it.
fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// The original file `src` with the best candidate's gains (and, when ε
/// was added, `sign = "boundary_layer"`), a new header saying where they
/// came from (the old header kept below it, marked as the original's), and
/// a `description` naming the tuning (the old one kept in the header).
pub fn tuned_toml(
    src: &str,
    t: &Tuned,
    best: &Record,
    opts: &TuneOptions,
) -> anyhow::Result<String> {
    let mut doc: DocumentMut = src.parse()?;
    let from_file = best.evaluation == 0;
    if !from_file {
        for (g, &v) in t.space.gains.iter().zip(&best.eval.gains) {
            let (table, key) = g.key.split_once('.').expect("dotted gain keys");
            set(&mut doc, table, key, toml_edit::Value::from(v));
        }
        if t.space.adds_layer {
            set(
                &mut doc,
                "law",
                "sign",
                toml_edit::Value::from("boundary_layer"),
            );
        }
    }
    let changes: Vec<String> = t
        .space
        .gains
        .iter()
        .zip(&best.eval.gains)
        .map(|(g, &v)| match g.file {
            Some(f) => format!("{} {} -> {}", g.name, num(f), num(v)),
            None => format!("{} (sign exact) -> {}", g.name, num(v)),
        })
        .collect();
    let before = t.before.objective.map_or("-".into(), |v| format!("{v:.4}"));
    let after = best
        .eval
        .objective
        .map_or("-".into(), |v| format!("{v:.4}"));
    let mut note = format!(
        "# Gains from `shoal tune` (CMA-ES, --seed {}, objective {} over {} seed(s), {} candidates):\n",
        opts.seed,
        opts.objective.text(),
        t.seeds.len(),
        t.history.len() - 1
    );
    if from_file {
        note.push_str("#   no candidate beat the file's own gains; they are kept.\n");
    } else {
        note.push_str(&format!("#   {}\n", changes.join(", ")));
        note.push_str(&format!("#   objective {before} -> {after}\n"));
    }
    for w in t.warnings() {
        note.push_str(&format!("# warning: {w}\n"));
    }
    let old_description = doc
        .get("description")
        .and_then(Item::as_str)
        .map(str::to_string);
    if !from_file {
        let what = if changes.is_empty() {
            String::new()
        } else {
            format!(": {}", changes.join(", "))
        };
        let text = format!(
            "Tuned by shoal tune ({} {before} -> {after}){what}",
            opts.objective.text()
        );
        if doc.get("description").is_some() {
            set(&mut doc, "", "description", toml_edit::Value::from(text));
        }
    }
    let mut header = note;
    header
        .push_str("#\n# The original file's header follows; its figures are for its own gains.\n");
    if let Some(d) = old_description.filter(|_| !from_file) {
        header.push_str(&format!("# Its description: {d:?}\n"));
    }
    header.push_str("#\n");
    edit_header(&mut doc, |old| format!("{header}{old}"));
    Ok(doc.to_string())
}

/// Rewrites the comment block at the top of the file (the prefix of its
/// first key, or of its first table when the root has no keys).
fn edit_header(doc: &mut DocumentMut, f: impl FnOnce(&str) -> String) {
    fn rewrite(d: &mut toml_edit::Decor, f: impl FnOnce(&str) -> String) {
        let old = d.prefix().and_then(|p| p.as_str()).unwrap_or("");
        let new = f(old);
        d.set_prefix(new);
    }
    let root = doc.as_table_mut();
    let first_value = root
        .iter()
        .find(|(_, item)| item.is_value())
        .map(|(k, _)| k.to_string());
    if let Some(k) = first_value {
        if let Some(mut km) = root.key_mut(&k) {
            rewrite(km.leaf_decor_mut(), f);
        }
        return;
    }
    let first_table = root
        .iter()
        .filter_map(|(k, item)| Some((k.to_string(), item.as_table()?.position()?)))
        .min_by_key(|(_, p)| *p)
        .map(|(k, _)| k);
    if let Some(t) = first_table.and_then(|k| root.get_mut(&k)?.as_table_mut()) {
        rewrite(t.decor_mut(), f);
    }
}

/// Sets `table.key` (`table` empty: a root key) to `v`, keeping the
/// comment that followed the old value.
fn set(doc: &mut DocumentMut, table: &str, key: &str, mut v: toml_edit::Value) {
    let item = if table.is_empty() {
        &mut doc[key]
    } else {
        &mut doc[table][key]
    };
    if let Some(old) = item.as_value() {
        *v.decor_mut() = old.decor().clone();
    }
    *item = Item::Value(v);
}

fn metrics_json(e: &Evaluation) -> Value {
    json!({
        "status": e.status.name(),
        "check_holds": e.failed.is_empty(),
        "failed_conditions": e.failed,
        "objective": e.objective,
        "metrics": e.metrics.map(|m| json!({
            "rms_error": m.rms_error,
            "final_error": m.final_error,
            "max_error": m.max_error,
            "settling_time": m.settling_time,
            "effort": m.effort,
            "runs_not_settled": m.not_settled,
        })),
        "problems": e.problems,
    })
}

/// `tune.json`.
pub fn to_json(t: &Tuned, opts: &TuneOptions) -> Value {
    let count = |s: Status| t.history[1..].iter().filter(|r| r.eval.status == s).count();
    let best = t.best();
    let gains: Vec<Value> = t
        .space
        .gains
        .iter()
        .enumerate()
        .map(|(k, g)| {
            // Every field in the gain's own unit; a gain searched relative
            // to its theorem bound also gives the multiples searched, and
            // its absolute box is the file's bound times them.
            let scale = g.file_bound.filter(|_| g.relative.is_some()).unwrap_or(1.0);
            let tuned_u = best.and_then(|b| b.u.as_ref()).map(|u| g.at(u[k]));
            let relative = g.relative.map(|r| {
                json!({
                    "to": match r {
                        super::space::Relative::BetaMin => "beta_min",
                        super::space::Relative::GammaMax => "gamma_max",
                    },
                    "bound_of_file": g.file_bound,
                    "start": g.start,
                    "lo": g.lo,
                    "hi": g.hi,
                    "tuned": tuned_u,
                })
            });
            json!({
                "name": g.name,
                "key": g.key,
                "file": g.file,
                "start": g.start * scale,
                "tuned": best.map(|b| b.eval.gains[k]).filter(|v| v.is_finite()),
                "lo": g.lo * scale,
                "hi": g.hi * scale,
                "scale": "log",
                "relative": relative,
            })
        })
        .collect();
    json!({
        "objective": opts.objective.text(),
        "budget": opts.budget,
        "seeds": t.seeds.iter().map(|s| s.map_or("file".to_string(), |s| s.to_string())).collect::<Vec<_>>(),
        "optimiser": {
            "method": "CMA-ES",
            "crate": "cmaes 0.2",
            "seed": opts.seed,
            "population": t.population,
            "sigma0_unit_box": SIGMA0,
        },
        "evaluations": t.history.len() - 1,
        "rejected_by_check": count(Status::Rejected),
        "diverged": count(Status::Diverged),
        "broken": count(Status::Broken),
        "violated": count(Status::Violated),
        "stopped": t.stopped,
        "best_evaluation": best.map(|b| b.evaluation),
        "sign_made_boundary_layer": t.space.adds_layer && best.is_some_and(|b| b.evaluation > 0),
        "gains": gains,
        "at_bounds": t.at_bounds().iter().map(|(g, end)| json!({"gain": g, "end": end})).collect::<Vec<_>>(),
        "failed_by_every_candidate": t.always_failed(),
        "warnings": t.warnings(),
        "before": metrics_json(&t.before),
        "after": t.after.as_ref().map(metrics_json),
    })
}

/// `history.csv`: one row per candidate, the file's own as evaluation 0.
pub fn history_csv(t: &Tuned) -> String {
    let mut out = String::from("evaluation,generation");
    for g in &t.space.gains {
        out.push(',');
        out.push_str(g.name);
    }
    out.push_str(",status,score,objective,rms_error,final_error,max_error,settling_time,effort,best_objective,failed_conditions\n");
    for r in &t.history {
        let m = r.eval.metrics;
        let mut row = vec![r.evaluation.to_string(), r.generation.to_string()];
        row.extend(r.eval.gains.iter().map(|&v| num(v)));
        row.push(r.eval.status.name().into());
        row.push(format!("{}", r.score));
        row.push(r.eval.objective.map_or(String::new(), num));
        let columns: [fn(&Metrics) -> Option<f64>; 5] = [
            |m| Some(m.rms_error),
            |m| Some(m.final_error),
            |m| Some(m.max_error),
            |m| m.settling_time,
            |m| Some(m.effort),
        ];
        for f in columns {
            row.push(m.as_ref().and_then(f).map_or(String::new(), num));
        }
        row.push(r.best.map_or(String::new(), num));
        row.push(csv_field(&r.eval.failed.join("; ")));
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// Writes `history.csv`, `tune.json` and (with plots) the convergence plot
/// into `dir`.
pub fn write(t: &Tuned, opts: &TuneOptions, dir: &std::path::Path) -> anyhow::Result<()> {
    write_atomic(&dir.join("history.csv"), &history_csv(t))?;
    write_atomic(
        &dir.join("tune.json"),
        &(serde_json::to_string_pretty(&to_json(t, opts))? + "\n"),
    )?;
    if opts.plots {
        let objective = opts.objective.text();
        crate::plots::tune_plot(dir, &convergence(t, &objective, opts.objective.unit()))
            .map_err(|e| anyhow::anyhow!("drawing the convergence plot: {e}"))?;
    }
    Ok(())
}

/// What the convergence plot draws of `t`: every simulated candidate's
/// objective, the best so far, the file's, and how many `check` rejected.
fn convergence<'a>(t: &Tuned, objective: &'a str, unit: &'a str) -> crate::plots::Convergence<'a> {
    use super::evaluate::Status;
    let simulated = t
        .history
        .iter()
        .filter_map(|r| {
            let o = r.eval.objective.filter(|o| o.is_finite() && *o > 0.0)?;
            (r.eval.status != Status::Rejected).then_some((
                r.evaluation as f64,
                o,
                r.eval.status == Status::Ok,
            ))
        })
        .collect();
    crate::plots::Convergence {
        objective,
        unit,
        evaluations: t.history.len(),
        simulated,
        best: t
            .history
            .iter()
            .filter_map(|r| Some((r.evaluation as f64, r.best?)))
            .collect(),
        file: t.before.objective,
        rejected: t.history[1..]
            .iter()
            .filter(|r| r.eval.status == Status::Rejected)
            .count(),
    }
}

/// The terminal's account: the search, then gains and metrics before and
/// after.
pub fn text(t: &Tuned, opts: &TuneOptions, name: &str) -> String {
    let n = t.history.len() - 1;
    let rejected = t.history[1..]
        .iter()
        .filter(|r| r.eval.status == Status::Rejected)
        .count();
    let mut s = format!(
        "tune {name}: CMA-ES, {n} candidates ({} per generation), {}; {rejected} rejected by check\n",
        t.population, t.stopped
    );
    let Some(after) = &t.after else {
        s.push_str("no candidate passed every check condition and completed its runs: nothing written but the history\n");
        let always = t.always_failed();
        if !always.is_empty() {
            s.push_str(&format!(
                "every candidate failed: {}; if no gain enters it (the graph, the leader's path, the formation, the thrust limits), change the scenario\n",
                always.join("; ")
            ));
        }
        return s;
    };
    let row = |label: &str, a: String, b: String| format!("  {label:<20} {a:>14} {b:>14}\n");
    s.push_str(&row("", "before".into(), "after".into()));
    for (k, g) in t.space.gains.iter().enumerate() {
        let b = g.file.map_or("(exact sign)".into(), num);
        let a = after.gains[k];
        let a = if a.is_finite() { num(a) } else { b.clone() };
        s.push_str(&row(g.name, b, a));
    }
    let verdict = |e: &Evaluation| {
        if e.failed.is_empty() {
            "all hold".to_string()
        } else {
            format!("{} FAIL", e.failed.len())
        }
    };
    s.push_str(&row("check", verdict(&t.before), verdict(after)));
    let opt = |v: Option<f64>| v.map_or("never".to_string(), |v| format!("{v:.3}"));
    let (mb, ma) = (t.before.metrics, after.metrics);
    let rows: [(&str, fn(&Metrics) -> Option<f64>); 5] = [
        ("rms_error (m)", |m| Some(m.rms_error)),
        ("final_error (m)", |m| Some(m.final_error)),
        ("max_error (m)", |m| Some(m.max_error)),
        ("settling_time (s)", |m| m.settling_time),
        ("effort", |m| Some(m.effort)),
    ];
    for (label, f) in rows {
        let (a, b) = (opt(mb.as_ref().and_then(f)), opt(ma.as_ref().and_then(f)));
        s.push_str(&row(label, a, b));
    }
    s.push_str(&row(
        "objective",
        opt(t.before.objective),
        opt(after.objective),
    ));
    if t.best().is_some_and(|b| b.evaluation == 0) {
        s.push_str("  no candidate beat the file's own gains: tuned.toml keeps them (try a larger --budget or another --seed)\n");
    }
    for (g, end) in t.at_bounds() {
        s.push_str(&format!(
            "  note: {g} ended on the {end} end of its search range; the optimum may lie beyond it{}\n",
            if g == "epsilon" && end == "upper" {
                " (a layer this wide holds the whole run: the law is linear there)"
            } else {
                ""
            }
        ));
    }
    for w in t.warnings() {
        s.push_str(&format!("  warning: {w}\n"));
    }
    for (label, e) in [("before", &t.before), ("after", after)] {
        for p in &e.problems {
            s.push_str(&format!("  {label}: {p}\n"));
        }
    }
    s.push_str(&format!(
        "wrote tuned.toml, history.csv, tune.json{} in {}/\n",
        if opts.plots { ", convergence.png" } else { "" },
        opts.out.display()
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_the_first_key_s_comments_or_the_first_table_s() {
        let mut doc: DocumentMut = "# old\nseed = 1\n\n[law]\nkind = \"B\"\n".parse().unwrap();
        edit_header(&mut doc, |old| format!("# new\n{old}"));
        assert_eq!(
            doc.to_string(),
            "# new\n# old\nseed = 1\n\n[law]\nkind = \"B\"\n"
        );
        let mut doc: DocumentMut = "# old\n[time]\ndt = 0.1\n\n[law]\nkind = \"B\"\n"
            .parse()
            .unwrap();
        edit_header(&mut doc, |old| format!("# new\n{old}"));
        assert!(
            doc.to_string().starts_with("# new\n# old\n[time]\n"),
            "{doc}"
        );
    }
}
