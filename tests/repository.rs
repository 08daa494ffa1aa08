//! Rules about the repository itself: no source file over 800 lines
//! (docs/architecture.md, "Cross-cutting rules"), every path that
//! docs/architecture.md names exists, and no runner file outside a law's or
//! vehicle's declaration and the registry names it.

use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            if name != "target" && !name.starts_with('.') {
                rust_files(&p, out);
            }
        } else if name.ends_with(".rs") {
            out.push(p);
        }
    }
}

/// The longest a source file may be, inline tests included.
const MAX_LINES: usize = 800;

#[test]
fn no_source_file_is_over_800_lines() {
    let mut files = Vec::new();
    for d in ["src", "crates", "tests", "benches", "examples"] {
        rust_files(&root().join(d), &mut files);
    }
    assert!(files.len() > 50, "found only {} files", files.len());
    let long: Vec<String> = files
        .iter()
        .filter_map(|p| {
            let n = std::fs::read_to_string(p).unwrap().lines().count();
            (n > MAX_LINES).then(|| format!("{} ({n} lines)", p.display()))
        })
        .collect();
    assert!(long.is_empty(), "over {MAX_LINES} lines: {long:?}");
}

/// The names the runner's code may use only in their declarations: the
/// built-in laws' and vehicles' concrete types and the names files give
/// (`src/laws/`, `src/vehicles/`), and the neighbourhood rules' variants
/// and topology types (`src/neighbourhoods/`).
const DECLARED: &[(&str, &[&str])] = &[
    ("src/laws", &["LawF", "LawA", "LawB", "LawS", "LawC"]),
    (
        "src/vehicles",
        &[
            "PointMass1",
            "PointMass2",
            "Marine",
            "Torpedo",
            "InfanteParams",
            "FossenParams",
            "Remus100",
            "PilotGains",
            "\"single_integrator\"",
            "\"double_integrator\"",
            "\"infante\"",
            "\"fossen\"",
            "\"remus100\"",
        ],
    ),
    (
        "src/neighbourhoods",
        &[
            "Neighbourhood::Fixed",
            "Neighbourhood::Radius",
            "Neighbourhood::Maintained",
            "TopologySpec::Fixed",
            "TopologySpec::Radius",
            "TopologySpec::Maintained",
            "RadiusNeighbours",
            "MaintainedEdges",
        ],
    ),
];

