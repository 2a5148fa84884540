//! `rainbough view` end to end, driven by scripts: screenshots at the
//! window's size that change when the camera turns and when the rain and
//! wind change, a poked leaf that rings down, the paused picture held to
//! the GPU preview's (straight away and after a restart), a recording
//! made into frames and rain.mp4, and refusals (a bad script line, no
//! display, no Vulkan driver).
//!
//! The window needs an X display and a Vulkan adapter. The tests use
//! `DISPLAY` if it is set, else start an Xvfb of their own for each
//! window (Debian package xvfb); lavapipe (mesa-vulkan-drivers) will do
//! for Vulkan. Without them the tests say so and pass, unless
//! `RAINBOUGH_REQUIRE_TOOLS` is set, as in CI.

mod common;

use common::{refused, temp_dir};

#[cfg(not(feature = "viewer"))]
#[test]
fn without_the_feature_view_says_how_to_build_it() {
    let o = common::rainbough(&["view"]);
    refused(&o, &["cargo build --release --features viewer"]);
}

#[test]
fn a_bad_script_line_is_refused_with_its_number() {
    let dir = temp_dir("view-bad-script");
    let script = dir.join("bad.txt");
    std::fs::write(&script, "wait 0.1\n\norbit 10\n").unwrap();
    let o = common::rainbough(&["view", "--script", script.to_str().unwrap()]);
    if cfg!(feature = "viewer") {
        refused(&o, &["bad.txt:3", "orbit YAW_DEG PITCH_DEG"]);
        std::fs::write(&script, "poke 99 0 0 1e-4\n").unwrap();
        let o = common::rainbough(&["view", "--script", script.to_str().unwrap()]);
        refused(&o, &["bad.txt:1", "no leaf 99", "6 leaves"]);
    } else {
        refused(&o, &["--features viewer"]);
    }
}

#[cfg(feature = "viewer")]
mod window {
    use std::path::{Path, PathBuf};
    use std::process::{Child, Command, Output, Stdio};
    use std::sync::atomic::{AtomicU32, Ordering};

    use image::RgbImage;

    use super::common::{missing, stderr};
    use super::*;

    /// An Xvfb of the test's own, ended when dropped.
    struct Xvfb(Child);

    impl Drop for Xvfb {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }

