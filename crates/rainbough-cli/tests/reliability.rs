//! The run's promises from the outside (docs/reliability.md): Ctrl-C
//! writes the record and exits 130, `kill -9` then `resume` ends with the
//! same bytes as a run never stopped, a run removes exactly what the
//! earlier run in its folder wrote, and damaged or finished runs are not
//! resumed.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{rainbough, refused, stderr, temp_dir, temp_path};

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_rainbough"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

/// Waits (up to a minute) until `path` exists.
fn wait_for(path: &Path, child: &mut Child) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before {} appeared",
            path.display()
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([name, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {name}");
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// The default branch for 2 s with preview frames: long enough to stop in
/// the middle (about 30 preview frames a second here).
fn run_args(out: &Path) -> Vec<String> {
    [
        "run",
        "--duration",
        "2",
        "--width",
        "320",
        "--height",
        "240",
        "--no-video",
        "--quiet",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([out.display().to_string()])
    .collect()
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// Every file of a run folder but timings.json and run.json, which record
/// wall-clock times and the command.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let name = p.strip_prefix(dir).unwrap().display().to_string();
                if name != "timings.json" && name != "run.json" {
                    out.push((name, std::fs::read(&p).unwrap()));
                }
            }
        }
    }
    out.sort();
    out
}

#[test]
fn ctrl_c_writes_the_record_and_exits_130() {
    let out = temp_path("sigint");
    let mut child = spawn(&strs(&run_args(&out)));
    wait_for(&out.join("frames/frame_00010.png"), &mut child);
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{e}");
    assert!(e.contains("interrupted at frame"), "{e}");
    assert!(e.contains("rainbough resume"), "{e}");
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["status"], "interrupted");
    let frames = summary["frames"].as_u64().unwrap();
    assert!((10..60).contains(&frames), "stopped at frame {frames}");
    assert_eq!(summary["history"].as_array().unwrap().len() as u64, frames);
    let manifest = json(&out.join("run.json"));
    assert_eq!(manifest["status"], "interrupted");
    for f in [
        "timings.json",
        "anim.glb",
        "plots/ledger.svg",
        "checkpoint.bin",
    ] {
        assert!(out.join(f).exists(), "{f} written at the interrupt");
    }
    // No frame past the one the run stopped after.
    assert!(
        !out.join(format!("frames/frame_{:05}.png", frames + 1))
            .exists()
    );
    // `render` will not make a video of an unfinished run.
    std::fs::create_dir_all(out.join("pov")).unwrap();
    refused(
        &rainbough(&["render", out.to_str().unwrap()]),
        &["stopped at frame", "rainbough resume"],
    );
    std::fs::remove_dir_all(out.join("pov")).unwrap();
    // Resumed, it completes.
    let o = rainbough(&["resume", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&out.join("summary.json"))["status"], "complete");
    assert!(!out.join("checkpoint.bin").exists());
    // A complete run has nothing to resume.
    refused(
        &rainbough(&["resume", out.to_str().unwrap()]),
        &["complete", "nothing to resume"],
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn kill_9_then_resume_gives_the_same_bytes() {
    let whole = temp_path("whole");
    let o = rainbough(&strs(&run_args(&whole)));
    assert!(o.status.success(), "{}", stderr(&o));
    let killed = temp_path("killed");
    let mut child = spawn(&strs(&run_args(&killed)));
    // Past the first checkpoint (t = 1 s, frame 30) and a few frames on,
    // which the resume redoes.
    wait_for(&killed.join("frames/frame_00036.png"), &mut child);
    signal(&child, "-KILL");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), None, "killed by a signal");
    let manifest = json(&killed.join("run.json"));
    assert_eq!(manifest["status"], "running", "nothing ran after kill -9");
    let o = rainbough(&["resume", killed.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (files(&whole), files(&killed));
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    let differ: Vec<&String> = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.1 != y.1)
        .map(|(x, _)| &x.0)
        .collect();
    assert!(differ.is_empty(), "differ after resume: {differ:?}");
    eprintln!(
        "kill -9 at frame >= 36, resumed from frame 30: {} files byte-identical",
        a.len()
    );
    std::fs::remove_dir_all(&whole).unwrap();
    std::fs::remove_dir_all(&killed).unwrap();
}

