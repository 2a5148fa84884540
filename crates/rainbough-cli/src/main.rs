//! The `rainbough` command: parses arguments into typed configurations and
//! calls the library. Nothing physical is computed here.
//!
//! Exit codes: 0 success, 1 the simulation failed (for example it became
//! unstable), 2 bad input (arguments, parameters, files).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand, ValueEnum};
use rainbough::bench::rain::{rain_scaling, terminal_velocity};
use rainbough::bench::rod::{CantileverConfig, CantileverMode, CantileverResult, run_cantilever};
use rainbough::bench::speed::{
    DENSITY_DEFINITION, FrameRateOptions, TABLE1_PAPER_FPS, frame_rate, peak_memory_bytes,
    table1_cell, tree_scene,
};
use rainbough::mesh::{MeshImport, Unit, UpAxis};
use rainbough::render::pov::Quality;
use rainbough::rod::{DampingModel, Integrator, RodError};
use rainbough::run::{RunError, RunOptions};
use rainbough::scene::{BranchSource, MeshBranch, STARTER, Scene, SceneError, builtin};
use rainbough::world::{World, WorldError};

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
    /// Simulate a scene and write its frames and summary (without a scene,
    /// the built-in default scene).
    Run(RunArgs),
    /// Check a scene and print what it builds (rods, rings, nodes, springs,
    /// leaves, mesh vertices and facets, grid sizes, memory).
    Validate(ValidateArgs),
    /// Render the POV-Ray scenes of a run into frames/ (resuming where an
    /// earlier render stopped) and make rain.mp4 and rain.gif.
    Render(RenderArgs),
    /// Write a commented starter scene.
    Init(InitArgs),
    /// List the built-in scenes.
    Scenes,
    /// Run a benchmark with a known answer and print what it measured.
    #[command(subcommand)]
    Bench(BenchCommand),
}

