//! Checkpoints: a run stopped part way and resumed from its checkpoint
//! ends with the same bytes as a run never stopped (every output but
//! timings.json, which is wall-clock, and run.json, which records the
//! command); damaged checkpoints are refused with a message that says how.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use rainbough::render::preview::SoftwarePreview;
use rainbough::run::checkpoint::{CHECKPOINT_FILE, Checkpoint};
use rainbough::run::folder::{OutputFolder, RunManifest, RunStatus, read_manifest};
use rainbough::run::{RunOptions, run_in};
use rainbough::scene::{Scene, builtin::builtin};
use rainbough::world::World;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rainbough-ckpt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn options(scene: &Scene, dir: &Path) -> RunOptions {
    RunOptions {
        pov: true,
        preview: Some((160, 120)),
        obj_every: 7,
        checkpoint_every: 0.25,
        ..RunOptions::of_scene(scene, dir.to_path_buf())
    }
}

/// Runs `scene` into `dir`, stopping after frame `stop_at` if given;
/// returns the status.
fn run(scene: &Scene, dir: &Path, stop_at: Option<u64>) -> RunStatus {
    let mut world = World::build(scene, "test").unwrap();
    let manifest = RunManifest::new(
        &scene.name,
        scene.simulation.seed,
        world.frame_count(),
        vec![],
    );
    let (mut folder, _) = OutputFolder::claim(dir, manifest).unwrap();
    let outcome = run_in(
        &mut world,
        &mut folder,
        &options(scene, dir),
        &mut SoftwarePreview,
        None,
        |frame, _| {
            if stop_at == Some(frame) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    )
    .unwrap();
    folder.finish(outcome.status, None).unwrap();
    outcome.status
}

/// Resumes the run in `dir` from its checkpoint.
fn resume(dir: &Path) -> RunStatus {
    let cp = Checkpoint::read(&dir.join(CHECKPOINT_FILE)).unwrap();
    let scene = cp.scene("resumed").unwrap();
    let mut world = World::build(&scene, "resumed").unwrap();
    let mut folder = OutputFolder::reopen(dir).unwrap();
    let outcome = run_in(
        &mut world,
        &mut folder,
        &options(&scene, dir),
        &mut SoftwarePreview,
        Some(cp),
        |_, _| ControlFlow::Continue(()),
    )
    .unwrap();
    folder.finish(outcome.status, None).unwrap();
    outcome.status
}

/// Every file under `dir` but the two that may differ, with its bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let name = p.strip_prefix(dir).unwrap().display().to_string();
            if name != "timings.json" && name != "run.json" {
                out.insert(name, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn resumed_run_matches(scene: &Scene, stop_at: u64, tag: &str) {
    let (a, b) = (
        temp(&format!("{tag}-whole")),
        temp(&format!("{tag}-stopped")),
    );
    assert_eq!(run(scene, &a, None), RunStatus::Complete);
    assert_eq!(run(scene, &b, Some(stop_at)), RunStatus::Interrupted);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(b.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    assert_eq!(summary["frames"], stop_at);
    assert!(b.join(CHECKPOINT_FILE).exists());
    assert_eq!(resume(&b), RunStatus::Complete);
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "the same files"
    );
    let differ: Vec<&String> = fa.keys().filter(|k| fa[*k] != fb[*k]).collect();
    assert!(
        differ.is_empty(),
        "{tag}: files differ after resume: {differ:?}"
    );
    eprintln!(
        "{tag}: stopped at frame {stop_at}, resumed: {} files byte-identical to the whole run",
        fa.len()
    );
    // A complete run keeps no checkpoint, and its manifest lists its files.
    assert!(!b.join(CHECKPOINT_FILE).exists());
    let m = read_manifest(&b).unwrap().unwrap();
    assert_eq!(m.status, RunStatus::Complete);
    assert_eq!(
        m.files.len(),
        fa.len() + 1,
        "every file but run.json listed"
    );
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn a_resumed_run_ends_with_the_same_bytes() {
    // The default branch in rain: rods under ROS34, drops in the air,
    // water, tails and wet traces on leaves,
    // random gusts. Stopped between two checkpoints (every 7.5 frames at
    // 30 fps): the resume redoes the frames after frame 15.
    let mut scene = builtin("default").unwrap();
    scene.simulation.duration = 1.2;
    scene.rain.gust = 0.5;
    resumed_run_matches(&scene, 19, "default");
}

#[test]
fn a_resumed_run_ends_with_the_same_bytes_under_bdf2() {
    // BDF2 carries the step before in the checkpoint: the resume must
    // hand it on to the bit.
    let mut scene = builtin("default").unwrap();
    scene.simulation.duration = 1.2;
    scene.model.integrator = Some(rainbough::rod::Integrator::Bdf2);
    resumed_run_matches(&scene, 19, "bdf2");
}

#[test]
fn a_resumed_run_ends_with_the_same_bytes_under_the_paper_preset() {
    // The paper's choices: Kelvin-Voigt damping, its own drag and schedule.
    let mut scene = builtin("single-leaf").unwrap();
    scene.simulation.duration = 1.0;
    scene.preset = rainbough::scene::Preset::Paper;
    resumed_run_matches(&scene, 8, "paper");
}

#[test]
fn damaged_checkpoints_are_refused() {
    let mut scene = builtin("default").unwrap();
    scene.simulation.duration = 0.5;
    let dir = temp("damaged");
    assert_eq!(run(&scene, &dir, Some(4)), RunStatus::Interrupted);
    let path = dir.join(CHECKPOINT_FILE);
    let good = std::fs::read(&path).unwrap();
    assert!(Checkpoint::from_bytes(&good, &path).is_ok());
    let mut flipped = good.clone();
    let last = flipped.len() - 1;
    flipped[last] ^= 0x40;
    let e = Checkpoint::from_bytes(&flipped, &path).unwrap_err();
    assert!(e.to_string().contains("checksum"), "{e}");
    let e = Checkpoint::from_bytes(&good[..good.len() / 2], &path).unwrap_err();
    assert!(e.to_string().contains("damaged"), "{e}");
    let e = Checkpoint::from_bytes(b"PK\x03\x04 not ours", &path).unwrap_err();
    assert!(e.to_string().contains("not a rainbough checkpoint"), "{e}");
    // Another version of the program: its name sits after magic, layout
    // and length (16 + 4 + 4 bytes).
    let mut other = good.clone();
    let at = 24 + "rainbough ".len();
    other[at] = b'9';
    let e = Checkpoint::from_bytes(&other, &path).unwrap_err();
    assert!(
        e.to_string().contains("resumes only its own checkpoints"),
        "{e}"
    );
    let mut layout = good;
    layout[16] = 99;
    let e = Checkpoint::from_bytes(&layout, &path).unwrap_err();
    assert!(e.to_string().contains("layout 99"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