#[test]
fn a_run_removes_what_the_earlier_run_wrote_and_nothing_else() {
    let out = temp_dir("owned");
    let o_str = out.to_str().unwrap();
    // The user's files, one of them named like a frame.
    std::fs::create_dir_all(out.join("frames")).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("frames/frame_00099.png"), "mine").unwrap();
    let o = rainbough(&["run", "--duration", "0.2", "--quiet", "--out", o_str]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("frames/frame_00006.png").exists());
    // A second run that draws nothing and writes no video: the first
    // run's frames, video and OBJ meshes go; the user's files stay.
    let o = rainbough(&[
        "run",
        "--duration",
        "0.1",
        "--render",
        "none",
        "--quiet",
        "--out",
        o_str,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for gone in [
        "frames/frame_00006.png",
        "frames/frame_00006.obj",
        "rain.mp4",
    ] {
        assert!(
            !out.join(gone).exists(),
            "{gone} from the first run remains"
        );
    }
    for kept in ["notes.txt", "frames/frame_00099.png"] {
        assert_eq!(std::fs::read_to_string(out.join(kept)).unwrap(), "mine");
    }
    let m = json(&out.join("run.json"));
    assert_eq!(m["status"], "complete");
    let listed: Vec<&str> = m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert!(listed.contains(&"summary.json"));
    assert!(listed.contains(&"frames/frame_00003.obj"));
    assert!(!listed.contains(&"notes.txt"));
    assert!(!listed.contains(&"frames/frame_00099.png"));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn damaged_or_foreign_runs_are_not_resumed() {
    let out = temp_path("damaged-run");
    let o_str = out.to_str().unwrap().to_string();
    // No run at all.
    std::fs::create_dir_all(&out).unwrap();
    refused(&rainbough(&["resume", &o_str]), &["holds no run"]);
    // A run stopped by Ctrl-C, then its checkpoint damaged.
    let mut child = spawn(&strs(&run_args(&out)));
    wait_for(&out.join("checkpoint.bin"), &mut child);
    signal(&child, "-INT");
    assert_eq!(child.wait().unwrap().code(), Some(130));
    let path = out.join("checkpoint.bin");
    let mut bytes = std::fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x10;
    std::fs::write(&path, &bytes).unwrap();
    refused(
        &rainbough(&["resume", &o_str]),
        &["checkpoint.bin", "checksum"],
    );
    std::fs::write(&path, b"not a checkpoint").unwrap();
    refused(
        &rainbough(&["resume", &o_str]),
        &["not a rainbough checkpoint"],
    );
    // A manifest that is not ours is neither resumed nor cleaned up after.
    std::fs::write(out.join("run.json"), "{\"files\": 3}").unwrap();
    refused(
        &rainbough(&["resume", &o_str]),
        &["run.json", "not a rainbough run manifest"],
    );
    refused(
        &rainbough(&["run", "--duration", "0.1", "--out", &o_str]),
        &["run.json", "not a rainbough run manifest"],
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_failed_run_says_so_and_is_not_resumed() {
    // A 5 N s poke on a 1 g leaf tears its petiole apart at t = 0.3 s.
    let dir = temp_dir("failed");
    std::fs::write(
        dir.join("poke.toml"),
        "[simulation]\nduration = 1\npokes = [{ time = 0.3, leaf = 0, impulse = [0.0, 0.0, 5.0] }]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = common::rainbough_in(&["run", "poke.toml", "--out", "out", "--quiet"], &dir);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["status"], "failed");
    assert!(summary["error"].as_str().unwrap().contains("unstable"));
    assert_eq!(json(&out.join("run.json"))["status"], "failed");
    refused(
        &rainbough(&["resume", out.to_str().unwrap()]),
        &["failed", "would fail again"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