/// Which scene: a file, a built-in, or a bare mesh.
#[derive(Args, Debug)]
struct SceneArgs {
    /// Scene file (TOML).
    scene: Option<PathBuf>,
    /// A built-in scene (see `rainbough scenes`).
    #[arg(long, conflicts_with_all = ["scene", "mesh"])]
    builtin: Option<String>,
    /// A bare branch mesh (OBJ), with default leaves and settings.
    #[arg(long, conflicts_with = "scene")]
    mesh: Option<PathBuf>,
    /// Up axis of --mesh.
    #[arg(long, value_enum, default_value_t = UpArg::Y, requires = "mesh")]
    up: UpArg,
    /// Length unit of --mesh.
    #[arg(long, value_enum, default_value_t = UnitArg::M, requires = "mesh")]
    unit: UnitArg,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum UpArg {
    Y,
    Z,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum UnitArg {
    M,
    Cm,
    Mm,
}

#[derive(Args, Debug)]
struct RunArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Output folder [default: the scene's output.dir, "out"].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Simulated time in seconds, overriding the scene.
    #[arg(long)]
    duration: Option<f64>,
    /// Seed, overriding the scene.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads for the collision queries [default: one per core].
    /// Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// How to turn the frames into pictures: the fast preview renderer
    /// (built in) draws each frame into frames/; gpu draws the same picture
    /// with wgpu on a Vulkan adapter (a build with the `gpu` feature);
    /// povray writes a POV-Ray scene per frame into pov/ and renders it
    /// into frames/; none draws nothing.
    #[arg(long, value_enum, default_value_t = RenderArg::Preview)]
    render: RenderArg,
    #[command(flatten)]
    pictures: PictureArgs,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum RenderArg {
    Preview,
    Gpu,
    Povray,
    None,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum QualityArg {
    Draft,
    Final,
}

/// How frames are rendered and turned into video.
#[derive(Args, Debug)]
struct PictureArgs {
    /// Image width in pixels [default: the scene's camera, 800].
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels [default: the scene's camera, 600].
    #[arg(long)]
    height: Option<u32>,
    /// POV-Ray quality: draft (no photons, no anti-aliasing) or final
    /// (photons for the drops' caustics, anti-aliasing).
    #[arg(long, value_enum, default_value_t = QualityArg::Draft)]
    quality: QualityArg,
    /// POV-Ray processes at once [default: one per core].
    #[arg(long)]
    jobs: Option<usize>,
    /// Do not make rain.mp4 and rain.gif from the frames.
    #[arg(long)]
    no_video: bool,
}

#[derive(Args, Debug)]
struct RenderArgs {
    /// The output folder of a run made with `--render povray` (its pov/).
    out: PathBuf,
    /// The renderer.
    #[arg(long, value_enum, default_value_t = EngineArg::Povray)]
    engine: EngineArg,
    /// Frames per second of the video [default: 30].
    #[arg(long, default_value_t = 30.0)]
    fps: f64,
    #[command(flatten)]
    pictures: PictureArgs,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum EngineArg {
    Povray,
}

#[derive(Args, Debug)]
struct ValidateArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Print one JSON object as the last line.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct InitArgs {
    /// Where to write it.
    #[arg(default_value = "scene.toml")]
    path: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    force: bool,
}

#[derive(Subcommand, Debug)]
enum BenchCommand {
    /// A cantilever rod against Euler-Bernoulli beam theory (L = 0.30 m,
    /// r = 2.5 mm, E = 1 GPa, Poisson ratio 0.5, 900 kg/m^3, clamped at x = 0).
    Rod(RodBench),
    /// A drop falling from rest in still air until its speed settles,
    /// against Gunn and Kinzer's (1949) terminal velocities.
    TerminalVelocity(TerminalBench),
    /// The cost of the rain stages (advance, collide, impact) with a given
    /// number of drops kept in the air over a scene.
    Rain(RainBench),
    /// The paper's Table 1: frames per second of the scenes table1-1 to
    /// table1-3 at leaf resolutions 128, 256, 512 and drop densities 20 and
    /// 200, next to the paper's figures (timed from simulated second 2 to 10).
    Table1(Table1Bench),
    /// A whole tree: frames per second, peak memory and where the time goes.
    Tree(TreeBench),
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum PresetArg {
    Paper,
    Physical,
}

impl PresetArg {
    fn preset(self) -> rainbough::scene::Preset {
        match self {
            Self::Paper => rainbough::scene::Preset::Paper,
            Self::Physical => rainbough::scene::Preset::Physical,
        }
    }
}

/// How long a frame-rate benchmark runs.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct WindowArgs {
    /// Simulated seconds run untimed first, so that water gathers.
    #[arg(long, default_value_t = 2.0)]
    warmup: f64,
    /// Simulated seconds timed.
    #[arg(long, default_value_t = 8.0)]
    seconds: f64,
    /// Rod integrator [default: the preset's].
    #[arg(long, value_parser = integrator_parser())]
    integrator: Option<Integrator>,
    /// Worker threads [default: one per core]. Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Print one JSON object as the last line.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct Table1Bench {
    /// Preset (the paper's scenes run under `paper`, the work the paper
    /// timed).
    #[arg(long, value_enum, default_value_t = PresetArg::Paper)]
    preset: PresetArg,
    /// Scenes to run, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "table1-1,table1-2,table1-3"
    )]
    scenes: Vec<String>,
    /// Leaf texture resolutions, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "128,256,512")]
    resolutions: Vec<usize>,
    /// Drop densities (drops spawned per simulated second over the
    /// scene's footprint), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "20,200")]
    densities: Vec<f64>,
    #[command(flatten)]
    window: WindowArgs,
}

#[derive(Args, Debug)]
struct TreeBench {
    /// Leaves on the tree.
    #[arg(long, default_value_t = 1000)]
    leaves: usize,
    /// Drop density (drops spawned per simulated second over the tree's
    /// footprint).
    #[arg(long, default_value_t = 2000.0)]
    density: f64,
    /// Leaf texture resolution.
    #[arg(long, default_value_t = 256)]
    resolution: usize,
    /// Preset [default: the tree's own, physical].
    #[arg(long, value_enum)]
    preset: Option<PresetArg>,
    #[command(flatten)]
    window: WindowArgs,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct TerminalBench {
    /// Drop diameter, mm (0.1 to 8).
    #[arg(long)]
    diameter_mm: f64,
    /// Time step, s.
    #[arg(long, default_value_t = 1e-3)]
    dt: f64,
    /// Print one JSON object as the last line.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct RainBench {
    /// Drops kept in the air.
    #[arg(long, default_value_t = 10_000)]
    drops: usize,
    /// Built-in scene to rain on.
    #[arg(long, default_value = "tree")]
    builtin: String,
    /// Steps timed (after 5 untimed ones).
    #[arg(long, default_value_t = 30)]
    steps: usize,
    /// Time step, s [default: the scene's frame step over its steps per frame].
    #[arg(long)]
    dt: Option<f64>,
    /// Worker threads for the collision queries [default: one per core].
    #[arg(long)]
    threads: Option<usize>,
    /// Print one JSON object as the last line.
    #[arg(long)]
    json: bool,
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
    /// stability limit [default: implicit 5e-3 static, 2e-4 freq;
    /// explicit 1e-3].
    #[arg(long)]
    dt: Option<f64>,
    /// Time integrator.
    #[arg(long, default_value = Integrator::default().name(), value_parser = integrator_parser())]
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
            ) || e.downcast_ref::<SceneError>().is_some()
                || e.downcast_ref::<WorldError>().is_some_and(WorldError::is_bad_input)
                || matches!(e.downcast_ref::<RunError>(), Some(RunError::World(w)) if w.is_bad_input())
                || e.downcast_ref::<BadInput>().is_some()
                || matches!(
                    e.downcast_ref::<rainbough::render::tools::ToolError>(),
                    Some(rainbough::render::tools::ToolError::Missing { .. })
                )
        });
        Self {
            code: if bad_input { 2 } else { 1 },
            error,
        }
    }
}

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

/// Bad input found by the command line itself.
#[derive(Debug)]
struct BadInput(String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Run(args) => run_scene(&args),
        Command::Validate(args) => validate(&args),
        Command::Init(args) => init(&args),
        Command::Render(args) => render(&args),
        Command::Scenes => {
            for (name, about) in builtin::BUILTIN {
                out!("{name:<12} {about}");
            }
            Ok(())
        }
        Command::Bench(BenchCommand::Rod(args)) => bench_rod(&args),
        Command::Bench(BenchCommand::TerminalVelocity(args)) => bench_terminal(&args),
        Command::Bench(BenchCommand::Rain(args)) => bench_rain(&args),
        Command::Bench(BenchCommand::Table1(args)) => bench_table1(&args),
        Command::Bench(BenchCommand::Tree(args)) => bench_tree(&args),
    }
}