#[test]
fn laws_vehicles_and_rules_are_named_only_by_their_declarations() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let mut found = Vec::new();
    for p in &files {
        let text = std::fs::read_to_string(p).unwrap();
        for (dir, names) in DECLARED {
            if p.starts_with(root().join(dir)) {
                continue;
            }
            for (k, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                for name in *names {
                    let hit = code.match_indices(name).any(|(i, _)| {
                        // Whole words only (`LawB` but not `LawBSpec`).
                        let after = code[i + name.len()..].chars().next();
                        !after.is_some_and(|c| c.is_alphanumeric() || c == '_')
                    });
                    if hit {
                        found.push(format!("{}:{}: {name}", p.display(), k + 1));
                    }
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "named outside their declarations: {found:#?}"
    );
    // The check can fail: the declarations themselves name them.
    let law_b = std::fs::read_to_string(root().join("src/laws/b.rs")).unwrap();
    assert!(law_b.contains("LawB"));
    let radius = std::fs::read_to_string(root().join("src/neighbourhoods/radius.rs")).unwrap();
    assert!(radius.contains("Neighbourhood::Radius"));
}

/// The top-level directories of the repository a path may start with.
const TOP: &[&str] = &[
    "src",
    "crates",
    "tests",
    "benches",
    "examples",
    "docs",
    "scripts",
    "contrib",
    "scenarios",
];

/// The repository paths a document names in backquotes: words with a `/`
/// that start at a top-level directory, or that end in a source file's
/// extension or a `/` (paths relative to a crate's `src/`: `plant/mod.rs`,
/// `engine/`). Placeholders in capitals (`DIR/`) are not paths.
fn named_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (k, chunk) in text.split('`').enumerate() {
        if k % 2 == 0 {
            continue; // outside backquotes
        }
        // `a/b.rs::Item` names an item in a file; `{x,y}.sh` two files.
        let path = chunk.split("::").next().unwrap_or(chunk).trim();
        if path.contains(' ') || !path.contains('/') || path.starts_with(|c: char| c.is_uppercase())
        {
            continue;
        }
        let top = TOP.contains(&path.split('/').next().unwrap());
        let file_like = [".rs", ".md", ".sh", ".toml", "/"]
            .iter()
            .any(|e| path.ends_with(e));
        if !top && !file_like {
            continue;
        }
        if let (Some(open), Some(close)) = (path.find('{'), path.find('}')) {
            for alt in path[open + 1..close].split(',') {
                out.push(format!("{}{}{}", &path[..open], alt, &path[close + 1..]));
            }
        } else {
            out.push(path.to_string());
        }
    }
    out
}

/// Whether `path` exists: from the root when it starts at a top-level
/// directory, else under `src/` or some crate's `src/`; `dir/*.ext` when
/// `dir` holds such a file.
fn exists(path: &str) -> bool {
    let mut bases = vec![root().to_path_buf()];
    if !TOP.contains(&path.split('/').next().unwrap()) {
        bases = vec![root().join("src")];
        for c in std::fs::read_dir(root().join("crates")).unwrap().flatten() {
            bases.push(c.path().join("src"));
        }
    }
    bases.iter().any(|b| match path.rsplit_once("/*") {
        Some((dir, ext)) => std::fs::read_dir(b.join(dir)).is_ok_and(|mut d| {
            d.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().ends_with(ext)))
        }),
        None => b.join(path).exists(),
    })
}

#[test]
fn every_path_architecture_md_names_exists() {
    let text = std::fs::read_to_string(root().join("docs/architecture.md")).unwrap();
    let paths = named_paths(&text);
    assert!(paths.len() > 40, "found only {} paths", paths.len());
    let missing: Vec<&String> = paths.iter().filter(|p| !exists(p)).collect();
    assert!(
        missing.is_empty(),
        "docs/architecture.md names missing paths: {missing:?}"
    );
    // The checker itself: a path that is not there is caught.
    assert!(!exists("crates/shoal-sim/src/plant.rs"));
    assert!(!exists("plant.rs/"));
    assert!(exists("plant/torpedo.rs") && exists("contrib/slurm/*.sh"));
}

#[test]
fn the_path_reader_reads_items_and_alternatives() {
    let p = named_paths(
        "see `src/run.rs::run`, `tests/slurm/{cluster,run}.sh`, `engine/`, `DIR/` and `not a path`",
    );
    assert_eq!(
        p,
        vec![
            "src/run.rs",
            "tests/slurm/cluster.sh",
            "tests/slurm/run.sh",
            "engine/"
        ]
    );
}

#[test]
fn code_and_docs_cite_the_projects_own_docs() {
    // Citations go to docs/theory.md §N, never to a specification outside
    // the repository.
    let mut files = Vec::new();
    for d in ["src", "crates", "tests", "benches", "examples"] {
        rust_files(&root().join(d), &mut files);
    }
    for d in std::fs::read_dir(root().join("docs")).unwrap().flatten() {
        files.push(d.path());
    }
    files.push(root().join("README.md"));
    let needle = ["SPEC", " §"].concat();
    let citing: Vec<String> = files
        .iter()
        .filter(|p| {
            std::fs::read_to_string(p)
                .map(|t| t.contains(&needle))
                .unwrap_or(false)
        })
        .map(|p| p.display().to_string())
        .collect();
    assert!(
        citing.is_empty(),
        "files citing an outside spec: {citing:?}"
    );
}

