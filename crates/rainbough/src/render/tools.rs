//! The outside programs rendering uses: POV-Ray 3.7 (`povray`, Debian
//! package `povray`) and `ffmpeg` (Debian package `ffmpeg`). Each runs
//! without a shell, with its arguments as given; a missing program is a
//! clear error that says how to install it.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::pov::Quality;

/// Errors of the outside tools.
#[derive(Debug, thiserror::Error)]
pub enum ToolError {
    /// The program is not installed.
    #[error("{program} is not installed (on Debian or Ubuntu: apt-get install {package})")]
    Missing {
        /// Program.
        program: &'static str,
        /// Package that has it.
        package: &'static str,
    },
    /// It ran and failed.
    #[error("{program} failed on {input}: {status}\n{log}")]
    Failed {
        /// Program.
        program: &'static str,
        /// What it worked on.
        input: String,
        /// Exit status.
        status: String,
        /// The tail of what it printed.
        log: String,
    },
    /// A file could not be moved into place.
    #[error("cannot write {path}: {reason}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        reason: std::io::Error,
    },
}

/// Whether `program` can be run (`program --version` or `-version`).
#[must_use]
pub fn available(program: &str) -> bool {
    ["--version", "-version"].iter().any(|flag| {
        Command::new(program)
            .arg(flag)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok()
    })
}

fn tail(bytes: &[u8], lines: usize) -> String {
    let text = String::from_utf8_lossy(bytes);
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}

/// What POV-Ray said about a scene that rendered: its warnings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PovrayReport {
    /// Lines of its output that warn about the scene.
    pub warnings: Vec<String>,
}

/// Renders `scene` (a `.pov` file) to `png` with POV-Ray at the given size
/// and quality. POV-Ray reads and writes only below its working folder, so
/// it runs in the scene's folder and its image is moved into place.
pub fn povray(
    scene: &Path,
    png: &Path,
    width: u32,
    height: u32,
    quality: Quality,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<PovrayReport, ToolError> {
    let dir = scene.parent().unwrap_or(Path::new("."));
    let name = scene
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = name.trim_end_matches(".pov");
    let tmp = format!(".{stem}.render.png");
    let mut args = vec![
        format!("+I{name}"),
        format!("+O{tmp}"),
        format!("+W{width}"),
        format!("+H{height}"),
        "+FN".into(),
        "-D".into(),
        "-P".into(),
        "-V".into(),
        "+GA".into(),
    ];
    match quality {
        // +Q8: reflection, refraction and transparency (the outline of
        // a leaf is its texture's alpha), which lower levels skip.
        Quality::Draft => args.extend(["+Q8".into(), "-A".into()]),
        Quality::Final => args.extend([
            "+Q9".into(),
            "+A0.3".into(),
            "Declare=Photons=1".into(),
            "Declare=Final=1".into(),
        ]),
    }
    let out =
        run_stoppable(Command::new("povray").args(&args).current_dir(dir), stop).map_err(|e| {
            match e.kind() {
                std::io::ErrorKind::NotFound => ToolError::Missing {
                    program: "povray",
                    package: "povray",
                },
                _ => ToolError::Failed {
                    program: "povray",
                    input: scene.display().to_string(),
                    status: e.to_string(),
                    log: String::new(),
                },
            }
        })?;
    let produced = dir.join(&tmp);
    if !out.status.success() || !produced.exists() {
        let mut log = tail(&out.stderr, 20);
        if log.is_empty() {
            log = tail(&out.stdout, 20);
        }
        return Err(ToolError::Failed {
            program: "povray",
            input: scene.display().to_string(),
            status: out.status.to_string(),
            log,
        });
    }
    if let Some(parent) = png.parent() {
        std::fs::create_dir_all(parent).map_err(|reason| ToolError::Io {
            path: parent.display().to_string(),
            reason,
        })?;
    }
    move_file(&produced, png)?;
    let text = String::from_utf8_lossy(&out.stderr);
    let warnings = text
        .lines()
        // POV-Ray 3.7 calls the leaves' back-side illumination (their
        // translucency) experimental each time: a notice, not a problem
        // of the scene.
        .filter(|l| l.contains("Warning:") && !l.contains("experimental feature"))
        .map(str::to_string)
        .collect();
    Ok(PovrayReport { warnings })
}

/// Runs `command` to its end, capturing its output, like
/// [`Command::output`]; kills it when `stop()` turns true (checked every
/// 50 ms).
fn run_stoppable(
    command: &mut Command,
    stop: &(dyn Fn() -> bool + Sync),
) -> std::io::Result<std::process::Output> {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    // Drain both pipes beside the wait, so a chatty child cannot block.
    let drain = |pipe: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            if let Some(mut p) = pipe {
                let _ = p.read_to_end(&mut buf);
            }
            buf
        })
    };
    let out = drain(
        child
            .stdout
            .take()
            .map(|p| Box::new(p) as Box<dyn Read + Send>),
    );
    let err = drain(
        child
            .stderr
            .take()
            .map(|p| Box::new(p) as Box<dyn Read + Send>),
    );
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if stop() {
            let _ = child.kill();
            break child.wait()?;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    Ok(std::process::Output {
        status,
        stdout: out.join().unwrap_or_default(),
        stderr: err.join().unwrap_or_default(),
    })
}

