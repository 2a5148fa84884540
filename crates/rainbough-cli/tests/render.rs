//! Rendering with the real POV-Ray 3.7 and ffmpeg. These tests need
//! `povray`, `ffmpeg` and `ffprobe`; where they are missing the tests say so
//! and pass, unless `RAINBOUGH_REQUIRE_TOOLS` is set (CI sets it), which
//! turns a missing tool into a failure.

mod common;

use std::path::Path;
use std::process::Command;

use common::{have, rainbough, temp_path};

fn ffprobe(file: &Path) -> (u64, u32, u32) {
    let out = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-count_frames",
            "-show_entries",
            "stream=nb_read_frames,width,height",
            "-of",
            "csv=p=0",
        ])
        .arg(file)
        .output()
        .expect("ffprobe runs");
    let text = String::from_utf8_lossy(&out.stdout);
    let f: Vec<&str> = text.trim().split(',').collect();
    (
        f[2].parse().unwrap(),
        f[0].parse().unwrap(),
        f[1].parse().unwrap(),
    )
}

#[test]
fn povray_renders_the_default_scene_and_ffmpeg_makes_the_video() {
    if !(have("povray") && have("ffmpeg") && have("ffprobe")) {
        return;
    }
    let dir = temp_path("default");
    let out = rainbough(&[
        "run",
        "--duration",
        "0.2",
        "--render",
        "povray",
        "--width",
        "160",
        "--height",
        "120",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    // Frame 0 and the 6 frames of 0.2 s at 30 per second, no warning about
    // the scenes.
    assert!(!stderr.contains("povray warning"), "{stderr}");
    for n in 0..=6 {
        let png = dir.join(format!("frames/frame_{n:05}.png"));
        let img = image::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        assert_eq!((img.width(), img.height()), (160, 120));
    }
    let (frames, w, h) = ffprobe(&dir.join("rain.mp4"));
    eprintln!("rain.mp4: {frames} frames of {w} x {h}");
    assert_eq!((frames, w, h), (7, 160, 120));
    assert!(dir.join("rain.gif").metadata().unwrap().len() > 0);
    // The plots: SVG from plotters, PNG through ffmpeg's SVG decoder.
    for name in ["tip_displacement", "ledger", "drops_on_leaves"] {
        let svg = std::fs::read_to_string(dir.join(format!("plots/{name}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("time, s"), "{name}");
        let img = image::open(dir.join(format!("plots/{name}.png"))).unwrap();
        assert_eq!((img.width(), img.height()), (800, 480));
    }

    // A render that stopped resumes: only the missing frame is redone.
    std::fs::remove_file(dir.join("frames/frame_00003.png")).unwrap();
    let out = rainbough(&[
        "render",
        dir.to_str().unwrap(),
        "--width",
        "160",
        "--height",
        "120",
        "--no-video",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("1 frames rendered") && stderr.contains("6 already there"),
        "{stderr}"
    );
    assert!(dir.join("frames/frame_00003.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn without_povray_the_run_still_writes_everything_else_and_says_how_to_get_it() {
    let dir = temp_path("nopov");
    let empty = temp_path("empty-path");
    std::fs::create_dir_all(&empty).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rainbough"))
        .args([
            "run",
            "--duration",
            "0.1",
            "--render",
            "povray",
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ])
        .env("PATH", &empty)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("apt-get install povray"), "{stderr}");
    assert!(dir.join("summary.json").exists());
    assert!(dir.join("pov/frame_00000.pov").exists());
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&empty);
}

#[test]
fn an_output_folder_that_cannot_be_written_fails_before_the_run() {
    let dir = temp_path("file");
    std::fs::write(&dir, b"a file").unwrap();
    let out = rainbough(&["run", "--quiet", "--out", dir.join("sub").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("cannot be written"), "{stderr}");
    let _ = std::fs::remove_file(&dir);
}

#[test]
fn the_preview_renderer_draws_every_frame_and_ffmpeg_makes_the_video() {
    let dir = temp_path("preview");
    let out = rainbough(&[
        "run",
        "--duration",
        "0.2",
        "--width",
        "160",
        "--height",
        "120",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    for n in 0..=6 {
        let img = image::open(dir.join(format!("frames/frame_{n:05}.png"))).unwrap();
        assert_eq!((img.width(), img.height()), (160, 120));
    }
    assert!(
        !dir.join("pov").exists(),
        "the preview writes no POV-Ray scenes"
    );
    if have("ffmpeg") && have("ffprobe") {
        let (frames, w, h) = ffprobe(&dir.join("rain.mp4"));
        assert_eq!((frames, w, h), (7, 160, 120));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// POV-Ray itself does not render a scene to the same bytes twice: the 7
/// frames of this scene rendered twice at 160 x 120 on one job differed in
/// one pixel of one frame by 16 levels of 255; shards against one render,
/// one pixel by 19. Frames of shards are held to that spread with a
/// margin: at most 0.5 % of the pixels differ at all, and at most 0.1 % by
/// more than 16 levels.
const POVRAY_SPREAD: (u8, f64, f64) = (16, 0.005, 0.001);

/// The frames whose pixels differ between two renders by more than
/// POV-Ray's own spread, with the largest difference of a channel and the
/// shares of pixels that differ and that differ by more than 16 levels.
fn differing(a: &[(String, Vec<u8>)], b: &[(String, Vec<u8>)]) -> Vec<(String, u8, f64, f64)> {
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>(),
        "the same frames"
    );
    let mut worst = (0u8, 0.0f64, 0.0f64);
    let out = a
        .iter()
        .zip(b)
        .filter_map(|(x, y)| {
            let pixels = (x.1.len() / 3).max(1) as f64;
            let diffs: Vec<u8> =
                x.1.chunks(3)
                    .zip(y.1.chunks(3))
                    .map(|(p, q)| {
                        p.iter()
                            .zip(q)
                            .map(|(u, v)| u.abs_diff(*v))
                            .max()
                            .unwrap_or(0)
                    })
                    .collect();
            let d = diffs.iter().copied().max().unwrap_or(255);
            let off = diffs.iter().filter(|&&v| v > 0).count() as f64 / pixels;
            let far = diffs.iter().filter(|&&v| v > POVRAY_SPREAD.0).count() as f64 / pixels;
            worst = (worst.0.max(d), worst.1.max(off), worst.2.max(far));
            (x.1.len() != y.1.len() || off > POVRAY_SPREAD.1 || far > POVRAY_SPREAD.2)
                .then(|| (x.0.clone(), d, off, far))
        })
        .collect();
    eprintln!(
        "largest difference {} levels; {:.3} % of pixels differ, {:.3} % by more than {}",
        worst.0,
        worst.1 * 100.0,
        worst.2 * 100.0,
        POVRAY_SPREAD.0
    );
    out
}

/// The decoded pixels of every frame in `dir/frames/`, by name.
fn frame_pixels(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir.join("frames"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".png"))
        .map(|e| {
            let img = image::open(e.path()).unwrap().to_rgb8();
            (e.file_name().to_string_lossy().into_owned(), img.into_raw())
        })
        .collect();
    out.sort();
    out
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let t = to.join(e.file_name());
        if e.path().is_dir() {
            copy_dir(&e.path(), &t);
        } else {
            std::fs::copy(e.path(), t).unwrap();
        }
    }
}

#[test]
fn render_shards_make_the_same_frames_as_one_render() {
    if !(have("povray") && have("ffmpeg")) {
        return;
    }
    let base = temp_path("shards");
    let scenes = base.join("scenes");
    let o = rainbough(&[
        "run",
        "--duration",
        "0.2",
        "--render",
        "povray",
        "--export-only",
        "--quiet",
        "--out",
        scenes.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(rainbough::render::pov_scenes(&scenes).len(), 7);
    assert!(
        !scenes.join("frames/frame_00000.png").exists(),
        "not rendered"
    );
    let size = [
        "--width", "160", "--height", "120", "--jobs", "1", "--quiet",
    ];
    let render = |dir: &Path, extra: &[&str]| {
        let mut args = vec!["render", dir.to_str().unwrap()];
        args.extend_from_slice(&size);
        args.extend_from_slice(extra);
        Command::new(env!("CARGO_BIN_EXE_rainbough"))
            .args(&args)
            .spawn()
            .unwrap()
    };
    // One render.
    let one = base.join("one");
    copy_dir(&scenes, &one);
    assert!(render(&one, &[]).wait().unwrap().success());
    // Two shards at once, as two workers on a shared folder would: the
    // one that finishes last finds every frame and makes the video.
    let two = base.join("two");
    copy_dir(&scenes, &two);
    let (mut a, mut b) = (
        render(&two, &["--shard", "1/2"]),
        render(&two, &["--shard", "2/2"]),
    );
    assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
    assert!(
        two.join("rain.mp4").exists(),
        "the last shard made the video"
    );
    let (p1, p2) = (frame_pixels(&one), frame_pixels(&two));
    assert_eq!(p1.len(), 7);
    let d = differing(&p1, &p2);
    assert!(
        d.is_empty(),
        "shards render other pixels than one render: {d:?}"
    );
    // One shard only; `render` without --shard fills in the rest.
    let half = base.join("half");
    copy_dir(&scenes, &half);
    assert!(render(&half, &["--shard", "1/2"]).wait().unwrap().success());
    assert_eq!(frame_pixels(&half).len(), 4, "frames 0, 2, 4, 6");
    assert!(
        !half.join("rain.mp4").exists(),
        "no video before every frame"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_rainbough"))
        .args([
            "render",
            half.to_str().unwrap(),
            "--width",
            "160",
            "--height",
            "120",
        ])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("3 frames rendered") && e.contains("4 already there"),
        "{e}"
    );
    let d = differing(&frame_pixels(&half), &p1);
    assert!(d.is_empty(), "{d:?}");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(half.join("run.json")).unwrap()).unwrap();
    let listed = manifest["files"].as_array().unwrap();
    assert!(listed.iter().any(|f| f == "frames/frame_00006.png"));
    assert!(listed.iter().any(|f| f == "rain.mp4"));
    // GNU parallel over three shards, as `parallel` over ssh would on a
    // cluster.
    if common::have_tool("parallel", "--version", "parallel") {
        let par = base.join("parallel");
        copy_dir(&scenes, &par);
        let o = Command::new("parallel")
            .args([
                "--halt",
                "now,fail=1",
                env!("CARGO_BIN_EXE_rainbough"),
                "render",
            ])
            .arg(&par)
            .args(["--shard", "{}/3"])
            .args(size)
            .args([":::", "1", "2", "3"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let d = differing(&frame_pixels(&par), &p1);
        assert!(d.is_empty(), "{d:?}");
        assert!(par.join("rain.mp4").exists());
    }
    std::fs::remove_dir_all(&base).unwrap();
}

#[test]
fn bad_shards_are_refused() {
    for bad in ["0/2", "3/2", "1", "a/b", "1/0"] {
        let o = rainbough(&["render", "nowhere", "--shard", bad]);
        common::refused(&o, &["--shard", "K/N"]);
    }
}
