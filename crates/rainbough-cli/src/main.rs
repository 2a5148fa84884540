//! The `rainbough` command: parses arguments into typed configurations and
//! calls the library. Nothing physical is computed here.
//!
//! Exit codes: 0 success, 1 the simulation failed (for example it became
//! unstable), 2 bad input (arguments, parameters, files).

use std::process::ExitCode;

use anyhow::Context;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand, ValueEnum};
use rainbough::bench::rod::{CantileverConfig, CantileverMode, CantileverResult, run_cantilever};
use rainbough::rod::{DampingModel, Integrator, RodError};

/// Rain on tree branches: a physically based simulator of branches,
/// petioles, leaves and the water on them.
#[derive(Parser, Debug)]
#[command(name = "rainbough", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a benchmark with a known answer and print what it measured.
    #[command(subcommand)]
    Bench(BenchCommand),
}

#[derive(Subcommand, Debug)]
enum BenchCommand {
    /// A cantilever rod against Euler-Bernoulli beam theory (L = 0.30 m,
    /// r = 2.5 mm, E = 1 GPa, Poisson ratio 0.5, 900 kg/m^3, clamped at x = 0).
    Rod(RodBench),
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct RodBench {
    /// What to measure: static sag under gravity, static deflection under a
    /// tip force, first natural frequency, or static twist under a tip torque.
    #[arg(long, value_enum, default_value_t = ModeArg::Sag)]
    mode: ModeArg,
    /// Number of prisms along the rod (rings = elements + 1).
    #[arg(long, default_value_t = 50)]
    elements: usize,
    /// Simulated time in seconds [default: 2 for static modes, 1 for freq].
    #[arg(long)]
    time: Option<f64>,
    /// Time step in seconds; explicit integrators substep below their
    /// stability limit [default: backward-euler 5e-3 static, 2e-4 freq;
    /// explicit 1e-3].
    #[arg(long)]
    dt: Option<f64>,
    /// Time integrator.
    #[arg(long, default_value = "backward-euler", value_parser = integrator_parser())]
    integrator: Integrator,
    /// Damping ratio of the first mode [default: 0.5 for static modes, 0 for freq].
    #[arg(long)]
    damping: Option<f64>,
    /// How damping acts.
    #[arg(long, value_enum, default_value_t = DampingArg::Mass)]
    damping_model: DampingArg,
    /// Take each explicit step as given, without substepping below the
    /// stability limit (to find the largest stable step).
    #[arg(long)]
    no_substep: bool,
    /// Back spring ratio (0: off, as in a real beam).
    #[arg(long, default_value_t = 0.0)]
    back_springs: f64,
    /// Print one JSON object as the last line.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ModeArg {
    Sag,
    TipLoad,
    Freq,
    Twist,
}

/// Integrator names come from the library, so they cannot drift.
fn integrator_parser() -> impl TypedValueParser<Value = Integrator> {
    PossibleValuesParser::new(Integrator::ALL.map(Integrator::name))
        .map(|name: String| Integrator::from_name(&name).expect("a listed name"))
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum DampingArg {
    AlongSprings,
    Mass,
}

/// A failure and its exit code.
struct Failure {
    code: u8,
    error: anyhow::Error,
}

impl From<anyhow::Error> for Failure {
    fn from(error: anyhow::Error) -> Self {
        // Bad input anywhere in the chain means exit code 2.
        let bad_input = error.chain().any(|e| {
            matches!(
                e.downcast_ref::<RodError>(),
                Some(
                    RodError::InvalidParameter { .. }
                        | RodError::Skeleton(_)
                        | RodError::NoSuch { .. }
                )
            )
        });
        Self {
            code: if bad_input { 2 } else { 1 },
            error,
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {:#}", f.error);
            ExitCode::from(f.code)
        }
    }
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Bench(BenchCommand::Rod(args)) => bench_rod(&args),
    }
}

fn bench_rod(args: &RodBench) -> Result<(), Failure> {
    let mode = match args.mode {
        ModeArg::Sag => CantileverMode::Sag,
        ModeArg::TipLoad => CantileverMode::TipLoad,
        ModeArg::Freq => CantileverMode::Freq,
        ModeArg::Twist => CantileverMode::Twist,
    };
    let integrator = args.integrator;
    let mut cfg = CantileverConfig::new(mode, args.elements, integrator);
    if let Some(t) = args.time {
        cfg.sim_time = t;
    }
    if let Some(dt) = args.dt {
        cfg.dt = dt;
    }
    if let Some(z) = args.damping {
        cfg.material.damping_ratio = z;
    }
    cfg.material.damping_model = match args.damping_model {
        DampingArg::AlongSprings => DampingModel::AlongSprings,
        DampingArg::Mass => DampingModel::Mass,
    };
    cfg.back_spring_ratio = args.back_springs;
    cfg.auto_substep = !args.no_substep;
    let result = run_cantilever(&cfg)
        .map_err(anyhow::Error::from)
        .with_context(|| {
            format!(
                "cantilever benchmark ({} mode, {} elements)",
                mode.name(),
                args.elements
            )
        })?;
    print_rod_result(&result, args.json);
    Ok(())
}

fn print_rod_result(r: &CantileverResult, json: bool) {
    let (label, unit, key) = match r.mode.as_str() {
        "freq" => ("first natural frequency", "Hz", "f1_hz"),
        "twist" => ("tip twist", "rad", "twist_rad"),
        _ => ("tip deflection", "m", "tip_deflection_m"),
    };
    println!(
        "cantilever {} with {} elements, {}",
        r.mode, r.elements, r.integrator
    );
    println!("  {label:<24} {:.6e} {unit}", r.value);
    println!("  {:<24} {:.6e} {unit}", "Euler-Bernoulli", r.reference);
    println!("  {:<24} {:+.4} %", "relative error", r.rel_error * 100.0);
    println!(
        "  {:<24} {:.3e} s (substep {:.3e} s)",
        "time step", r.dt, r.substep_dt
    );
    println!(
        "  {:<24} {:.3} s simulated in {:.3} s",
        "time", r.sim_time, r.wall_s
    );
    println!(
        "  {:<24} {:.4} s per simulated s",
        "speed", r.wall_per_sim_s
    );
    if json {
        let mut obj = serde_json::json!({
            "mode": r.mode,
            "integrator": r.integrator,
            "elements": r.elements,
            "dt": r.dt,
            "substep_dt": r.substep_dt,
            "sim_time": r.sim_time,
            "wall_s": r.wall_s,
            "wall_per_sim_s": r.wall_per_sim_s,
            "reference": r.reference,
            "rel_error": r.rel_error,
            "final_tip_speed_m_s": r.final_tip_speed,
        });
        obj[key] = serde_json::json!(r.value);
        println!("{obj}");
    }
}