/// The modules a crate's module at `path` (its `src/`-relative path as
/// module names: `engine/world.rs` → `["engine", "world"]`) refers to, by
/// `crate::a::b` and `super::a`, truncated to `depth` names; comments and
/// everything from the first `#[cfg(test)]` on are left out.
fn imports(text: &str, path: &[String], depth: usize) -> Vec<Vec<String>> {
    let code: String = text
        .split("#[cfg(test)]")
        .next()
        .unwrap_or("")
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
            .collect()
    };
    let mut out = Vec::new();
    for (i, _) in code.match_indices("crate::") {
        if code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let rest = &code[i + "crate::".len()..];
        let mut names = vec![ident(rest)];
        let after = &rest[names[0].len()..];
        if let Some(next) = after.strip_prefix("::") {
            let n = ident(next);
            if !n.is_empty() {
                names.push(n);
            }
        }
        names.retain(|n| !n.is_empty());
        names.truncate(depth);
        out.push(names);
    }
    for (i, _) in code.match_indices("super::") {
        if code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let name = ident(&code[i + "super::".len()..]);
        if name.is_empty() || path.is_empty() {
            continue;
        }
        let mut names: Vec<String> = path[..path.len() - 1].to_vec();
        names.push(name);
        if names.len() >= depth {
            names.truncate(depth);
            out.push(names);
        }
    }
    out
}

/// A cycle among the modules of the crate whose sources are in `src`
/// (modules at `depth` names), if any.
fn import_cycle(src: &Path, depth: usize) -> Option<Vec<String>> {
    use std::collections::{BTreeMap, BTreeSet};
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(src).unwrap().with_extension("");
        let mut path: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        if matches!(
            path.last().map(String::as_str),
            Some("mod" | "lib" | "main")
        ) {
            path.pop();
        }
        if path.iter().any(|p| p == "tests") || path.len() < depth {
            continue;
        }
        let module: Vec<String> = path[..depth].to_vec();
        let text = std::fs::read_to_string(f).unwrap();
        for target in imports(&text, &path, depth) {
            if target.len() == depth && target != module {
                edges.entry(module.clone()).or_default().insert(target);
            }
        }
    }
    // Depth-first search for a back edge.
    fn visit(
        v: &Vec<String>,
        edges: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        state: &mut BTreeMap<Vec<String>, u8>,
        stack: &mut Vec<Vec<String>>,
    ) -> Option<Vec<String>> {
        state.insert(v.clone(), 1);
        stack.push(v.clone());
        for w in edges.get(v).into_iter().flatten() {
            match state.get(w) {
                Some(1) => {
                    let from = stack.iter().position(|x| x == w).unwrap();
                    return Some(stack[from..].iter().map(|m| m.join("::")).collect());
                }
                Some(_) => {}
                None => {
                    if let Some(c) = visit(w, edges, state, stack) {
                        return Some(c);
                    }
                }
            }
        }
        stack.pop();
        state.insert(v.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in edges.keys() {
        if !state.contains_key(v) {
            if let Some(c) = visit(v, &edges, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn module_imports_are_acyclic_within_each_crate() {
    let mut crates = vec![root().join("src")];
    for c in ["shoal-graph", "shoal-hydro", "shoal-consensus", "shoal-sim"] {
        crates.push(root().join("crates").join(c).join("src"));
    }
    for src in &crates {
        for depth in [1, 2] {
            assert_eq!(
                import_cycle(src, depth),
                None,
                "{}: modules that import each other (depth {depth})",
                src.display()
            );
        }
    }
    // The check can fail: two modules naming each other are a cycle.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.rs"), "use crate::b::X;\n").unwrap();
    std::fs::write(dir.path().join("b.rs"), "pub fn f() { crate::a::g() }\n").unwrap();
    assert!(import_cycle(dir.path(), 1).is_some());
}
