//! The viewer's scripts (`--script FILE`): one command a line, run in
//! order with the window open, for tests and demos. Blank lines and `#`
//! comments are skipped. The whole file is read and checked before the
//! window opens; an error names the file and the line.

use std::path::{Path, PathBuf};

use glam::DVec3;

/// A script's command.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// `wait SECONDS`: until the simulation is this much further on.
    Wait(f64),
    /// `orbit YAW_DEG PITCH_DEG`: turn the camera about its target.
    Orbit(f64, f64),
    /// `zoom FACTOR`: move the camera this many times closer.
    Zoom(f64),
    /// `rain MM_PER_H`: hold the rain at this rate.
    Rain(f64),
    /// `wind X Y Z`: the mean wind, m/s.
    Wind(DVec3),
    /// `poke LEAF IX IY IZ`: an impulse (N s) to a leaf, which is selected.
    Poke(usize, DVec3),
    /// `select LEAF`: select a leaf (its tip displacement is recorded).
    Select(usize),
    /// `pause`.
    Pause,
    /// `play`.
    Play,
    /// `step FRAMES`: while paused, advance this many frames and wait for
    /// them.
    Step(u64),
    /// `record`: start recording the frames drawn into the output folder,
    /// or stop and make rain.mp4 from them.
    Record,
    /// `restart`: a fresh world from the scene and the seed, and wait for
    /// it.
    Restart,
    /// `screenshot PATH`: a PNG of the window's picture of the scene.
    Screenshot(PathBuf),
    /// `quit`.
    Quit,
}

/// A command and its line number (from 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    pub number: usize,
    pub command: Command,
}

/// The commands a script may use, for messages.
const COMMANDS: &str = "wait, orbit, zoom, rain, wind, poke, select, pause, play, step, record, restart, screenshot, quit";

/// Most rain a script may ask for, mm/h (the scene's own limit).
const MAX_RAIN_MM_H: f64 = 1000.0;
/// Fastest wind a script may ask for, m/s (the scene's own limit).
const MAX_WIND: f64 = 100.0;

/// Reads and checks the script at `path`; `leaves` is the number of
/// leaves of the scene (the range of `poke` and `select`). Relative
/// screenshot paths are kept relative to the working directory.
pub fn load(path: &Path, leaves: usize) -> Result<Vec<Line>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the script {}: {e}", path.display()))?;
    parse(&text, leaves).map_err(|(n, e)| format!("{}:{n}: {e}", path.display()))
}

/// The commands of a script's text; an error gives its line number.
pub fn parse(text: &str, leaves: usize) -> Result<Vec<Line>, (usize, String)> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let command = command(line, leaves).map_err(|e| (i + 1, e))?;
        out.push(Line {
            number: i + 1,
            command,
        });
    }
    Ok(out)
}

