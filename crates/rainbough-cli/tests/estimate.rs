//! `run`'s estimates of peak memory and disk against what runs of three
//! differently shaped scenes use: the default branch (six small leaves,
//! the video encoder dominates memory), the 1,000-leaf tree (the OBJ
//! meshes dominate disk), and 20 leaves of 33,000 mesh vertices each (the
//! animation files dominate both). The bar is a factor of 2 each way.
//! Memory is measured as GNU time's maximum resident set of the run (the
//! largest of rainbough and the tools it waited for); disk as the bytes of
//! every file in the output folder.

mod common;

use std::path::Path;
use std::process::Command;

use common::{missing, stderr, temp_dir};

/// Bytes of every file under `dir`.
fn disk(dir: &Path) -> u64 {
    let mut total = 0;
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let m = e.metadata().unwrap();
            if m.is_dir() {
                stack.push(e.path());
            } else {
                total += m.len();
            }
        }
    }
    total
}

/// The number after `key` in `text`, with its unit (MiB, kB, MB, GB) in
/// bytes.
fn figure(text: &str, key: &str) -> f64 {
    let at = text
        .find(key)
        .unwrap_or_else(|| panic!("no {key:?} in {text}"))
        + key.len();
    let mut words = text[at..].split_whitespace();
    let n: f64 = words.next().unwrap().parse().unwrap();
    let unit = words.next().unwrap().trim_end_matches([',', '(']);
    n * match unit {
        "MiB" => 1024.0 * 1024.0,
        "kB" => 1e3,
        "MB" => 1e6,
        "GB" => 1e9,
        u => panic!("unit {u}"),
    }
}

/// Runs `args` under GNU time into a fresh folder; returns (estimated
/// memory, measured memory, estimated disk, measured disk), bytes.
fn measure(name: &str, args: &[&str]) -> (f64, f64, f64, f64) {
    let out = temp_dir(name);
    let o = Command::new("/usr/bin/time")
        .args(["-f", "peak-kib %M", env!("CARGO_BIN_EXE_rainbough")])
        .args(args)
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    let line = e
        .lines()
        .find(|l| l.starts_with("estimates:"))
        .unwrap_or_else(|| panic!("no estimates line: {e}"));
    let peak_kib: f64 = e
        .lines()
        .find_map(|l| l.strip_prefix("peak-kib "))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let measured_disk = disk(&out) as f64;
    std::fs::remove_dir_all(&out).unwrap();
    (
        figure(line, "peak memory"),
        peak_kib * 1024.0,
        figure(line, "disk"),
        measured_disk,
    )
}

#[test]
fn estimates_hold_within_a_factor_of_two() {
    let time_ok = Command::new("/usr/bin/time")
        .args(["-f", "%M", "true"])
        .output()
        .is_ok_and(|o| o.status.success());
    let ffmpeg_ok = Command::new("ffmpeg").arg("-version").output().is_ok();
    if !time_ok || !ffmpeg_ok {
        missing("GNU time (Debian package time) and ffmpeg");
        return;
    }
    let dir = temp_dir("estimate-scenes");
    let big = dir.join("big.toml");
    std::fs::write(
        &big,
        "name = \"big-leaf-meshes\"\n[simulation]\nduration = 0.5\n\
         [[leaves]]\ncount = 20\nresolution = 512\nmesh_rows = 256\nmesh_cols = 128\n\
         [output]\nobj_every = 5\n",
    )
    .unwrap();
    let cases: [(&str, Vec<&str>); 3] = [
        ("default", vec!["run", "--duration", "2"]),
        (
            "tree",
            vec!["run", "--builtin", "tree", "--duration", "0.5"],
        ),
        ("big", vec!["run", big.to_str().unwrap()]),
    ];
    let mut bad = Vec::new();
    for (name, args) in &cases {
        let (em, mm, ed, md) = measure(name, args);
        let (rm, rd) = (em / mm, ed / md);
        eprintln!(
            "{name}: memory estimated {:.0} MiB, used {:.0} MiB (x{rm:.2}); disk estimated {:.1} MB, written {:.1} MB (x{rd:.2})",
            em / 1048576.0,
            mm / 1048576.0,
            ed / 1e6,
            md / 1e6
        );
        for (what, r) in [("memory", rm), ("disk", rd)] {
            if !(0.5..=2.0).contains(&r) {
                bad.push(format!("{name} {what} x{r:.2}"));
            }
        }
    }
    assert!(bad.is_empty(), "estimates off by more than 2x: {bad:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_that_cannot_fit_on_disk_is_refused_before_it_starts() {
    // 1e5 s of the tree with a mesh every frame: hundreds of terabytes.
    let out = temp_dir("too-big");
    let o = common::rainbough(&[
        "run",
        "--builtin",
        "tree",
        "--duration",
        "100000",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::refused(&o, &["would write about", "free", "output.obj_every"]);
    assert!(!out.join("run.json").exists(), "nothing written");
    std::fs::remove_dir_all(&out).unwrap();
}