    /// The X display to open windows on: `DISPLAY`, else a new Xvfb on a
    /// display numbered from the process id and a count; none without
    /// either.
    fn display() -> Option<(String, Option<Xvfb>)> {
        if let Some(d) = std::env::var_os("DISPLAY").filter(|d| !d.is_empty()) {
            return Some((d.to_string_lossy().into_owned(), None));
        }
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let n = 300 + (std::process::id() % 200) * 8 + NEXT.fetch_add(1, Ordering::SeqCst) % 8;
        let name = format!(":{n}");
        let child = Command::new("Xvfb")
            .args([
                name.as_str(),
                "-screen",
                "0",
                "1600x1000x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        let server = Xvfb(child);
        let socket = PathBuf::from(format!("/tmp/.X11-unix/X{n}"));
        for _ in 0..200 {
            if socket.exists() {
                return Some((name, Some(server)));
            }
            std::thread::sleep(std::time::Duration::from_millis(25));
        }
        None
    }

    /// Runs `rainbough view ARGS` in `dir` on a display; none (after
    /// [`missing`]) without a display or a Vulkan adapter.
    fn view(args: &[&str], dir: &Path) -> Option<Output> {
        let Some((display, _server)) = display() else {
            missing("an X display (DISPLAY, or Xvfb: apt-get install xvfb)");
            return None;
        };
        let o = Command::new(env!("CARGO_BIN_EXE_rainbough"))
            .arg("view")
            .args(args)
            .current_dir(dir)
            .env("DISPLAY", display)
            .output()
            .expect("the binary runs");
        let e = stderr(&o);
        if o.status.code() == Some(2) && e.contains("no Vulkan adapter") {
            missing("a Vulkan adapter (apt-get install mesa-vulkan-drivers)");
            return None;
        }
        assert!(o.status.success(), "view failed: {e}");
        assert!(!e.contains("panicked"), "{e}");
        Some(o)
    }

    #[test]
    fn without_a_display_the_viewer_says_so() {
        let o = Command::new(env!("CARGO_BIN_EXE_rainbough"))
            .args(["view", "--builtin", "single-leaf"])
            .env_remove("DISPLAY")
            .output()
            .expect("the binary runs");
        refused(&o, &["DISPLAY is not set", "Xvfb"]);
    }

    #[test]
    fn without_a_vulkan_driver_the_viewer_says_so() {
        let Some((display, _server)) = display() else {
            missing("an X display (DISPLAY, or Xvfb: apt-get install xvfb)");
            return;
        };
        // The Vulkan loader finds no driver where these point.
        let o = Command::new(env!("CARGO_BIN_EXE_rainbough"))
            .args(["view", "--builtin", "single-leaf"])
            .env("DISPLAY", display)
            .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
            .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
            .output()
            .expect("the binary runs");
        refused(&o, &["no Vulkan adapter", "mesa-vulkan-drivers"]);
    }

    fn load(path: &Path) -> RgbImage {
        image::open(path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .to_rgb8()
    }

    /// Mean largest-channel difference of two pictures, of 255, and the
    /// share of pixels that differ by more than `far`.
    fn difference(a: &RgbImage, b: &RgbImage, far: u8) -> (f64, f64) {
        assert_eq!(a.dimensions(), b.dimensions());
        let (mut sum, mut count) = (0u64, 0usize);
        for (p, q) in a.pixels().zip(b.pixels()) {
            let d = (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap();
            sum += u64::from(d);
            count += usize::from(d > far);
        }
        let n = a.pixels().len() as f64;
        (sum as f64 / n, count as f64 / n)
    }

    /// Standard deviation of the pictures' grey levels: a blank picture
    /// has none.
    fn spread(img: &RgbImage) -> f64 {
        let grey: Vec<f64> = img
            .pixels()
            .map(|p| (f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2])) / 3.0)
            .collect();
        let mean = grey.iter().sum::<f64>() / grey.len() as f64;
        (grey.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / grey.len() as f64).sqrt()
    }

    #[test]
    fn screenshots_change_when_the_camera_turns_and_when_rain_and_wind_change() {
        let dir = temp_dir("view-shots");
        std::fs::write(
            dir.join("s.txt"),
            "# a turn, then a downpour in a side wind\nwait 0.3\nscreenshot a.png\n\
             orbit 40 10\nscreenshot b.png\nrain 200\nwind 4 0 0\nwait 1\nscreenshot c.png\nquit\n",
        )
        .unwrap();
        let Some(o) = view(
            &["--script", "s.txt", "--width", "320", "--height", "240"],
            &dir,
        ) else {
            return;
        };
        let e = stderr(&o);
        assert!(e.contains("frames drawn"), "{e}");
        let [a, b, c] = ["a.png", "b.png", "c.png"].map(|n| load(&dir.join(n)));
        for img in [&a, &b, &c] {
            assert_eq!(img.dimensions(), (320, 240));
            assert!(spread(img) > 5.0, "a blank picture");
        }
        let (turn, _) = difference(&a, &b, 16);
        let (weather, _) = difference(&b, &c, 16);
        eprintln!("mean difference: after the orbit {turn:.2}, after rain and wind {weather:.2}");
        assert!(turn > 3.0, "the orbit did not change the picture: {turn}");
        assert!(
            weather > 1.0,
            "rain and wind did not change the picture: {weather}"
        );
    }

    #[test]
    fn a_recording_makes_frames_and_a_video() {
        if !common::have("ffmpeg") {
            return;
        }
        let dir = temp_dir("view-record");
        std::fs::write(dir.join("s.txt"), "record\nwait 0.5\nrecord\nquit\n").unwrap();
        let args = [
            "--script",
            "s.txt",
            "--no-panel",
            "--out",
            "rec",
            "--width",
            "160",
            "--height",
            "120",
        ];
        let Some(_) = view(&args, &dir) else {
            return;
        };
        let first = load(&dir.join("rec/frames/frame_00000.png"));
        assert_eq!(first.dimensions(), (160, 120));
        let mp4 = std::fs::metadata(dir.join("rec/rain.mp4")).unwrap();
        assert!(mp4.len() > 0);
    }

    #[test]
    fn a_poked_leaf_rings_down() {
        let dir = temp_dir("view-poke");
        // Paused at the start so no drop falls before the rain stops.
        std::fs::write(
            dir.join("s.txt"),
            "rain 0\nplay\nwait 0.2\npoke 2 0 0 2e-4\nwait 2.5\nquit\n",
        )
        .unwrap();
        let args = [
            "--script",
            "s.txt",
            "--paused",
            "--no-panel",
            "--tip-csv",
            "tip.csv",
            "--width",
            "320",
            "--height",
            "240",
        ];
        let Some(_) = view(&args, &dir) else {
            return;
        };
        let csv = std::fs::read_to_string(dir.join("tip.csv")).unwrap();
        let rows: Vec<(f64, f64)> = csv
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                assert_eq!(f[1], "2", "{l}");
                (f[0].parse().unwrap(), f[2].parse().unwrap())
            })
            .collect();
        assert!(rows.len() > 60, "{} frames recorded", rows.len());
        let (t0, t1) = (rows[0].0, rows.last().unwrap().0);
        let peak = rows.iter().map(|r| r.1).fold(0.0, f64::max);
        let late = rows
            .iter()
            .filter(|r| r.0 > t1 - 0.5)
            .map(|r| r.1)
            .fold(0.0, f64::max);
        eprintln!(
            "tip displacement: peak {:.3} mm, largest in the last 0.5 s {:.4} mm ({t0:.2} to {t1:.2} s)",
            peak * 1e3,
            late * 1e3
        );
        // 2e-4 N s moves the leaf's tip millimetres; the petiole's damping
        // takes most of it away within two seconds.
        assert!(peak > 5e-4, "the poke hardly moved the tip: {peak} m");
        assert!(late < 0.1 * peak, "no ring-down: {late} m of {peak} m");
    }

