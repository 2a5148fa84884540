//! The command line's types (clap) and their conversions into the library's
//! configurations. Limits live in the library; the checks here only say
//! which flag broke one.

use std::path::PathBuf;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand, ValueEnum};
use rainbough::bench::rod::{CantileverConfig, CantileverMode};
use rainbough::bench::speed::FrameRateOptions;
use rainbough::mesh::{MeshImport, Unit, UpAxis};
use rainbough::names::Named;
use rainbough::render::pov::Quality;
use rainbough::render::{MAX_PIXELS, MIN_PIXELS};
use rainbough::rod::{DampingModel, Integrator};
use rainbough::scene::Preset;

use crate::bad_input;

/// Rain on tree branches: a physically based simulator of branches,
/// petioles, leaves and the water on them.
#[derive(Parser, Debug)]
#[command(name = "rainbough", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate a scene and write its frames and summary (without a scene,
    /// the built-in default scene).
    Run(RunArgs),
    /// Check a scene and print what it builds (rods, rings, nodes, springs,
    /// leaves, mesh vertices and facets, grid sizes, memory).
    Validate(ValidateArgs),
    /// Render the POV-Ray scenes of a run into frames/ (resuming where an
    /// earlier render stopped) and make rain.mp4 and rain.gif.
    Render(RenderArgs),
    /// Continue a run stopped by Ctrl-C, kill -9 or a crash from its last
    /// checkpoint; it ends with the same files as a run never stopped.
    Resume(ResumeArgs),
    /// Watch and steer a scene live in a window (a build with the `viewer`
    /// feature): orbit, rain and wind controls, poke a leaf.
    View(ViewArgs),
    /// Write a commented starter scene.
    Init(InitArgs),
    /// List the built-in scenes, or print one as a scene file.
    Scenes(ScenesArgs),
    /// Run a benchmark with a known answer and print what it measured.
    #[command(subcommand)]
    Bench(BenchCommand),
}

/// Arguments of `rainbough scenes`.
#[derive(clap::Args, Debug)]
pub struct ScenesArgs {
    /// Print the built-in scene NAME as a scene file (every field that is
    /// set), to start a scene of your own from: `rainbough scenes --toml
    /// closeup > my.toml`.
    #[arg(long, value_name = "NAME")]
    pub toml: Option<String>,
}

/// A value parser for a library enum, from its [`Named`] list: the names
/// cannot drift from the library's.
fn named<T: Named + Clone + Send + Sync>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(T::ALL.iter().map(|v| v.name()))
        .map(|name: String| T::from_name(&name).expect("a listed name"))
}

/// Which scene: a file, a built-in, or a bare mesh.
#[derive(Args, Debug)]
pub struct SceneArgs {
    /// Scene file (TOML).
    pub scene: Option<PathBuf>,
    /// A built-in scene (see `rainbough scenes`).
    #[arg(long, conflicts_with_all = ["scene", "mesh"])]
    pub builtin: Option<String>,
    /// A bare branch mesh (OBJ), with default leaves and settings.
    #[arg(long, conflicts_with = "scene")]
    pub mesh: Option<PathBuf>,
    /// Up axis of --mesh.
    #[arg(long, value_parser = named::<UpAxis>(), default_value = "y", requires = "mesh")]
    pub up: UpAxis,
    /// Length unit of --mesh.
    #[arg(long, value_parser = named::<Unit>(), default_value = "m", requires = "mesh")]
    pub unit: Unit,
}

