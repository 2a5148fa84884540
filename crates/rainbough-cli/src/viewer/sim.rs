//! The simulation's thread: it owns the world and steps it in simulated
//! time paced by the wall clock (real time times the time scale), paused,
//! or a given number of frames; it takes the steering ([`Control`]) between
//! frames, and hands the window what it draws ([`GpuFrame`], taken here so
//! the window never waits on the world) and what the HUD shows
//! ([`Stats`]).

use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use glam::DVec3;
use rainbough::names::Named as _;
use rainbough::rain::DropSizes;
use rainbough::render::gpu::GpuFrame;
use rainbough::scene::Scene;
use rainbough::water::{DropState, WATER_DENSITY, WaterEvents, WaterLedger};
use rainbough::world::{LeafId, StageTimings, World};

/// Slowest and fastest time scales.
pub const MIN_TIME_SCALE: f64 = 1.0 / 16.0;
pub const MAX_TIME_SCALE: f64 = 4.0;
/// Wall time the simulation may fall behind its clock before the time
/// scale is halved, s: long enough to ride out one slow frame (a burst of
/// impacts), short enough that the picture does not lag visibly.
const MAX_LAG_S: f64 = 0.25;
/// How long the tip-displacement plot looks back, s of simulated time.
pub const PLOT_SECONDS: f64 = 10.0;
/// How long the thread sleeps when it has nothing to do, s: well under a
/// frame of a 60 Hz display.
const IDLE: Duration = Duration::from_millis(2);

/// What the window asks of the simulation.
#[derive(Clone, Debug, PartialEq)]
pub enum Control {
    /// Hold the rain at this rate, mm/h.
    Rain(f64),
    /// Mean wind (m/s) and gust amplitude (m/s).
    Wind(DVec3, f64),
    /// Drop sizes from now on.
    Sizes(DropSizes),
    /// An impulse (N s) to a leaf now; the leaf is selected.
    Poke(usize, DVec3),
    /// The leaf whose tip displacement is recorded.
    Select(Option<usize>),
    /// Stop the clock (the steering still applies).
    Pause,
    /// Run the clock again.
    Play,
    /// Advance this many frames (paused or not).
    Step(u64),
    /// Simulated seconds per wall second, within [`MIN_TIME_SCALE`] and
    /// [`MAX_TIME_SCALE`].
    TimeScale(f64),
    /// A fresh world from the scene with this seed.
    Restart(u64),
    /// End the thread.
    Quit,
}

/// The water on the selected leaf.
#[derive(Clone, Copy, Debug, Default)]
pub struct LeafWaterStats {
    /// Drops on the leaf and hanging from it.
    pub drops: usize,
    /// Mass of the hanging drops, kg.
    pub hanging_mass: f64,
    /// Cells a drop has wetted.
    pub wet_cells: usize,
}

/// What the HUD shows, as of the last frame simulated.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Simulated time, s, and the frame.
    pub time: f64,
    pub frame: u64,
    /// Length of a frame, s (0 before the first report).
    pub frame_dt: f64,
    /// Restarts so far (a frame number belongs to one world).
    pub generation: u64,
    pub paused: bool,
    pub time_scale: f64,
    /// The scale was lowered because the simulation could not keep up.
    pub behind: bool,
    /// Frames simulated since the viewer started, and the wall time spent
    /// stepping them, s.
    pub frames_simulated: u64,
    pub stepping_s: f64,
    /// Simulated frames per wall second over the last second.
    pub sim_fps: f64,
    /// Mean wall time per frame of each stage over the last second, s.
    pub stages: StageTimings,
    /// Wall time of taking the last picture ([`GpuFrame::of`]), s.
    pub picture_s: f64,
    /// Pictures taken, and the wall time they took, s.
    pub pictures: u64,
    pub pictures_s: f64,
    pub drops_in_air: usize,
    pub drops_on_leaves: usize,
    pub ledger: WaterLedger,
    pub events: WaterEvents,
    /// The rain in force: the schedule's rate now (mm/h), the mean wind
    /// and gusts (m/s), the drop sizes; and the world's seed.
    pub rain_mm_h: f64,
    pub wind: DVec3,
    pub gust: f64,
    pub sizes: DropSizes,
    pub seed: u64,
    /// The model choices after the preset, for reading.
    pub model: String,
    /// Leaves of the scene, the selected one and its water.
    pub leaves: usize,
    pub selected: Option<usize>,
    pub selected_water: LeafWaterStats,
    /// Selected leaf's tip displacement over the last [`PLOT_SECONDS`]:
    /// time (s), displacement (m).
    pub tip: VecDeque<[f64; 2]>,
    /// Why the last control was refused, or why the simulation stopped.
    pub error: Option<String>,
}