/// Sets the number of worker threads (once, before any parallel work).
fn set_threads(threads: Option<usize>) -> Result<(), Failure> {
    let Some(n) = threads else {
        return Ok(());
    };
    if n == 0 {
        return Err(
            anyhow::Error::new(BadInput("--threads 0: give at least one thread".into())).into(),
        );
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| anyhow::anyhow!("cannot start {n} threads: {e}"))?;
    Ok(())
}

fn bench_terminal(args: &TerminalBench) -> Result<(), Failure> {
    let (lo, hi) = (
        rainbough::rain::drag::MIN_DIAMETER * 1e3,
        rainbough::rain::drag::MAX_DIAMETER * 1e3,
    );
    if !(args.diameter_mm.is_finite() && (lo..=hi).contains(&args.diameter_mm)) {
        return Err(anyhow::Error::new(BadInput(format!(
            "--diameter-mm {}: expected a diameter in [{lo}, {hi}] mm",
            args.diameter_mm
        )))
        .into());
    }
    if !(args.dt.is_finite() && args.dt > 0.0 && args.dt <= 1.0) {
        return Err(anyhow::Error::new(BadInput(format!(
            "--dt {}: expected a step in (0, 1] s",
            args.dt
        )))
        .into());
    }
    let mut r = terminal_velocity(args.diameter_mm * 1e-3, args.dt);
    // Report the diameter as given, not as it round-trips through metres.
    r.diameter_mm = args.diameter_mm;
    out!(
        "drop of {} mm falling from rest in still air",
        r.diameter_mm
    );
    out!(
        "  {:<24} {:.4} m/s (settled after {:.2} s)",
        "terminal velocity",
        r.terminal_velocity_m_s,
        r.settle_time_s
    );
    match (r.reference_m_s, r.rel_error) {
        (Some(v), Some(e)) => {
            out!("  {:<24} {v:.4} m/s", "Gunn-Kinzer (1949)");
            out!("  {:<24} {:+.3} %", "relative error", e * 100.0);
        }
        _ => out!("  Gunn-Kinzer (1949) measured 0.1 to 5.8 mm only: no reference"),
    }
    if args.json {
        let v = serde_json::json!({
            "diameter_mm": r.diameter_mm,
            "terminal_velocity_m_s": r.terminal_velocity_m_s,
            "reference_m_s": r.reference_m_s,
            "rel_error": r.rel_error,
            "settle_time_s": r.settle_time_s,
            "dt": r.dt,
        });
        out!("{v}");
    }
    Ok(())
}

fn bench_rain(args: &RainBench) -> Result<(), Failure> {
    set_threads(args.threads)?;
    if args.drops > 20_000_000 {
        return Err(anyhow::Error::new(BadInput(format!(
            "--drops {}: at most 20000000 drops fit the benchmark's memory",
            args.drops
        )))
        .into());
    }
    let scene = builtin::builtin(&args.builtin).map_err(anyhow::Error::from)?;
    let dt = args
        .dt
        .unwrap_or(1.0 / scene.simulation.frame_rate / scene.simulation.steps_per_frame as f64);
    if !(dt.is_finite() && dt > 0.0 && dt <= 1.0) {
        return Err(anyhow::Error::new(BadInput(format!(
            "--dt {dt}: expected a step in (0, 1] s"
        )))
        .into());
    }
    let origin = format!("built-in scene {}", args.builtin);
    eprintln!(
        "building {origin} and filling the air with {} drops ...",
        args.drops
    );
    let r = rain_scaling(&scene, &origin, args.drops, args.steps, 5, dt)
        .map_err(anyhow::Error::from)
        .with_context(|| format!("rain benchmark on {origin}"))?;
    out!(
        "rain on {}: {} drops in the air, {} leaves, {} triangles, {} threads",
        r.scene,
        r.drops,
        r.leaves,
        r.triangles,
        rayon::current_num_threads()
    );
    out!("  {:<26} {:.3e} s", "time step", r.dt);
    out!("  {:<26} {:.1}", "impacts per step", r.impacts_per_step);
    out!("  {:<26} {:.3} ms", "advance drops", r.rain_s * 1e3);
    out!(
        "  {:<26} {:.3} ms ({:.0} ns per drop)",
        "collide",
        r.collide_s * 1e3,
        r.collide_per_drop_s * 1e9
    );
    out!("  {:<26} {:.3} ms", "impacts", r.impacts_s * 1e3);
    out!(
        "  {:<26} {:.3} ms",
        "rain stages together",
        r.rain_stages_s * 1e3
    );
    out!("  {:<26} {:.3} ms", "whole step", r.step_s * 1e3);
    if args.json {
        let mut v = serde_json::to_value(&r).expect("results serialise");
        v["threads"] = serde_json::json!(rayon::current_num_threads());
        out!("{v}");
    }
    Ok(())
}