impl From<&SceneArgs> for MeshImport {
    fn from(args: &SceneArgs) -> Self {
        Self {
            up: args.up,
            unit: args.unit,
            ..Self::default()
        }
    }
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output folder [default: the scene's output.dir, "out"].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Simulated time in seconds, overriding the scene.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Seed, overriding the scene.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads for the collision queries [default: one per core].
    /// Results do not depend on it.
    #[arg(long, value_parser = threads())]
    pub threads: Option<usize>,
    /// How to turn the frames into pictures: the fast preview renderer
    /// (built in) draws each frame into frames/; gpu draws the same picture
    /// with wgpu on a Vulkan adapter (a build with the `gpu` feature);
    /// povray writes a POV-Ray scene per frame into pov/ and renders it
    /// into frames/; none draws nothing.
    #[arg(long, value_enum, default_value_t = RenderArg::Preview)]
    pub render: RenderArg,
    #[command(flatten)]
    pub pictures: PictureArgs,
    /// With --render povray: write the POV-Ray scenes into pov/ and stop
    /// there, for `rainbough render OUT [--shard K/N]` on other machines.
    #[arg(long)]
    pub export_only: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// How `run` draws its frames (a choice of the command line: the library
/// has a renderer per variant, not an enum of them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RenderArg {
    Preview,
    Gpu,
    Povray,
    None,
}

/// How frames are rendered and turned into video.
#[derive(Args, Debug)]
pub struct PictureArgs {
    /// Image width in pixels [default: the scene's camera, 800].
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels [default: the scene's camera, 600].
    #[arg(long)]
    pub height: Option<u32>,
    /// POV-Ray quality: draft (no photons, no anti-aliasing) or final
    /// (photons for the drops' caustics, anti-aliasing).
    #[arg(long, value_parser = named::<Quality>(), default_value = "draft")]
    pub quality: Quality,
    /// POV-Ray processes at once, 1 to 1024 [default: one per core].
    #[arg(long, value_parser = jobs())]
    pub jobs: Option<usize>,
    /// Do not make rain.mp4 and rain.gif from the frames.
    #[arg(long)]
    pub no_video: bool,
}

impl PictureArgs {
    /// `--width` and `--height`, or `default` where not given, within the
    /// renderers' range.
    pub fn size(&self, default: (u32, u32)) -> anyhow::Result<(u32, u32)> {
        let size = (
            self.width.unwrap_or(default.0),
            self.height.unwrap_or(default.1),
        );
        check_size(size)?;
        Ok(size)
    }

    /// POV-Ray processes at once.
    pub fn jobs(&self) -> usize {
        self.jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
    }
}

/// `--threads`: 1 to the library's limit.
fn threads() -> clap::builder::RangedU64ValueParser<usize> {
    clap::builder::RangedU64ValueParser::new().range(1..=rainbough::run::MAX_THREADS)
}

/// `--jobs`: 1 to the library's limit.
fn jobs() -> clap::builder::RangedU64ValueParser<usize> {
    clap::builder::RangedU64ValueParser::new().range(1..=rainbough::run::MAX_JOBS)
}

/// Refuses a picture size outside the renderers' range.
pub fn check_size((width, height): (u32, u32)) -> anyhow::Result<()> {
    for (name, v) in [("--width", width), ("--height", height)] {
        if !(MIN_PIXELS..=MAX_PIXELS).contains(&v) {
            return Err(bad_input(format!(
                "{name} {v}: expected {MIN_PIXELS} to {MAX_PIXELS} pixels"
            )));
        }
    }
    Ok(())
}

#[derive(Args, Debug)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Commands to run with the window open, one a line: wait SECONDS,
    /// orbit YAW_DEG PITCH_DEG, zoom FACTOR, rain MM_PER_H, wind X Y Z,
    /// poke LEAF IX IY IZ, select LEAF, pause, play, step FRAMES, record,
    /// restart, screenshot PATH, quit.
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// Window width in pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Window height in pixels.
    #[arg(long, default_value_t = 800)]
    pub height: u32,
    /// Seed, overriding the scene.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Start paused (at t = 0).
    #[arg(long)]
    pub paused: bool,
    /// Hide the controls panel.
    #[arg(long)]
    pub no_panel: bool,
    /// Draw as fast as the adapter can instead of at the display's
    /// refresh rate.
    #[arg(long)]
    pub no_vsync: bool,
    /// Folder for screenshots (P) and recordings [default: view].
    #[arg(long, default_value = "view")]
    pub out: PathBuf,
    /// At the end, write the selected (or poked) leaf's tip displacement
    /// at every simulated frame to this CSV file: time_s, leaf,
    /// tip_displacement_m.
    #[arg(long)]
    pub tip_csv: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// The output folder of a run made with `--render povray` (its pov/).
    pub out: PathBuf,
    /// The renderer.
    #[arg(long, value_enum, default_value_t = EngineArg::Povray)]
    pub engine: EngineArg,
    /// Frames per second of the video [default: 30].
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Render only the K-th of N shares of the frames (K from 1 to N), for
    /// N workers sharing the folder; whichever finds every frame there
    /// makes the video.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<rainbough::render::Shard>,
    #[command(flatten)]
    pub pictures: PictureArgs,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Args, Debug)]