/// What the two threads share.
#[derive(Default)]
pub struct Shared {
    /// As of the last frame simulated.
    pub stats: Stats,
    /// The newest frame not yet taken by the window, and the restart it
    /// belongs to.
    pub frame: Option<(u64, GpuFrame)>,
    /// The window has drawn the last frame and wants the next.
    pub want_frame: bool,
    /// Every frame's tip displacement of the selected leaf: time (s),
    /// leaf, displacement (m), for `--tip-csv`.
    pub tip_log: Vec<(f64, usize, f64)>,
    /// Why the simulation stopped (it became unstable), if it did.
    pub failure: Option<String>,
}

/// The simulation thread's state.
pub struct Sim {
    scene: Scene,
    origin: String,
    world: World,
    /// The world's model choices ([`model_choices`]).
    model: String,
    rest_tips: Vec<DVec3>,
    shared: Arc<Mutex<Shared>>,
    controls: Receiver<Control>,
    paused: bool,
    steps: u64,
    time_scale: f64,
    behind: bool,
    generation: u64,
    selected: Option<usize>,
    seed: u64,
    /// Published frame (generation, frame number).
    published: Option<(u64, u64)>,
    frames_simulated: u64,
    stepping_s: f64,
    /// Frames and stage timings at the start of the current second.
    window_start: (Instant, u64, StageTimings),
    sim_fps: f64,
    stages: StageTimings,
    picture_s: f64,
    pictures: u64,
    pictures_s: f64,
}

impl Sim {
    pub fn new(
        scene: Scene,
        origin: String,
        world: World,
        shared: Arc<Mutex<Shared>>,
        controls: Receiver<Control>,
        paused: bool,
    ) -> Self {
        let rest_tips = world.leaf_apices();
        let seed = scene.simulation.seed;
        Self {
            scene,
            origin,
            model: model_choices(&world),
            world,
            rest_tips,
            shared,
            controls,
            paused,
            steps: 0,
            time_scale: 1.0,
            behind: false,
            generation: 0,
            selected: None,
            seed,
            published: None,
            frames_simulated: 0,
            stepping_s: 0.0,
            window_start: (Instant::now(), 0, StageTimings::default()),
            sim_fps: 0.0,
            stages: StageTimings::default(),
            picture_s: 0.0,
            pictures: 0,
            pictures_s: 0.0,
        }
    }