/// The GPU preview for `--render gpu`: none (after saying why, with
/// everything else still written) when no Vulkan adapter answers; bad
/// input in a build without the `gpu` feature.
fn frame_renderer(
    render: RenderArg,
    size: (u32, u32),
    quiet: bool,
) -> Result<Option<Box<dyn rainbough::render::FrameRenderer>>, Failure> {
    if render != RenderArg::Gpu {
        return Ok(None);
    }
    #[cfg(feature = "gpu")]
    {
        match rainbough::render::gpu::GpuPreview::new(size.0, size.1) {
            Ok(gpu) => {
                if !quiet {
                    eprintln!("gpu preview on {}", gpu.adapter());
                }
                Ok(Some(Box::new(gpu)))
            }
            Err(e) => {
                eprintln!("warning: {e}; frames/ stays empty, everything else is written");
                Ok(None)
            }
        }
    }
    #[cfg(not(feature = "gpu"))]
    {
        let _ = (size, quiet);
        Err(anyhow::Error::new(BadInput(
            "--render gpu: this rainbough was built without the GPU preview; build it with \
             `cargo build --release --features gpu` (it needs a Vulkan driver: a GPU's, or \
             Mesa's software one, apt-get install mesa-vulkan-drivers), or use --render preview"
                .into(),
        ))
        .into())
    }
}

/// Checks the timing window and starts the thread pool.
fn window_options(
    w: &WindowArgs,
    preset: Option<rainbough::scene::Preset>,
) -> Result<FrameRateOptions, Failure> {
    let bad = |m: String| -> Failure { anyhow::Error::new(BadInput(m)).into() };
    if !(w.warmup.is_finite() && w.warmup >= 0.0) {
        return Err(bad(format!("--warmup {}: expected seconds >= 0", w.warmup)));
    }
    if !(w.seconds.is_finite() && w.seconds > 0.0) {
        return Err(bad(format!(
            "--seconds {}: expected seconds > 0",
            w.seconds
        )));
    }
    set_threads(w.threads)?;
    Ok(FrameRateOptions {
        warmup_s: w.warmup,
        measure_s: w.seconds,
        preset,
        integrator: w.integrator,
    })
}

