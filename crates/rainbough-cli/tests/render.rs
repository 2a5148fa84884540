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