fn command(line: &str, leaves: usize) -> Result<Command, String> {
    let mut words = line.split_whitespace();
    let name = words.next().unwrap_or("");
    let args: Vec<&str> = words.collect();
    let count = |n: usize, usage: &str| {
        if args.len() == n {
            Ok(())
        } else {
            Err(format!(
                "`{line}`: expected `{usage}` ({n} value{})",
                if n == 1 { "" } else { "s" }
            ))
        }
    };
    let number = |k: usize, what: &str| -> Result<f64, String> {
        let v: f64 = args[k]
            .parse()
            .map_err(|_| format!("`{line}`: {what} `{}` is not a number", args[k]))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("`{line}`: {what} must be finite"))
        }
    };
    let leaf = |k: usize| -> Result<usize, String> {
        let v: usize = args[k]
            .parse()
            .map_err(|_| format!("`{line}`: leaf `{}` is not a leaf number", args[k]))?;
        if v < leaves {
            Ok(v)
        } else {
            Err(format!(
                "`{line}`: no leaf {v}; the scene has {leaves} leaves (0 to {})",
                leaves.saturating_sub(1)
            ))
        }
    };
    Ok(match name {
        "wait" => {
            count(1, "wait SECONDS")?;
            let s = number(0, "the time")?;
            if s < 0.0 {
                return Err(format!("`{line}`: the time must be >= 0 s"));
            }
            Command::Wait(s)
        }
        "orbit" => {
            count(2, "orbit YAW_DEG PITCH_DEG")?;
            Command::Orbit(number(0, "the yaw")?, number(1, "the pitch")?)
        }
        "zoom" => {
            count(1, "zoom FACTOR")?;
            let f = number(0, "the factor")?;
            if f <= 0.0 {
                return Err(format!("`{line}`: the factor must be > 0"));
            }
            Command::Zoom(f)
        }
        "rain" => {
            count(1, "rain MM_PER_H")?;
            let r = number(0, "the rate")?;
            if !(0.0..=MAX_RAIN_MM_H).contains(&r) {
                return Err(format!(
                    "`{line}`: the rate must be 0 to {MAX_RAIN_MM_H} mm/h"
                ));
            }
            Command::Rain(r)
        }
        "wind" => {
            count(3, "wind X Y Z")?;
            let w = DVec3::new(number(0, "x")?, number(1, "y")?, number(2, "z")?);
            if w.abs().max_element() > MAX_WIND {
                return Err(format!(
                    "`{line}`: each speed must be at most {MAX_WIND} m/s"
                ));
            }
            Command::Wind(w)
        }
        "poke" => {
            count(4, "poke LEAF IX IY IZ")?;
            let l = leaf(0)?;
            let j = DVec3::new(number(1, "ix")?, number(2, "iy")?, number(3, "iz")?);
            Command::Poke(l, j)
        }
        "select" => {
            count(1, "select LEAF")?;
            Command::Select(leaf(0)?)
        }
        "pause" => {
            count(0, "pause")?;
            Command::Pause
        }
        "play" => {
            count(0, "play")?;
            Command::Play
        }
        "step" => {
            count(1, "step FRAMES")?;
            let n: u64 = args[0]
                .parse()
                .map_err(|_| format!("`{line}`: `{}` is not a number of frames", args[0]))?;
            Command::Step(n)
        }
        "record" => {
            count(0, "record")?;
            Command::Record
        }
        "restart" => {
            count(0, "restart")?;
            Command::Restart
        }
        "screenshot" => {
            if args.is_empty() {
                return Err(format!("`{line}`: expected `screenshot PATH`"));
            }
            // The rest of the line, so a path may hold spaces.
            let path = line["screenshot".len()..].trim();
            Command::Screenshot(PathBuf::from(path))
        }
        "quit" => {
            count(0, "quit")?;
            Command::Quit
        }
        other => {
            return Err(format!(
                "unknown command `{other}`; expected one of {COMMANDS}"
            ));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_are_read_with_their_lines() {
        let text = "# a demo\nwait 0.5\n\norbit 30 -10  # turn\npoke 2 0 0 1e-4\nscreenshot a b.png\nquit\n";
        let lines = parse(text, 3).unwrap();
        assert_eq!(lines.len(), 5);
        assert_eq!(lines[0].number, 2);
        assert_eq!(lines[1].command, Command::Orbit(30.0, -10.0));
        assert_eq!(
            lines[2].command,
            Command::Poke(2, DVec3::new(0.0, 0.0, 1e-4))
        );
        assert_eq!(
            lines[3].command,
            Command::Screenshot(PathBuf::from("a b.png"))
        );
    }

    #[test]
    fn errors_name_the_line() {
        let (n, e) = parse("wait 1\njump 3\n", 3).unwrap_err();
        assert_eq!(n, 2);
        assert!(e.contains("unknown command `jump`"), "{e}");
        let (n, e) = parse("\n\npoke 7 0 0 1\n", 3).unwrap_err();
        assert_eq!(n, 3);
        assert!(e.contains("no leaf 7"), "{e}");
        assert!(parse("zoom 0", 1).is_err());
        assert!(parse("rain -1", 1).is_err());
        assert!(parse("wind 1 2", 1).is_err());
        assert!(parse("wait nan", 1).is_err());
    }
}