    #[test]
    fn the_paused_picture_is_the_gpu_previews_picture_of_the_same_frame() {
        let dir = temp_dir("view-paused");
        // The first picture straight from the start; the second after a
        // downpour in a wind and a restart, which must bring back the
        // scene's world to the bit.
        std::fs::write(
            dir.join("s.txt"),
            "step 15\nscreenshot v.png\nrain 300\nwind 5 0 0\nstep 10\nrestart\n\
             step 15\nscreenshot w.png\nquit\n",
        )
        .unwrap();
        let args = [
            "--script",
            "s.txt",
            "--paused",
            "--no-panel",
            "--width",
            "320",
            "--height",
            "240",
        ];
        let Some(_) = view(&args, &dir) else {
            return;
        };
        let run = common::rainbough_in(
            &[
                "run",
                "--render",
                "gpu",
                "--duration",
                "0.5",
                "--width",
                "320",
                "--height",
                "240",
                "--out",
                "run",
                "--quiet",
                "--no-video",
            ],
            &dir,
        );
        assert!(run.status.success(), "{}", stderr(&run));
        let g = load(&dir.join("run/frames/frame_00015.png"));
        for name in ["v.png", "w.png"] {
            let v = load(&dir.join(name));
            let (mean, far) = difference(&v, &g, 8);
            eprintln!(
                "{name} vs the GPU preview at frame 15: mean difference {mean:.4} of 255, {:.4} % of pixels off by more than 8",
                far * 100.0
            );
            // The same renderer draws both from the same state: they agree
            // to the last bit but for the GPU's freedom in rounding, a
            // level or so on a few pixels.
            assert!(mean < 0.05, "{name}: mean difference {mean}");
            assert!(far < 1e-3, "{name}: {} % of pixels differ", far * 100.0);
        }
    }
}