pub struct ResumeArgs {
    /// The output folder of the stopped run (its run.json and
    /// checkpoint.bin).
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Which program renders the POV-Ray scenes (one so far).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EngineArg {
    Povray,
}

#[derive(Args, Debug)]
pub struct ValidateArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Print one JSON object as the last line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct InitArgs {
    /// Where to write it.
    #[arg(default_value = "scene.toml")]
    pub path: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

#[derive(Subcommand, Debug)]
pub enum BenchCommand {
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

/// How long a frame-rate benchmark runs.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct WindowArgs {
    /// Simulated seconds run untimed first, so that water gathers.
    #[arg(long, default_value_t = 2.0)]
    pub warmup: f64,
    /// Simulated seconds timed.
    #[arg(long, default_value_t = 8.0)]
    pub seconds: f64,
    /// Rod integrator [default: the preset's].
    #[arg(long, value_parser = named::<Integrator>())]
    pub integrator: Option<Integrator>,
    /// Steps a frame of the whole simulation [default: the integrator's
    /// own: 2 for ros34, 4 for the others].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub steps_per_frame: Option<u32>,
    /// Worker threads [default: one per core]. Results do not depend on it.
    #[arg(long, value_parser = threads())]
    pub threads: Option<usize>,
    /// Print one JSON object as the last line.
    #[arg(long)]
    pub json: bool,
}

impl TryFrom<&WindowArgs> for FrameRateOptions {
    type Error = anyhow::Error;

    /// The timing window, with the preset left to the caller.
    fn try_from(w: &WindowArgs) -> anyhow::Result<Self> {
        if !(w.warmup.is_finite() && w.warmup >= 0.0) {
            return Err(bad_input(format!(
                "--warmup {}: expected seconds >= 0",
                w.warmup
            )));
        }
        if !(w.seconds.is_finite() && w.seconds > 0.0) {
            return Err(bad_input(format!(
                "--seconds {}: expected seconds > 0",
                w.seconds
            )));
        }
        Ok(Self {
            warmup_s: w.warmup,
            measure_s: w.seconds,
            preset: None,
            integrator: w.integrator,
            steps_per_frame: w.steps_per_frame.map(|s| s as usize),
        })
    }
}

#[derive(Args, Debug)]
pub struct Table1Bench {
    /// Preset (the paper's scenes run under `paper`, the work the paper
    /// timed).
    #[arg(long, value_parser = named::<Preset>(), default_value = "paper")]
    pub preset: Preset,
    /// Scenes to run, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "table1-1,table1-2,table1-3"
    )]
    pub scenes: Vec<String>,
    /// Leaf texture resolutions, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "128,256,512")]
    pub resolutions: Vec<usize>,
    /// Drop densities (drops spawned per simulated second over the
    /// scene's footprint), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "20,200")]
    pub densities: Vec<f64>,
    #[command(flatten)]
    pub window: WindowArgs,
}