/// A progress bar over simulated time (hidden when stderr is no terminal).
fn time_bar(total: f64, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::with_draw_target(
        Some((total * 1000.0).round() as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} ms simulated, {elapsed} (eta {eta})",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

fn stage_line(t: &rainbough::world::StageTimings) -> String {
    format!(
        "rain {:.3}, collide {:.3}, impacts {:.3}, water {:.3}, forces {:.3}, rods {:.3}, refit {:.3}, maps {:.3} ms",
        t.rain * 1e3,
        t.collide * 1e3,
        t.impacts * 1e3,
        t.water * 1e3,
        t.forces * 1e3,
        t.integrate * 1e3,
        t.refit * 1e3,
        t.maps * 1e3
    )
}

fn bench_table1(args: &Table1Bench) -> Result<(), Failure> {
    let bad = |m: String| -> Failure { anyhow::Error::new(BadInput(m)).into() };
    for s in &args.scenes {
        if !TABLE1_PAPER_FPS.iter().any(|c| c.0 == s) {
            return Err(bad(format!(
                "--scenes: no Table 1 scene {s:?} (expected table1-1, table1-2 or table1-3)"
            )));
        }
    }
    for &r in &args.resolutions {
        if !(rainbough::leaf::MIN_RESOLUTION..=rainbough::leaf::MAX_RESOLUTION).contains(&r) {
            return Err(bad(format!(
                "--resolutions: {r} is outside {}..={}",
                rainbough::leaf::MIN_RESOLUTION,
                rainbough::leaf::MAX_RESOLUTION
            )));
        }
    }
    for &d in &args.densities {
        if !(d.is_finite() && d >= 0.0) {
            return Err(bad(format!(
                "--densities: {d} is not a rate >= 0 drops per second"
            )));
        }
    }
    let options = window_options(&args.window, Some(args.preset.preset()))?;
    let threads = rayon::current_num_threads();
    out!(
        "Table 1, {} preset, {threads} threads; {DENSITY_DEFINITION}",
        args.preset.preset().name()
    );
    out!(
        "frames of 1/30 s timed from simulated second {} to {}",
        options.warmup_s,
        options.warmup_s + options.measure_s
    );
    out!(
        "{:<9} {:>5} {:>7} {:>10} {:>9} {:>8} {:>9}",
        "scene",
        "res",
        "density",
        "fps",
        "paper",
        "ratio",
        "substeps"
    );
    let mut cells = Vec::new();
    for scene in &args.scenes {
        for &res in &args.resolutions {
            for &density in &args.densities {
                let bar = time_bar(
                    options.warmup_s + options.measure_s,
                    &format!("{scene} {res} {density}"),
                );
                let cell = table1_cell(scene, res, density, &options, |t| {
                    bar.set_position((t * 1000.0).round() as u64);
                })
                .map_err(anyhow::Error::from)
                .with_context(|| {
                    format!("Table 1 cell {scene}, resolution {res}, density {density}")
                })?;
                bar.finish_and_clear();
                out!(
                    "{:<9} {:>5} {:>7} {:>10.1} {:>9} {:>8} {:>9.0}",
                    cell.scene,
                    cell.resolution,
                    cell.density,
                    cell.fps,
                    cell.paper_fps.map_or("-".into(), |p| format!("{p:.2}")),
                    cell.ratio.map_or("-".into(), |r| format!("{r:.0}x")),
                    cell.detail.rod_substeps_per_frame
                );
                out!(
                    "    per frame: {}",
                    stage_line(&cell.detail.stages_per_frame)
                );
                cells.push(cell);
            }
        }
    }
    if args.window.json {
        let v = serde_json::json!({
            "cells": cells.iter().map(|c| serde_json::json!({
                "scene": c.scene,
                "resolution": c.resolution,
                "density": c.density,
                "fps": c.fps,
                "paper_fps": c.paper_fps,
                "ratio": c.ratio,
                "integrator": c.detail.integrator.name(),
                "rod_substeps_per_frame": c.detail.rod_substeps_per_frame,
                "stages_per_frame_s": c.detail.stages_per_frame,
            })).collect::<Vec<_>>(),
            "threads": threads,
            "preset": args.preset.preset().name(),
            "definition": DENSITY_DEFINITION,
        });
        out!("{v}");
    }
    Ok(())
}

fn bench_tree(args: &TreeBench) -> Result<(), Failure> {
    let bad = |m: String| -> Failure { anyhow::Error::new(BadInput(m)).into() };
    if args.leaves == 0 || args.leaves > 100_000 {
        return Err(bad(format!(
            "--leaves {}: expected 1 to 100000",
            args.leaves
        )));
    }
    if !(args.density.is_finite() && args.density >= 0.0) {
        return Err(bad(format!(
            "--density {}: expected drops per second >= 0",
            args.density
        )));
    }
    if !(rainbough::leaf::MIN_RESOLUTION..=rainbough::leaf::MAX_RESOLUTION)
        .contains(&args.resolution)
    {
        return Err(bad(format!(
            "--resolution {}: expected {}..={}",
            args.resolution,
            rainbough::leaf::MIN_RESOLUTION,
            rainbough::leaf::MAX_RESOLUTION
        )));
    }
    let options = window_options(&args.window, args.preset.map(PresetArg::preset))?;
    let scene = tree_scene(args.leaves).map_err(anyhow::Error::from)?;
    let bar = time_bar(options.warmup_s + options.measure_s, "tree");
    let r = frame_rate(
        &scene,
        "built-in scene tree",
        args.resolution,
        args.density,
        &options,
        |t| bar.set_position((t * 1000.0).round() as u64),
    )
    .map_err(anyhow::Error::from)
    .context("tree benchmark")?;
    bar.finish_and_clear();
    let peak = peak_memory_bytes();
    let threads = rayon::current_num_threads();
    out!(
        "tree: {} leaves at {} cells a side, {} drops per second, {} preset, {}, {threads} threads",
        r.leaves,
        r.resolution,
        r.density,
        r.preset.name(),
        r.integrator.name()
    );
    out!("  {DENSITY_DEFINITION}");
    out!(
        "  {:.1} frames per second ({} frames of 1/30 s in {:.2} s, simulated seconds {} to {})",
        r.fps,
        r.frames,
        r.wall_s,
        options.warmup_s,
        options.warmup_s + options.measure_s
    );
    out!(
        "  peak memory {}",
        peak.map_or("unknown".into(), |b| format!(
            "{:.1} MiB",
            b as f64 / (1 << 20) as f64
        ))
    );
    out!("  per frame: {}", stage_line(&r.stages_per_frame));
    out!(
        "  {:.1} impacts per frame, {} drops on leaves at the end, {:.0} rod substeps per frame",
        r.impacts_per_frame,
        r.drops_on_leaves,
        r.rod_substeps_per_frame
    );
    if args.window.json {
        let mut v = serde_json::to_value(&r).expect("results serialise");
        v["peak_memory_bytes"] = serde_json::json!(peak);
        v["threads"] = serde_json::json!(threads);
        v["definition"] = serde_json::json!(DENSITY_DEFINITION);
        out!("{v}");
    }
    Ok(())
}

/// The scene the arguments name, and how to name it in messages.
fn load_scene(args: &SceneArgs) -> Result<(Scene, String), Failure> {
    if let Some(path) = &args.scene {
        let scene = Scene::load(path).map_err(anyhow::Error::from)?;
        return Ok((scene, path.display().to_string()));
    }
    if let Some(path) = &args.mesh {
        let mut scene = builtin::builtin("default").map_err(anyhow::Error::from)?;
        scene.name = path
            .file_stem()
            .map_or("mesh".into(), |s| s.to_string_lossy().into_owned());
        scene.branch.source = BranchSource::Mesh(MeshBranch {
            file: path.clone(),
            import: MeshImport {
                up: match args.up {
                    UpArg::Y => UpAxis::Y,
                    UpArg::Z => UpAxis::Z,
                },
                unit: match args.unit {
                    UnitArg::M => Unit::M,
                    UnitArg::Cm => Unit::Cm,
                    UnitArg::Mm => Unit::Mm,
                },
                ..MeshImport::default()
            },
            skeleton: Default::default(),
        });
        return Ok((scene, path.display().to_string()));
    }
    let name = args.builtin.as_deref().unwrap_or("default");
    let scene = builtin::builtin(name).map_err(anyhow::Error::from)?;
    Ok((scene, format!("built-in scene {name}")))
}

fn validate(args: &ValidateArgs) -> Result<(), Failure> {
    let (scene, origin) = load_scene(&args.scene)?;
    let world = World::build(&scene, &origin).map_err(anyhow::Error::from)?;
    for w in &world.warnings {
        eprintln!("warning: {origin}: {w}");
    }
    let c = world.counts();
    let model = &world.model;
    out!("{origin}: valid");
    let preset = model.preset.name();
    out!("  preset {preset}, integrator {}", model.integrator.name());
    out!(
        "  rods {} ({} petioles), rings {}, nodes {}, springs {} (+{} back springs)",
        c.rods,
        c.petioles,
        c.rings,
        c.nodes,
        c.springs,
        c.back_springs
    );
    out!("  leaves {}, grid sizes {:?}", c.leaves, c.grid_sizes);
    out!("  mesh vertices {}, facets {}", c.vertices, c.facets);
    out!(
        "  memory estimate {:.1} MiB",
        c.memory_estimate_bytes as f64 / f64::from(1 << 20)
    );
    match &world.sag_free {
        Some(r) => out!(
            "  start sag-free: largest spring prestrain {:.3} %, sag removed {:.1} mm",
            r.max_prestrain * 100.0,
            r.removed_sag * 1e3
        ),
        None => out!("  start rest (unloaded: the branch sags at t = 0)"),
    }
    if args.json {
        let v = serde_json::json!({
            "scene": scene.name,
            "rods": c.rods,
            "petioles": c.petioles,
            "rings": c.rings,
            "nodes": c.nodes,
            "springs": c.springs,
            "back_springs": c.back_springs,
            "leaves": c.leaves,
            "vertices": c.vertices,
            "facets": c.facets,
            "grid_sizes": c.grid_sizes,
            "memory_estimate_bytes": c.memory_estimate_bytes,
            "start": scene.simulation.start.name(),
            "max_prestrain": world.sag_free.map(|r| r.max_prestrain),
            "removed_sag_m": world.sag_free.map(|r| r.removed_sag),
        });
        out!("{v}");
    }
    Ok(())
}

fn init(args: &InitArgs) -> Result<(), Failure> {
    if args.path.is_dir() {
        return Err(anyhow::Error::new(BadInput(format!(
            "{} is a folder; give a file name",
            args.path.display()
        )))
        .into());
    }
    if args.path.exists() && !args.force {
        return Err(anyhow::Error::new(BadInput(format!(
            "{} exists; pass --force to overwrite it",
            args.path.display()
        )))
        .into());
    }
    rainbough::export::write_atomic(&args.path, STARTER.as_bytes()).map_err(anyhow::Error::from)?;
    eprintln!(
        "wrote {}; check it with: rainbough validate {}",
        args.path.display(),
        args.path.display()
    );
    Ok(())
}

fn run_scene(args: &RunArgs) -> Result<(), Failure> {
    set_threads(args.threads)?;
    let render = args.render;
    let (mut scene, origin) = load_scene(&args.scene)?;
    if let Some(d) = args.duration {
        scene.simulation.duration = d;
    }
    if let Some(s) = args.seed {
        scene.simulation.seed = s;
    }
    let mut world = World::build(&scene, &origin).map_err(anyhow::Error::from)?;
    for w in &world.warnings {
        eprintln!("warning: {origin}: {w}");
    }
    // --out is relative to the working directory; the scene's output.dir to
    // the scene file's folder.
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| scene.base_dir.join(&scene.output.dir));
    if out_dir.exists() && !out_dir.is_dir() {
        return Err(anyhow::Error::new(BadInput(format!(
            "output folder {} is a file; give a folder",
            out_dir.display()
        )))
        .into());
    }
    let size = (
        args.pictures.width.unwrap_or(scene.camera.width),
        args.pictures.height.unwrap_or(scene.camera.height),
    );
    for (name, v) in [("--width", size.0), ("--height", size.1)] {
        if !(16..=16384).contains(&v) {
            return Err(anyhow::Error::new(BadInput(format!(
                "{name} {v}: expected 16 to 16384 pixels"
            )))
            .into());
        }
    }
    // An output folder that cannot be written is an error before the run.
    std::fs::create_dir_all(&out_dir)
        .and_then(|()| {
            let probe = out_dir.join(".rainbough-write-test");
            std::fs::write(&probe, b"")?;
            std::fs::remove_file(&probe)
        })
        .map_err(|e| {
            anyhow::Error::new(BadInput(format!(
                "output folder {} cannot be written: {e}",
                out_dir.display()
            )))
        })?;
    rainbough::run::clear_frames(&out_dir).map_err(anyhow::Error::from)?;
    let options = RunOptions {
        out_dir: out_dir.clone(),
        obj_every: scene.output.obj_every,
        pov: render == RenderArg::Povray,
        gltf: true,
        preview: matches!(render, RenderArg::Preview | RenderArg::Gpu).then_some(size),
    };
    let mut options = options;
    let mut renderer = frame_renderer(render, size, args.quiet)?;
    if render == RenderArg::Gpu && renderer.is_none() {
        options.preview = None;
    }
    let total = world.frame_count();
    let bar = if args.quiet || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::hidden()
    } else {
        let bar = indicatif::ProgressBar::new(total);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} frame {pos}/{len}  {per_sec}  eta {eta}  {msg}",
            )
            .expect("valid template"),
        );
        bar
    };
    let frame_dt = world.frame_dt();
    let mut software = rainbough::render::preview::SoftwarePreview;
    let draw: &mut dyn rainbough::render::FrameRenderer = match renderer.as_mut() {
        Some(r) => r.as_mut(),
        None => &mut software,
    };
    let (summary, timings) = rainbough::run::run_with(&mut world, &options, draw, |frame, _| {
        bar.set_position(frame);
        bar.set_message(format!("t = {:.2} s", frame as f64 * frame_dt));
    })
    .map_err(anyhow::Error::from)
    .with_context(|| format!("running {origin}"))?;
    bar.finish_and_clear();
    if !args.quiet {
        let c = &summary.counts;
        eprintln!(
            "{}: {} frames ({:.2} s simulated) in {:.2} s, {:.1} frames/s; {} rods, {} leaves",
            summary.scene,
            summary.frames,
            summary.sim_time,
            timings.wall_s,
            timings.frames_per_second,
            c.rods,
            c.leaves
        );
        let (l, e) = (&summary.ledger, &summary.events);
        eprintln!(
            "rain: {} drops spawned ({:.3} mL), {} landed on leaves ({:.3} mL), {} splashed off wood, {} fell below, {} in the air",
            e.spawned,
            l.spawned * 1e6,
            e.landed,
            l.on_leaves * 1e6,
            e.splashed,
            e.fallen,
            summary.history.last().map_or(0, |h| h.drops_in_air)
        );
        match summary.settled_at_s {
            Some(t) => eprintln!(
                "at rest (every node below {} m/s) from t = {t:.2} s",
                summary.rest_speed_m_s
            ),
            None => eprintln!(
                "still moving at the end (a node above {} m/s)",
                summary.rest_speed_m_s
            ),
        }
        eprintln!(
            "wrote {}/summary.json, timings.json, frames/ and plots/",
            out_dir.display()
        );
    }
    // PNG copies of the plots, through ffmpeg's SVG decoder.
    if rainbough::render::tools::available("ffmpeg") {
        for name in ["tip_displacement", "ledger", "drops_on_leaves"] {
            let svg = out_dir.join("plots").join(format!("{name}.svg"));
            rainbough::render::tools::svg_to_png(&svg, &svg.with_extension("png"))
                .map_err(anyhow::Error::from)?;
        }
    } else if !args.quiet {
        eprintln!("note: the plots are SVG only; PNG copies need ffmpeg (apt-get install ffmpeg)");
    }
    if let Some(fps) = timings.preview_frames_per_second
        && !args.quiet
    {
        eprintln!(
            "preview: {} frames at {} x {} in frames/, {fps:.1} frames per second",
            summary.frames + 1,
            size.0,
            size.1
        );
    }
    match render {
        RenderArg::Povray => render_and_video(
            &out_dir,
            &args.pictures,
            size.0,
            size.1,
            scene.simulation.frame_rate,
            args.quiet,
        )?,
        RenderArg::Preview | RenderArg::Gpu
            if !args.pictures.no_video && options.preview.is_some() =>
        {
            make_video(&out_dir, 0, scene.simulation.frame_rate, args.quiet)?;
        }
        _ => {}
    }
    Ok(())
}

