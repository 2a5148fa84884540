//! Helpers shared by the command's end-to-end tests: running the binary,
//! temporary folders, reading what it printed, and skipping a test whose
//! outside tool is missing.

// Each test file uses some of these.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `rainbough` with `args` in the tests' working directory.
pub fn rainbough(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rainbough"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Runs `rainbough` with `args` in `dir`.
pub fn rainbough_in(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rainbough"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// A path in the temporary folder for this test process, with nothing
/// there yet.
pub fn temp_path(name: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("rainbough-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&path);
    path
}

/// An empty temporary folder for this test process.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = temp_path(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// What the command printed on stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The last line of stdout, as JSON.
pub fn last_json(out: &Output) -> serde_json::Value {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().last().expect("some output");
    serde_json::from_str(last).unwrap_or_else(|e| panic!("last line is not JSON ({e}): {last}"))
}

/// Asserts exit code 2 and that stderr contains every needle.
pub fn refused(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "expected exit code 2, got {:?}: {e}",
        o.status.code()
    );
    assert!(!e.contains("panicked"), "{e}");
    for n in needles {
        assert!(e.contains(n), "message lacks {n:?}: {e}");
    }
}

/// Says that a test is skipped because `what` is missing; a failure
/// instead when `RAINBOUGH_REQUIRE_TOOLS` is set (CI sets it).
pub fn missing(what: &str) {
    assert!(
        std::env::var_os("RAINBOUGH_REQUIRE_TOOLS").is_none(),
        "{what} is required (RAINBOUGH_REQUIRE_TOOLS is set) but not found"
    );
    eprintln!("skipped: {what} not found");
}

/// Whether `program` runs (`program -version`); [`missing`] when not.
pub fn have(program: &str) -> bool {
    let found = Command::new(program).arg("-version").output().is_ok();
    if !found {
        missing(&format!("{program} (apt-get install povray ffmpeg)"));
    }
    found
}

/// Whether `program` runs (`program version_flag`); [`missing`], naming
/// the Debian `package`, when not.
pub fn have_tool(program: &str, version_flag: &str, package: &str) -> bool {
    let found = Command::new(program).arg(version_flag).output().is_ok();
    if !found {
        missing(&format!("{program} (apt-get install {package})"));
    }
    found
}

/// A script of `tests/support/`.
pub fn support(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/support")
        .join(name)
}

/// Runs the default scene for `seconds` with no pictures and returns its
/// output folder and summary.
pub fn run_default(name: &str, seconds: &str) -> (PathBuf, serde_json::Value) {
    let dir = temp_path(name);
    let out = Command::new(env!("CARGO_BIN_EXE_rainbough"))
        .args([
            "run",
            "--render",
            "none",
            "--quiet",
            "--duration",
            seconds,
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    (dir, summary)
}
