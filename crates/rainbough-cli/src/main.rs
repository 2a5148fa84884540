//! The `rainbough` command: parses arguments into typed configurations and
//! calls the library. Nothing physical is computed here.
//!
//! Layout: [`args`] holds the clap types and their conversions into the
//! library's configurations, `commands/` one file per subcommand (or
//! family), [`output`] stdout, JSON and progress bars, `viewer/` the
//! window of `rainbough view` (feature `viewer`).
//!
//! Exit codes: 0 success, 1 the simulation failed (for example it became
//! unstable), 2 bad input (arguments, parameters, files), 130 stopped by
//! Ctrl-C or SIGTERM (what was simulated is written; `resume` goes on).

#[macro_use]
mod output;
mod args;
mod commands;
#[cfg(feature = "viewer")]
mod viewer;

use std::process::ExitCode;

use args::{BenchCommand, Cli, Command};
use clap::Parser;
use rainbough::error::ErrorClass;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            if error.is::<commands::run::Interrupted>() {
                eprintln!("{error}");
            } else {
                eprintln!("error: {error:#}");
            }
            ExitCode::from(exit_code(&error))
        }
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(args) => commands::run::run(&args),
        Command::Validate(args) => commands::validate::validate(&args),
        Command::Init(args) => commands::init::init(&args),
        Command::Render(args) => commands::render::render(&args),
        Command::Resume(args) => commands::run::resume(&args),
        Command::View(args) => commands::view::view(&args),
        Command::Scenes(args) => commands::scenes::scenes(&args),
        Command::Bench(bench) => match bench {
            BenchCommand::Rod(args) => commands::bench::rod::rod(&args),
            BenchCommand::TerminalVelocity(args) => commands::bench::rain::terminal(&args),
            BenchCommand::Rain(args) => commands::bench::rain::rain(&args),
            BenchCommand::Table1(args) => commands::bench::speed::table1(&args),
            BenchCommand::Tree(args) => commands::bench::speed::tree(&args),
        },
    }
}

/// Bad input found by the command line itself (an existing file, a flag
/// out of range).
#[derive(Debug)]
struct BadInput(String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// An error that exits with code 2.
fn bad_input(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(BadInput(message.into()))
}

/// 2 if anything in the chain is bad input (the command line's own, or
/// what the library classes so), else 1.
fn exit_code(error: &anyhow::Error) -> u8 {
    if error.is::<commands::run::Interrupted>() {
        return commands::run::INTERRUPTED_EXIT;
    }
    if error.chain().any(|e| e.is::<BadInput>()) {
        return ErrorClass::BadInput.exit_code();
    }
    ErrorClass::of_chain(error.chain()).exit_code()
}