fn render(args: &RenderArgs) -> Result<(), Failure> {
    if !args.out.join("pov").is_dir() {
        return Err(anyhow::Error::new(BadInput(format!(
            "{} has no pov/ folder: make one with `rainbough run --render povray --out {}`",
            args.out.display(),
            args.out.display()
        )))
        .into());
    }
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(anyhow::Error::new(BadInput(format!(
            "--fps {}: expected a rate > 0",
            args.fps
        )))
        .into());
    }
    let EngineArg::Povray = args.engine;
    let (w, h) = (
        args.pictures.width.unwrap_or(800),
        args.pictures.height.unwrap_or(600),
    );
    render_and_video(&args.out, &args.pictures, w, h, args.fps, args.quiet)
}

fn render_and_video(
    out_dir: &std::path::Path,
    pictures: &PictureArgs,
    width: u32,
    height: u32,
    fps: f64,
    quiet: bool,
) -> Result<(), Failure> {
    for (name, v) in [("--width", width), ("--height", height)] {
        if !(16..=16384).contains(&v) {
            return Err(anyhow::Error::new(BadInput(format!(
                "{name} {v}: expected 16 to 16384 pixels"
            )))
            .into());
        }
    }
    let quality = match pictures.quality {
        QualityArg::Draft => Quality::Draft,
        QualityArg::Final => Quality::Final,
    };
    let jobs = pictures
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
    let total = rainbough::render::pov_scenes(out_dir).len() as u64;
    let bar = if quiet || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::hidden()
    } else {
        let bar = indicatif::ProgressBar::new(total);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "povray {bar:40} frame {pos}/{len}  {per_sec}  eta {eta}",
            )
            .expect("valid template"),
        );
        bar
    };
    let report = rainbough::render::render_frames(out_dir, jobs, width, height, quality, |d, _| {
        bar.set_position(d as u64);
    })
    .map_err(anyhow::Error::from)
    .with_context(|| {
        format!(
            "rendering {} (the scenes are in {}/pov/; `rainbough render {}` renders them once POV-Ray is there)",
            out_dir.display(),
            out_dir.display(),
            out_dir.display()
        )
    })?;
    bar.finish_and_clear();
    for w in &report.warnings {
        eprintln!("povray warning: {w}");
    }
    if !quiet {
        eprintln!(
            "povray: {} frames rendered at {width} x {height} ({} quality, {:.2} s per frame with {jobs} jobs), {} already there; frames in {}/frames/",
            report.rendered,
            quality.name(),
            report.seconds_per_frame,
            report.skipped,
            out_dir.display()
        );
    }
    if pictures.no_video {
        return Ok(());
    }
    make_video(out_dir, report.first_frame.unwrap_or(0), fps, quiet)
}

