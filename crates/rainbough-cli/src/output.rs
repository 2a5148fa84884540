//! What the command writes: lines and JSON on stdout, progress bars on
//! stderr.

use std::io::IsTerminal as _;

use indicatif::{ProgressBar, ProgressStyle};

/// Prints a line to stdout; a closed pipe (`| head`) ends the program
/// quietly instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut stdout = std::io::stdout().lock();
        if let Err(e) = writeln!(stdout, $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            eprintln!("error: cannot write to stdout: {e}");
            std::process::exit(1);
        }
    }};
}

/// Prints `value` as one line of JSON (keys in sorted order), through its
/// `Serialize`.
pub fn json(value: &impl serde::Serialize) {
    let v = serde_json::to_value(value).expect("results serialise");
    out!("{v}");
}

/// A progress bar of `len` steps on stderr with an indicatif `template`;
/// hidden with `--quiet` and when stderr is not a terminal.
pub fn progress_bar(len: u64, template: &str, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    bar.set_style(ProgressStyle::with_template(template).expect("a valid template"));
    bar
}

/// A progress bar over `seconds` of simulated time, counted in ms: move it
/// with [`set_simulated`].
pub fn simulated_bar(seconds: f64, what: &str) -> ProgressBar {
    let bar = progress_bar(
        (seconds * 1000.0).round() as u64,
        "{msg} [{bar:30}] {pos}/{len} ms simulated, {elapsed} (eta {eta})",
        false,
    );
    bar.set_style(bar.style().progress_chars("=> "));
    bar.set_message(what.to_string());
    bar
}

/// Moves a [`simulated_bar`] to simulated time `t`, s.
pub fn set_simulated(bar: &ProgressBar, t: f64) {
    bar.set_position((t * 1000.0).round() as u64);
}

/// A byte count for people: kB, MB, GB (powers of 1000).
pub fn bytes(n: u64) -> String {
    let n = n as f64;
    match n {
        n if n >= 1e9 => format!("{:.1} GB", n / 1e9),
        n if n >= 1e6 => format!("{:.1} MB", n / 1e6),
        n => format!("{:.0} kB", n / 1e3),
    }
}
