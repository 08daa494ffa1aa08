//! # shoal — the runner as a library
//!
//! Scenario files in, results out: the `shoal` binary is a thin command
//! line over these modules, and other programs can use them too (e.g. to
//! load a bundled scenario and run a law of their own on it through
//! `shoal_sim::Engine`, as `examples/saturated_law.rs` does). This crate
//! alone knows TOML, files and the terminal; the libraries
//! (`shoal-graph`, `shoal-hydro`, `shoal-consensus`, `shoal-sim`) do the
//! work.

pub mod check;
pub mod currents;
pub mod input;
pub mod laws;
pub mod limits;
mod overrides;
mod plots;
pub mod registry;
pub mod run;
pub mod scenario;
pub mod stages;
pub mod sweep;
pub mod table;
pub mod tune;
pub mod vehicles;

use std::path::{Path, PathBuf};

/// Where the bundled scenarios live: `./scenarios` if present, else the
/// source tree this binary was built from.
pub fn bundled_dir() -> PathBuf {
    let local = PathBuf::from("scenarios");
    if local.is_dir() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
    }
}

/// A scenario given by path, or by the name of a bundled one (`paper/fig5`
/// for `scenarios/paper/fig5.toml`).
pub fn resolve(name: &str) -> PathBuf {
    let p = PathBuf::from(name);
    if p.exists() {
        return p;
    }
    let dir = bundled_dir();
    let with_ext = if name.ends_with(".toml") {
        name.to_string()
    } else {
        format!("{name}.toml")
    };
    let candidate = dir.join(with_ext);
    if candidate.exists() {
        candidate
    } else {
        p
    }
}