/// rain.mp4 and rain.gif from frames/, or a note on how to get them.
fn make_video(out_dir: &std::path::Path, first: u64, fps: f64, quiet: bool) -> Result<(), Failure> {
    if !rainbough::render::tools::available("ffmpeg") {
        eprintln!(
            "no video: ffmpeg is not installed (on Debian or Ubuntu: apt-get install ffmpeg); the frames are in {}/frames/",
            out_dir.display()
        );
        return Ok(());
    }
    let made = rainbough::render::tools::video(out_dir, first, fps).map_err(anyhow::Error::from)?;
    if !quiet {
        for m in made {
            eprintln!("wrote {}", m.display());
        }
    }
    Ok(())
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
    cfg.material.damping_model = Some(match args.damping_model {
        DampingArg::AlongSprings => DampingModel::AlongSprings,
        DampingArg::Mass => DampingModel::Mass,
    });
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
    out!(
        "cantilever {} with {} elements, {}",
        r.mode,
        r.elements,
        r.integrator
    );
    out!("  {label:<24} {:.6e} {unit}", r.value);
    out!("  {:<24} {:.6e} {unit}", "Euler-Bernoulli", r.reference);
    out!("  {:<24} {:+.4} %", "relative error", r.rel_error * 100.0);
    out!(
        "  {:<24} {:.3e} s (substep {:.3e} s)",
        "time step",
        r.dt,
        r.substep_dt
    );
    out!(
        "  {:<24} {:.3} s simulated in {:.3} s",
        "time",
        r.sim_time,
        r.wall_s
    );
    out!(
        "  {:<24} {:.4} s per simulated s",
        "speed",
        r.wall_per_sim_s
    );
    if let Some(z) = r.damping_ratio {
        out!("  {:<24} {z:.5}", "damping ratio");
    }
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
            "damping_ratio": r.damping_ratio,
        });
        obj[key] = serde_json::json!(r.value);
        out!("{obj}");
    }
}
