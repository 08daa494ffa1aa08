//! Rules about the repository itself: no source file over 800 lines
//! (docs/architecture.md, "Cross-cutting rules"), and every path that
//! docs/architecture.md names exists.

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

/// The repository paths a document names in backquotes: words with a `/`
/// that end in a file extension or name a directory of the repository.
fn named_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (k, chunk) in text.split('`').enumerate() {
        if k % 2 == 0 {
            continue; // outside backquotes
        }
        // `a/b.rs::Item` names an item in a file; `{x,y}.sh` two files.
        let path = chunk.split("::").next().unwrap_or(chunk).trim();
        if path.contains(' ') || !path.contains('/') || path.starts_with("http") {
            continue;
        }
        let first = path.split('/').next().unwrap();
        if ![
            "src",
            "crates",
            "tests",
            "benches",
            "examples",
            "docs",
            "scripts",
            "contrib",
            "scenarios",
        ]
        .contains(&first)
        {
            continue;
        }
        if let (Some(open), Some(close)) = (path.find('{'), path.find('}')) {
            for alt in path[open + 1..close].split(',') {
                out.push(format!("{}{}{}", &path[..open], alt, &path[close + 1..]));
            }
        } else {
            out.push(path.trim_end_matches('/').to_string());
        }
    }
    out
}

#[test]
fn every_path_architecture_md_names_exists() {
    let text = std::fs::read_to_string(root().join("docs/architecture.md")).unwrap();
    let paths = named_paths(&text);
    assert!(paths.len() > 30, "found only {} paths", paths.len());
    let missing: Vec<&String> = paths.iter().filter(|p| !root().join(p).exists()).collect();
    assert!(
        missing.is_empty(),
        "docs/architecture.md names missing paths: {missing:?}"
    );
}

#[test]
fn the_path_reader_reads_items_and_alternatives() {
    let p = named_paths("see `src/run.rs::run`, `tests/slurm/{cluster,run}.sh` and `not a path`");
    assert_eq!(
        p,
        vec!["src/run.rs", "tests/slurm/cluster.sh", "tests/slurm/run.sh"]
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