#[derive(Args, Debug)]
pub struct TreeBench {
    /// Leaves on the tree.
    #[arg(long, default_value_t = 1000)]
    pub leaves: usize,
    /// Drop density (drops spawned per simulated second over the tree's
    /// footprint).
    #[arg(long, default_value_t = 2000.0)]
    pub density: f64,
    /// Leaf texture resolution.
    #[arg(long, default_value_t = 256)]
    pub resolution: usize,
    /// Preset [default: the tree's own, physical].
    #[arg(long, value_parser = named::<Preset>())]
    pub preset: Option<Preset>,
    #[command(flatten)]
    pub window: WindowArgs,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct TerminalBench {
    /// Drop diameter, mm (0.1 to 8).
    #[arg(long)]
    pub diameter_mm: f64,
    /// Time step, s.
    #[arg(long, default_value_t = 1e-3)]
    pub dt: f64,
    /// Print one JSON object as the last line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct RainBench {
    /// Drops kept in the air.
    #[arg(long, default_value_t = 10_000)]
    pub drops: usize,
    /// Built-in scene to rain on.
    #[arg(long, default_value = "tree")]
    pub builtin: String,
    /// Steps timed (after 5 untimed ones).
    #[arg(long, default_value_t = 30)]
    pub steps: usize,
    /// Time step, s [default: the scene's frame step over its steps per frame].
    #[arg(long)]
    pub dt: Option<f64>,
    /// Worker threads for the collision queries [default: one per core].
    #[arg(long, value_parser = threads())]
    pub threads: Option<usize>,
    /// Print one JSON object as the last line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct RodBench {
    /// What to measure: static sag under gravity, static deflection under a
    /// tip force, first natural frequency, or static twist under a tip torque.
    #[arg(long, value_parser = named::<CantileverMode>(), default_value = "sag")]
    pub mode: CantileverMode,
    /// Number of prisms along the rod (rings = elements + 1).
    #[arg(long, default_value_t = 50)]
    pub elements: usize,
    /// Simulated time in seconds [default: 2 for static modes, 1 for freq].
    #[arg(long)]
    pub time: Option<f64>,
    /// Time step in seconds; explicit integrators substep below their
    /// stability limit [default: implicit 5e-3 static, 2e-4 freq;
    /// explicit 1e-3].
    #[arg(long)]
    pub dt: Option<f64>,
    /// Time integrator.
    #[arg(long, value_parser = named::<Integrator>(), default_value = Integrator::default().name())]
    pub integrator: Integrator,
    /// Damping ratio of the first mode [default: 0.5 for static modes, 0 for freq].
    #[arg(long)]
    pub damping: Option<f64>,
    /// How damping acts.
    #[arg(long, value_parser = named::<DampingModel>(), default_value = "mass")]
    pub damping_model: DampingModel,
    /// Take each explicit step as given, without substepping below the
    /// stability limit (to find the largest stable step).
    #[arg(long)]
    pub no_substep: bool,
    /// Back spring ratio (0: off, as in a real beam).
    #[arg(long, default_value_t = 0.0)]
    pub back_springs: f64,
    /// Print one JSON object as the last line.
    #[arg(long)]
    pub json: bool,
}

/// The library checks the values (`run_cantilever`), so that its errors
/// name the parameter.
impl From<&RodBench> for CantileverConfig {
    fn from(args: &RodBench) -> Self {
        let mut cfg = Self::new(args.mode, args.elements, args.integrator);
        if let Some(t) = args.time {
            cfg.sim_time = t;
        }
        if let Some(dt) = args.dt {
            cfg.dt = dt;
        }
        if let Some(z) = args.damping {
            cfg.material.damping_ratio = z;
        }
        cfg.material.damping_model = Some(args.damping_model);
        cfg.back_spring_ratio = args.back_springs;
        cfg.auto_substep = !args.no_substep;
        cfg
    }
}