    /// Runs until [`Control::Quit`] (or the window's side hangs up).
    pub fn run(mut self) {
        self.publish(true);
        let mut last = Instant::now();
        // Simulated time the clock has reached.
        let mut clock = self.world.time();
        loop {
            let waiting = self.paused && self.steps == 0;
            let control = if waiting {
                match self.controls.recv_timeout(IDLE) {
                    Ok(c) => Some(c),
                    Err(RecvTimeoutError::Timeout) => None,
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            } else {
                self.controls.try_recv().ok()
            };
            if let Some(c) = control {
                if c == Control::Quit {
                    return;
                }
                let restarted = matches!(c, Control::Restart(_));
                self.apply(c);
                if restarted {
                    clock = self.world.time();
                }
                // Take every waiting control before stepping.
                continue;
            }
            let now = Instant::now();
            let wall = (now - last).as_secs_f64();
            last = now;
            let dt = self.world.frame_dt();
            if self.paused {
                clock = self.world.time();
            } else {
                clock += wall * self.time_scale;
            }
            let due = self.steps > 0 || (!self.paused && self.world.time() + 0.5 * dt <= clock);
            if !due {
                self.publish(false);
                std::thread::sleep(IDLE);
                continue;
            }
            if let Err(e) = self.step() {
                self.paused = true;
                let mut shared = self.shared.lock().expect("no poison");
                shared.stats.error = Some(e.clone());
                shared.failure = Some(e);
                drop(shared);
                self.publish(true);
                continue;
            }
            self.steps = self.steps.saturating_sub(1);
            let lag = (clock - self.world.time()) / self.time_scale;
            if !self.paused && lag > MAX_LAG_S {
                // Cannot keep up: slow the clock, and start it again from
                // where the world is.
                self.time_scale = (0.5 * self.time_scale).max(MIN_TIME_SCALE);
                self.behind = true;
                clock = self.world.time();
            }
            self.publish(false);
        }
    }

    fn step(&mut self) -> Result<(), String> {
        let start = Instant::now();
        // On a worker of the pool, so that the step's parallel loops start
        // there (`on_pool`).
        let world = &mut self.world;
        crate::commands::on_pool(|| world.step_frame())
            .map_err(|e| format!("{}: t = {:.3} s: {e}", self.origin, self.world.time()))?;
        self.stepping_s += start.elapsed().as_secs_f64();
        self.frames_simulated += 1;
        if let Some(k) = self.selected {
            let d = self.tip_displacement(k);
            let t = self.world.time();
            let mut shared = self.shared.lock().expect("no poison");
            shared.tip_log.push((t, k, d));
        }
        Ok(())
    }

    fn tip_displacement(&self, k: usize) -> f64 {
        let leaf = &self.world.leaves[LeafId::new(k)];
        let tip = leaf.apex(&self.world.rods, &self.world.templates[leaf.template]);
        (tip - self.rest_tips[k]).length()
    }

    fn apply(&mut self, control: Control) {
        let now = self.world.time();
        let result = match control {
            Control::Rain(r) => self.world.rain.hold_rate(now, r).map_err(|e| e.to_string()),
            Control::Wind(w, g) => self.world.rain.set_wind(w, g).map_err(|e| e.to_string()),
            Control::Sizes(s) => self.world.rain.set_sizes(s).map_err(|e| e.to_string()),
            Control::Poke(k, j) => {
                self.selected = Some(k);
                self.world.poke(k, j).map_err(|e| e.to_string())
            }
            Control::Select(k) => {
                self.selected = k.filter(|&k| k < self.world.leaves.len());
                Ok(())
            }
            Control::Pause => {
                self.paused = true;
                Ok(())
            }
            Control::Play => {
                self.paused = false;
                Ok(())
            }
            Control::Step(n) => {
                self.steps += n;
                Ok(())
            }
            Control::TimeScale(s) => {
                self.time_scale = s.clamp(MIN_TIME_SCALE, MAX_TIME_SCALE);
                self.behind = false;
                Ok(())
            }
            Control::Restart(seed) => self.restart(seed),
            Control::Quit => Ok(()),
        };
        let mut shared = self.shared.lock().expect("no poison");
        shared.stats.error = result.err();
        drop(shared);
        self.publish(true);
    }

    /// A fresh world from the scene: bit for bit the one `run` builds.
    fn restart(&mut self, seed: u64) -> Result<(), String> {
        let mut scene = self.scene.clone();
        scene.simulation.seed = seed;
        let world = World::build(&scene, &self.origin).map_err(|e| e.to_string())?;
        self.world = world;
        self.model = model_choices(&self.world);
        self.seed = seed;
        self.rest_tips = self.world.leaf_apices();
        self.generation += 1;
        self.steps = 0;
        self.published = None;
        self.shared.lock().expect("no poison").tip_log.clear();
        Ok(())
    }

    /// Updates the stats; takes a frame for the window if it wants one
    /// and the world has changed since the last (`force`: after a control).
    fn publish(&mut self, force: bool) {
        let key = (self.generation, self.world.frame);
        let now = Instant::now();
        let (t0, f0, s0) = self.window_start;
        let span = (now - t0).as_secs_f64();
        if span >= 1.0 {
            let frames = self.frames_simulated - f0;
            self.sim_fps = frames as f64 / span;
            let per = 1.0 / (frames.max(1) as f64);
            let t = self.world.timings;
            self.stages = StageTimings {
                rain: (t.rain - s0.rain) * per,
                collide: (t.collide - s0.collide) * per,
                impacts: (t.impacts - s0.impacts) * per,
                water: (t.water - s0.water) * per,
                forces: (t.forces - s0.forces) * per,
                integrate: (t.integrate - s0.integrate) * per,
                refit: (t.refit - s0.refit) * per,
                maps: (t.maps - s0.maps) * per,
            };
            if frames == 0 {
                self.stages = StageTimings::default();
            }
            self.window_start = (now, self.frames_simulated, t);
        }
        let changed = self.published != Some(key);
        let wants = self.shared.lock().expect("no poison").want_frame;
        let frame = (wants && (changed || force)).then(|| {
            let start = Instant::now();
            let f = GpuFrame::of(&self.world);
            self.picture_s = start.elapsed().as_secs_f64();
            self.pictures += 1;
            self.pictures_s += self.picture_s;
            f
        });
        if frame.is_some() {
            self.published = Some(key);
        }
        let stats = self.stats();
        let mut shared = self.shared.lock().expect("no poison");
        let error = shared.stats.error.take();
        shared.stats = Stats { error, ..stats };
        if let Some(f) = frame {
            shared.frame = Some((self.generation, f));
            shared.want_frame = false;
        }
    }

    fn stats(&self) -> Stats {
        let w = &self.world;
        let rain = &w.rain;
        let selected_water = self.selected.map_or_else(LeafWaterStats::default, |k| {
            let water = w.leaves.water(LeafId::new(k));
            LeafWaterStats {
                drops: water.drops.len(),
                hanging_mass: water
                    .drops
                    .iter()
                    .filter(|d| d.state == DropState::Hanging)
                    .map(|d| d.volume * WATER_DENSITY)
                    .sum(),
                wet_cells: water.traced_cells(),
            }
        });
        let tip = {
            let shared = self.shared.lock().expect("no poison");
            let from = w.time() - PLOT_SECONDS;
            shared
                .tip_log
                .iter()
                .rev()
                .take_while(|(t, k, _)| *t >= from && Some(*k) == self.selected)
                .map(|&(t, _, d)| [t, d])
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect()
        };
        Stats {
            time: w.time(),
            frame: w.frame,
            frame_dt: w.frame_dt(),
            generation: self.generation,
            paused: self.paused,
            time_scale: self.time_scale,
            behind: self.behind,
            frames_simulated: self.frames_simulated,
            stepping_s: self.stepping_s,
            sim_fps: self.sim_fps,
            stages: self.stages,
            picture_s: self.picture_s,
            pictures: self.pictures,
            pictures_s: self.pictures_s,
            drops_in_air: rain.drops.len(),
            drops_on_leaves: w
                .leaves
                .ids()
                .map(|id| w.leaves.water(id).drops.len())
                .sum(),
            ledger: w.ledger,
            events: w.events,
            rain_mm_h: rain.nominal_rate_mm_h(w.time()),
            wind: DVec3::from_array(rain.params.wind),
            gust: rain.params.gust,
            sizes: rain.params.sizes.clone(),
            seed: self.seed,
            model: self.model.clone(),
            leaves: w.leaves.len(),
            selected: self.selected,
            selected_water,
            tip,
            error: None,
        }
    }
}

/// The world's model choices, one line each.
fn model_choices(w: &World) -> String {
    let m = &w.model;
    format!(
        "preset {}\nintegrator {}\ndamping {}\nimpact {:?}\npressure {:?}\nretention {:?}\ndrag {:?}\nrain schedule {:?}",
        m.preset.name(),
        m.integrator.name(),
        m.damping.name(),
        m.impact,
        m.pressure,
        m.retention,
        m.drag,
        m.rain_schedule
    )
}