fn move_file(from: &Path, to: &Path) -> Result<(), ToolError> {
    if std::fs::rename(from, to).is_ok() {
        return Ok(());
    }
    // Another file system: copy to a temporary name beside it, then rename.
    let mut tmp = PathBuf::from(to);
    tmp.set_extension("part");
    std::fs::copy(from, &tmp)
        .and_then(|_| std::fs::rename(&tmp, to))
        .and_then(|()| std::fs::remove_file(from))
        .map_err(|reason| ToolError::Io {
            path: to.display().to_string(),
            reason,
        })
}

fn ffmpeg(args: &[String], input: &str) -> Result<(), ToolError> {
    let out = Command::new("ffmpeg")
        .args(args)
        .output()
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => ToolError::Missing {
                program: "ffmpeg",
                package: "ffmpeg",
            },
            _ => ToolError::Failed {
                program: "ffmpeg",
                input: input.to_string(),
                status: e.to_string(),
                log: String::new(),
            },
        })?;
    if !out.status.success() {
        return Err(ToolError::Failed {
            program: "ffmpeg",
            input: input.to_string(),
            status: out.status.to_string(),
            log: tail(&out.stderr, 20),
        });
    }
    Ok(())
}

/// Makes `out_dir/rain.mp4` (H.264, yuv420p) and `out_dir/rain.gif` from
/// `frames/frame_NNNNN.png` starting at frame `first`, at `fps` frames
/// per second. Each is written under a temporary name and renamed.
pub fn video(out_dir: &Path, first: u64, fps: f64) -> Result<Vec<PathBuf>, ToolError> {
    let pattern = out_dir.join("frames").join("frame_%05d.png");
    let pattern = pattern.display().to_string();
    let mut made = Vec::new();
    let mp4 = out_dir.join("rain.mp4");
    // Several render shards may make the video at once: each its own
    // temporary file.
    let tmp = out_dir.join(format!(".rain.{}.tmp.mp4", std::process::id()));
    let common = |extra: &[&str], to: &Path| -> Vec<String> {
        let mut a: Vec<String> = ["-y", "-loglevel", "error", "-framerate"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        a.push(format!("{fps}"));
        a.extend([
            "-start_number".into(),
            first.to_string(),
            "-i".into(),
            pattern.clone(),
        ]);
        a.extend(extra.iter().map(|s| s.to_string()));
        a.push(to.display().to_string());
        a
    };
    ffmpeg(
        &common(
            &[
                "-c:v",
                "libx264",
                "-pix_fmt",
                "yuv420p",
                "-vf",
                "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            ],
            &tmp,
        ),
        &pattern,
    )?;
    move_file(&tmp, &mp4)?;
    made.push(mp4);
    let gif = out_dir.join("rain.gif");
    let tmp = out_dir.join(format!(".rain.{}.tmp.gif", std::process::id()));
    ffmpeg(
        &common(
            &[
                "-vf",
                "fps=15,scale=400:-2:flags=lanczos,split[a][b];[a]palettegen[p];[b][p]paletteuse",
            ],
            &tmp,
        ),
        &pattern,
    )?;
    move_file(&tmp, &gif)?;
    made.push(gif);
    Ok(made)
}

/// Rasterises an SVG into a PNG with ffmpeg's SVG decoder (librsvg), under
/// a temporary name, then renamed.
pub fn svg_to_png(svg: &Path, png: &Path) -> Result<(), ToolError> {
    let mut tmp = PathBuf::from(png);
    tmp.set_file_name(format!(
        ".{}.tmp.png",
        png.file_stem()
            .map(|s| s.to_string_lossy())
            .unwrap_or_default()
    ));
    let args: Vec<String> = vec![
        "-y".into(),
        "-loglevel".into(),
        "error".into(),
        "-i".into(),
        svg.display().to_string(),
        tmp.display().to_string(),
    ];
    ffmpeg(&args, &svg.display().to_string())?;
    move_file(&tmp, png)
}
