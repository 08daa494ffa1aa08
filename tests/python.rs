//! The Python package (crates/shoal-py): its pytest suite, run by the
//! README's test command.
//!
//! Builds the extension module (`cargo build -p shoal-py`, the profile
//! of this test), lays it beside the pure-Python layer in a scratch
//! directory as `shoal/_shoal.abi3.so` (what the wheel holds), and runs
//! `pytest crates/shoal-py/tests` in a virtual environment kept under the
//! target directory (`python-venv`, made on first use with the pinned
//! crates/shoal-py/requirements-test.txt from PyPI). `.ci/run` also builds
//! the real wheel with maturin into a fresh environment and runs the same
//! tests against the installed package.
//!
//! Needs `python3` (3.9 or later, with `venv`; `SHOAL_PYTHON` names
//! another) and PyPI on first use.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The target directory and this test's profile directory name
/// (`release` or `debug`), from where the test binary lives
/// (`target/<profile>/deps/`).
fn target() -> (PathBuf, String) {
    let exe = std::env::current_exe().expect("test binary path");
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps");
    let profile = profile_dir
        .file_name()
        .expect("profile dir")
        .to_string_lossy()
        .into_owned();
    (profile_dir.parent().expect("target").to_path_buf(), profile)
}

fn run(cmd: &mut Command, what: &str) {
    let out = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The virtual environment with the test requirements, made once.
fn venv(target: &Path, root: &Path) -> PathBuf {
    let dir = target.join("python-venv");
    let python = dir.join("bin").join("python");
    let requirements = root.join("crates/shoal-py/requirements-test.txt");
    let stamp = dir.join("requirements-test.txt");
    let wanted = std::fs::read_to_string(&requirements).expect("requirements");
    if python.exists() && std::fs::read_to_string(&stamp).ok().as_deref() == Some(&wanted) {
        return python;
    }
    let base = std::env::var_os("SHOAL_PYTHON").unwrap_or_else(|| "python3".into());
    let _ = std::fs::remove_dir_all(&dir);
    run(
        Command::new(&base).args(["-m", "venv"]).arg(&dir),
        "making the virtual environment (python3 -m venv; set SHOAL_PYTHON for another interpreter)",
    );
    run(
        Command::new(&python)
            .args(["-m", "pip", "install", "--quiet", "-r"])
            .arg(&requirements),
        "installing the test requirements from PyPI",
    );
    std::fs::write(&stamp, wanted).expect("stamp");
    python
}

#[test]
fn the_python_package_passes_its_tests() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (target, profile) = target();
    let mut build = Command::new(env!("CARGO"));
    build
        .args(["build", "--quiet", "-p", "shoal-py", "--target-dir"])
        .arg(&target)
        .current_dir(root);
    if profile == "release" {
        build.arg("--release");
    }
    run(&mut build, "building the extension module");

    let stage = tempfile::tempdir().expect("scratch");
    let pkg = stage.path().join("shoal");
    std::fs::create_dir(&pkg).expect("package dir");
    for entry in std::fs::read_dir(root.join("crates/shoal-py/python/shoal")).expect("layer") {
        let p = entry.expect("entry").path();
        if !p.is_file() || p.extension().is_some_and(|e| e == "so") {
            // The `scenarios` link (the wheel's copy; here the source
            // tree's are read), or a `maturin develop` module: this test's
            // own goes in below.
            continue;
        }
        std::fs::copy(&p, pkg.join(p.file_name().expect("name"))).expect("copy");
    }
    std::fs::copy(
        target.join(&profile).join("lib_shoal.so"),
        pkg.join("_shoal.abi3.so"),
    )
    .expect("the extension module was built");

    let python = venv(&target, root);
    run(
        Command::new(python)
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
            .arg(root.join("crates/shoal-py/tests"))
            .env("PYTHONPATH", stage.path())
            .env("SHOAL_BIN", env!("CARGO_BIN_EXE_shoal"))
            .current_dir(root),
        "pytest crates/shoal-py/tests",
    );
}
