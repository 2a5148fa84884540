//! `rainbough view`: a window (winit, X11) drawn by the GPU preview's
//! renderer (wgpu on Vulkan) at the display's refresh rate, with the
//! simulation on its own thread ([`sim`]), an orbit camera ([`camera`]),
//! egui controls and HUD ([`panel`]), and scripts for tests and demos
//! ([`script`]). Nothing physical is computed here: the steering goes
//! through the library's parameters.
//!
//! The picture of the scene is drawn into the renderer's own frame, then
//! copied onto the window's texture, with the controls over it; a
//! screenshot is that frame read back (the scene, without the controls).

pub mod camera;
pub mod panel;
pub mod script;
pub mod sim;

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use anyhow::Context as _;
use rainbough::render::ViewCamera;
use rainbough::render::gpu::{GpuError, GpuFrame, GpuPreview, Layers, adapter_name};
use rainbough::render::tools;
use rainbough::scene::Scene;
use rainbough::world::World;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use crate::bad_input;
use camera::Orbit;
use script::{Command, Line};
use sim::{Control, Shared, Sim, Stats};

/// How the viewer opens.
pub struct Options {
    pub width: u32,
    pub height: u32,
    pub paused: bool,
    pub panel: bool,
    pub vsync: bool,
    pub out: PathBuf,
    pub tip_csv: Option<PathBuf>,
    pub script: Vec<Line>,
}

/// Degrees the camera turns per pixel of a drag.
const DEGREES_PER_PIXEL: f64 = 0.3;
/// A press and release closer than this are a click, not a drag, pixels.
const CLICK_PIXELS: f64 = 4.0;
/// Zoom per notch of the wheel.
const ZOOM_PER_NOTCH: f64 = 1.1;
/// Pixels of a touchpad's scroll that make a notch.
const PIXELS_PER_NOTCH: f64 = 50.0;

/// Opens the window on `world` (built from `scene`, named `origin` in
/// messages) and runs until it is closed or the script quits.
pub fn view(scene: Scene, origin: String, world: World, options: Options) -> anyhow::Result<()> {
    if std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        return Err(bad_input(
            "no display: DISPLAY is not set. The viewer needs an X server; on a machine \
             without a screen, start a virtual one: Xvfb :99 & export DISPLAY=:99 (Debian \
             package xvfb)",
        ));
    }
    let event_loop = EventLoop::new().map_err(|e| {
        bad_input(format!(
            "cannot open the display {}: {e}",
            std::env::var("DISPLAY").unwrap_or_default()
        ))
    })?;
    let mut app = App {
        setup: Some((scene, origin, world)),
        options,
        running: None,
        failure: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| anyhow::anyhow!("the window's event loop failed: {e}"))?;
    let failure = app.failure.take();
    let summary = app.running.take().map(Running::finish).transpose();
    if let Some(e) = failure {
        return Err(e);
    }
    summary.map(|_| ())
}

struct App {
    setup: Option<(Scene, String, World)>,
    options: Options,
    running: Option<Running>,
    failure: Option<anyhow::Error>,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        let Some((scene, origin, world)) = self.setup.take() else {
            return;
        };
        match Running::start(event_loop, scene, origin, world, &mut self.options) {
            Ok(r) => self.running = Some(r),
            Err(e) => {
                self.failure = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        if let Err(e) = r.event(event_loop, event) {
            self.failure = Some(e);
            event_loop.exit();
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let Some(r) = &self.running {
            r.window.request_redraw();
        }
    }
}

/// What a script waits for before its next line.
enum Wait {
    /// Simulated time, s.
    Time(f64),
    /// A frame number.
    Frame(u64),
    /// A restart after this many.
    Restart(u64),
    /// A picture of this frame (restart, frame number) or a later one, to
    /// save here.
    Shot(PathBuf, (u64, u64)),
}

/// The mouse as the camera and the picking see it.
#[derive(Default)]
struct Mouse {
    at: (f64, f64),
    pressed_at: Option<(f64, f64)>,
    button: Option<MouseButton>,
    dragged: bool,
    shift: bool,
}

/// Frames being recorded into `out/frames/`; the folder's manifest lists
/// them, as a run's does.
struct Recording {
    next: u64,
    started: Instant,
    folder: Option<rainbough::run::folder::OutputFolder>,
}

/// The open window and everything it drives.
struct Running {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The format the window's texture is written in (without sRGB
    /// encoding: the frame holds display colours already).
    view_format: wgpu::TextureFormat,
    device: wgpu::Device,
    queue: wgpu::Queue,
    gpu: GpuPreview,
    frame: GpuFrame,
    /// The restart `frame` belongs to.
    generation: u64,
    camera: Orbit,
    layers: Layers,
    shared: Arc<Mutex<Shared>>,
    controls: Sender<Control>,
    sim: Option<JoinHandle<()>>,
    stats: Stats,
    egui: Option<panel::Egui>,
    /// H hides the controls (on a software adapter they cost frames).
    show_panel: bool,
    panel: panel::Panel,
    script: Vec<Line>,
    next_line: usize,
    wait: Option<Wait>,
    mouse: Mouse,
    out: PathBuf,
    tip_csv: Option<PathBuf>,
    shots: u32,
    recording: Option<Recording>,
    drawn: u64,
    started: Instant,
    frame_rate: f64,
    title: String,
    title_at: Instant,
    drawn_at_title: u64,
    fps: f64,
}

impl Running {
    fn start(
        event_loop: &ActiveEventLoop,
        scene: Scene,
        origin: String,
        world: World,
        options: &mut Options,
    ) -> anyhow::Result<Self> {
        let title = format!("rainbough view: {origin}");
        let attributes = Window::default_attributes()
            .with_title(title.clone())
            .with_inner_size(winit::dpi::PhysicalSize::new(options.width, options.height));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| bad_input(format!("cannot open a window: {e}")))?,
        );
        let mut desc = wgpu::InstanceDescriptor::new_with_display_handle(Box::new(
            event_loop.owned_display_handle(),
        ));
        desc.backends = wgpu::Backends::VULKAN;
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| no_vulkan(&e.to_string()))?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| no_vulkan(&e.to_string()))?;
        let name = adapter_name(&adapter);
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
                .map_err(|e| {
                    anyhow::Error::new(GpuError::Device {
                        adapter: name.clone(),
                        reason: e.to_string(),
                    })
                })?;
        let size = window.inner_size();
        let (width, height) = (size.width.max(1), size.height.max(1));
        let mut config = surface
            .get_default_config(&adapter, width, height)
            .ok_or_else(|| no_vulkan("the adapter cannot present to this window"))?;
        let view_format = config.format.remove_srgb_suffix();
        config.view_formats = vec![view_format];
        config.present_mode = if options.vsync {
            wgpu::PresentMode::AutoVsync
        } else {
            wgpu::PresentMode::AutoNoVsync
        };
        surface.configure(&device, &config);
        let mut gpu = GpuPreview::with_device(device.clone(), queue.clone(), name, width, height);
        gpu.load_leaf_kinds(&world);
        eprintln!("view: {origin} on {}", gpu.adapter());
        let frame = GpuFrame::of(&world);
        let camera = Orbit::new(ViewCamera::of_scene(&world));
        let shared = Arc::new(Mutex::new(Shared::default()));
        let (controls, receiver) = channel();
        let frame_rate = scene.simulation.frame_rate;
        let egui = if options.panel {
            panel::Egui::new(&window, &device, view_format)
        } else {
            None
        };
        let sim = Sim::new(
            scene,
            origin,
            world,
            shared.clone(),
            receiver,
            options.paused,
        );
        let sim = std::thread::Builder::new()
            .name("simulation".into())
            .spawn(move || sim.run())
            .context("cannot start the simulation's thread")?;
        let stats = shared.lock().expect("no poison").stats.clone();
        Ok(Self {
            window,
            surface,
            config,
            view_format,
            device,
            queue,
            gpu,
            frame,
            generation: 0,
            camera,
            layers: Layers::default(),
            shared,
            controls,
            sim: Some(sim),
            show_panel: true,
            panel: panel::Panel::new(&stats),
            stats,
            egui,
            script: std::mem::take(&mut options.script),
            next_line: 0,
            wait: None,
            mouse: Mouse::default(),
            out: options.out.clone(),
            tip_csv: options.tip_csv.clone(),
            shots: 0,
            recording: None,
            drawn: 0,
            started: Instant::now(),
            frame_rate,
            title,
            title_at: Instant::now(),
            drawn_at_title: 0,
            fps: 0.0,
        })
    }

    fn send(&self, control: Control) {
        // The simulation's thread only stops on Quit: a failed send means
        // it is gone, which `finish` reports.
        let _ = self.controls.send(control);
    }

    fn event(&mut self, event_loop: &ActiveEventLoop, event: WindowEvent) -> anyhow::Result<()> {
        let consumed = match &mut self.egui {
            Some(e) if self.show_panel => e.on_event(&self.window, &event),
            _ => false,
        };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            // A minimised window is 0 x 0: keep drawing at the last size.
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                self.config.width = size.width;
                self.config.height = size.height;
                self.surface.configure(&self.device, &self.config);
                self.gpu.resize(size.width, size.height);
            }
            WindowEvent::RedrawRequested => self.redraw(event_loop)?,
            WindowEvent::ModifiersChanged(m) => self.mouse.shift = m.state().shift_key(),
            WindowEvent::MouseInput { state, button, .. } => {
                self.mouse_button(state, button, consumed)
            }
            WindowEvent::CursorMoved { position, .. } => self.cursor((position.x, position.y)),
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
                let notches = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(y),
                    MouseScrollDelta::PixelDelta(p) => p.y / PIXELS_PER_NOTCH,
                };
                self.camera.zoom(ZOOM_PER_NOTCH.powf(notches));
            }
            WindowEvent::KeyboardInput { event, .. }
                if !consumed && event.state == ElementState::Pressed =>
            {
                self.key(&event.logical_key);
            }
            _ => {}
        }
        Ok(())
    }

    fn key(&mut self, key: &Key) {
        match key.as_ref() {
            Key::Character("r" | "R") => self.camera.reset(),
            Key::Character("f" | "F") => self.frame_selection(),
            Key::Character("p" | "P") => self.panel.screenshot = true,
            Key::Character("h" | "H") => self.show_panel = !self.show_panel,
            Key::Character(".") => self.send(Control::Step(1)),
            Key::Named(NamedKey::Space) => self.send(if self.stats.paused {
                Control::Play
            } else {
                Control::Pause
            }),
            _ => {}
        }
    }

    fn frame_selection(&mut self) {
        if let Some((centre, radius)) = self.stats.selected.and_then(|k| self.frame.leaf_bounds(k))
        {
            self.camera.frame(centre, radius);
        }
    }

    fn mouse_button(&mut self, state: ElementState, button: MouseButton, consumed: bool) {
        match state {
            ElementState::Pressed if !consumed && self.mouse.button.is_none() => {
                self.mouse.button = Some(button);
                self.mouse.pressed_at = Some(self.mouse.at);
                self.mouse.dragged = false;
            }
            ElementState::Released if self.mouse.button == Some(button) => {
                self.mouse.button = None;
                if button == MouseButton::Left && !self.mouse.dragged {
                    self.pick();
                }
            }
            _ => {}
        }
    }

    fn cursor(&mut self, at: (f64, f64)) {
        let (dx, dy) = (at.0 - self.mouse.at.0, at.1 - self.mouse.at.1);
        self.mouse.at = at;
        let Some(button) = self.mouse.button else {
            return;
        };
        if let Some(p) = self.mouse.pressed_at
            && (at.0 - p.0).hypot(at.1 - p.1) > CLICK_PIXELS
        {
            self.mouse.dragged = true;
        }
        if !self.mouse.dragged {
            return;
        }
        match button {
            MouseButton::Left => self
                .camera
                .orbit(-dx * DEGREES_PER_PIXEL, dy * DEGREES_PER_PIXEL),
            MouseButton::Right | MouseButton::Middle => {
                self.camera.pan(dx, dy, self.config.width);
            }
            _ => {}
        }
    }

    /// A click: select the leaf under the cursor; with shift, poke it
    /// along the line of sight.
    fn pick(&mut self) {
        let (w, h) = self.gpu.size();
        let (origin, dir) = self
            .camera
            .view()
            .ray(self.mouse.at.0, self.mouse.at.1, w, h);
        match self.frame.leaf_at(origin, dir) {
            Some((k, _)) if self.mouse.shift => {
                self.send(Control::Poke(k, dir * self.panel.poke_impulse));
            }
            Some((k, _)) => self.send(Control::Select(Some(k))),
            None if !self.mouse.shift => self.send(Control::Select(None)),
            None => {}
        }
    }

    /// Takes what the simulation published, runs the script, draws.
    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        {
            let mut shared = self.shared.lock().expect("no poison");
            if let Some((g, f)) = shared.frame.take() {
                self.generation = g;
                self.frame = f;
            }
            shared.want_frame = true;
            self.stats = shared.stats.clone();
        }
        self.run_script(event_loop);
        self.layers.selected = self.stats.selected;
        let camera = self.camera.view();
        self.gpu.draw(&self.frame, &camera, self.layers);
        self.capture(event_loop)?;
        let texture = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                return Ok(());
            }
            _ => return Ok(()),
        };
        let view = texture.texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(self.view_format),
            ..Default::default()
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        self.gpu.blit(&mut encoder, &view, self.view_format);
        let mut extra = Vec::new();
        if let Some(egui) = self.egui.as_mut().filter(|_| self.show_panel) {
            let mut actions = Vec::new();
            let hud = panel::Hud {
                stats: &self.stats,
                fps: self.fps,
                adapter: self.gpu.adapter(),
                recording: self.recording.is_some(),
                script_line: self
                    .script
                    .get(self.next_line.saturating_sub(1))
                    .map(|l| l.number),
            };
            extra = egui.paint(
                &self.window,
                &self.device,
                &self.queue,
                &mut encoder,
                &view,
                |ctx| self.panel.show(ctx, &hud, &mut self.layers, &mut actions),
            );
            for a in actions {
                self.act(a);
            }
        }
        self.queue
            .submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
        self.queue.present(texture);
        self.drawn += 1;
        self.update_title();
        Ok(())
    }

    fn act(&mut self, action: panel::Action) {
        match action {
            panel::Action::Control(c) => self.send(c),
            panel::Action::ResetCamera => self.camera.reset(),
            panel::Action::FrameSelection => self.frame_selection(),
            panel::Action::Record => {
                if self.recording.is_some() {
                    self.stop_recording();
                } else {
                    // The folder is the recording's: what an earlier run or
                    // recording wrote there goes, nothing else.
                    let manifest = rainbough::run::folder::RunManifest::new(
                        &self.title,
                        0,
                        0,
                        std::env::args().skip(1).collect(),
                    );
                    let folder = std::fs::create_dir_all(&self.out)
                        .map_err(anyhow::Error::from)
                        .and_then(|()| {
                            rainbough::run::folder::OutputFolder::claim(&self.out, manifest)
                                .map(|(f, _)| f)
                                .map_err(anyhow::Error::from)
                        });
                    let folder = folder
                        .map_err(|e| eprintln!("warning: {e}; the recording is not in a manifest"))
                        .ok();
                    self.recording = Some(Recording {
                        next: 0,
                        started: Instant::now(),
                        folder,
                    });
                }
            }
        }
    }

    fn update_title(&mut self) {
        let span = self.title_at.elapsed().as_secs_f64();
        if span < 1.0 {
            return;
        }
        self.fps = (self.drawn - self.drawn_at_title) as f64 / span;
        self.drawn_at_title = self.drawn;
        self.title_at = Instant::now();
        self.window.set_title(&format!(
            "{}  t = {:.2} s  {:.0} frames/s drawn, {:.0} simulated{}",
            self.title,
            self.stats.time,
            self.fps,
            self.stats.sim_fps,
            if self.stats.paused { "  (paused)" } else { "" }
        ));
    }

    /// Runs the script's lines until one has to wait.
    fn run_script(&mut self, event_loop: &ActiveEventLoop) {
        loop {
            match &self.wait {
                Some(Wait::Time(t)) if self.stats.time < *t => return,
                Some(Wait::Frame(f)) if self.stats.frame < *f => return,
                Some(Wait::Restart(g)) if self.stats.generation <= *g => return,
                Some(Wait::Shot(..)) => return,
                _ => self.wait = None,
            }
            let Some(line) = self.script.get(self.next_line).cloned() else {
                return;
            };
            self.next_line += 1;
            match line.command {
                Command::Wait(s) => {
                    // Half a frame early: the frames land on multiples of
                    // the frame step, which rounding may put just short.
                    let t = self.stats.time + s - 0.5 * self.stats.frame_dt;
                    self.wait = Some(Wait::Time(t));
                }
                Command::Orbit(yaw, pitch) => self.camera.orbit(yaw, pitch),
                Command::Zoom(f) => self.camera.zoom(f),
                Command::Rain(r) => self.send(Control::Rain(r)),
                Command::Wind(w) => self.send(Control::Wind(w, self.stats.gust)),
                Command::Poke(k, j) => self.send(Control::Poke(k, j)),
                Command::Select(k) => self.send(Control::Select(Some(k))),
                Command::Pause => self.send(Control::Pause),
                Command::Play => self.send(Control::Play),
                Command::Step(n) => {
                    self.send(Control::Step(n));
                    self.wait = Some(Wait::Frame(self.stats.frame + n));
                }
                Command::Record => self.act(panel::Action::Record),
                Command::Restart => {
                    self.send(Control::Restart(self.stats.seed));
                    self.wait = Some(Wait::Restart(self.stats.generation));
                }
                Command::Screenshot(path) => {
                    let key = (self.stats.generation, self.stats.frame);
                    self.wait = Some(Wait::Shot(path, key));
                }
                Command::Quit => {
                    event_loop.exit();
                    return;
                }
            }
        }
    }

    /// Saves the pictures asked for: the script's screenshot, P's, the
    /// recording's frame.
    fn capture(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        if let Some(Wait::Shot(path, key)) = &self.wait
            && (self.generation, self.frame.frame) >= *key
        {
            let path = path.clone();
            self.save(&path)?;
            eprintln!("view: wrote {}", path.display());
            self.wait = None;
            self.run_script(event_loop);
        }
        if std::mem::take(&mut self.panel.screenshot) {
            self.shots += 1;
            let path = self.out.join(format!(
                "screenshot_{:03}_t{:.2}.png",
                self.shots, self.frame.time
            ));
            self.save(&path)?;
            eprintln!("view: wrote {}", path.display());
        }
        if let Some(rec) = &mut self.recording {
            let n = rec.next;
            rec.next += 1;
            let name = format!("frames/frame_{n:05}.png");
            if let Some(folder) = &mut rec.folder {
                folder.will_write(&name)?;
            }
            let path = self.out.join(name);
            self.save(&path)?;
        }
        Ok(())
    }

    fn save(&self, path: &Path) -> anyhow::Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot make the folder {}", dir.display()))?;
        }
        let img = self.gpu.read_back()?;
        img.save(path)
            .with_context(|| format!("cannot write the screenshot {}", path.display()))
    }

    /// Ends a recording: rain.mp4 (and rain.gif) from its frames, at the
    /// rate they were drawn, as `run` makes them.
    fn stop_recording(&mut self) {
        let Some(mut rec) = self.recording.take() else {
            return;
        };
        let folder = rec.folder.take();
        self.make_video(&rec);
        // The manifest lists what the recording wrote, the video included.
        if let Some(mut folder) = folder {
            let listed = ["rain.mp4", "rain.gif"]
                .iter()
                .try_for_each(|name| folder.will_write(name));
            if let Err(e) = listed.map_err(anyhow::Error::from).and_then(|()| {
                folder
                    .finish(rainbough::run::folder::RunStatus::Complete, None)
                    .map_err(anyhow::Error::from)
            }) {
                eprintln!("warning: {e}");
            }
        }
    }

    /// rain.mp4 and rain.gif from a recording's frames.
    fn make_video(&self, rec: &Recording) {
        let fps = (rec.next as f64 / rec.started.elapsed().as_secs_f64().max(1e-3))
            .clamp(1.0, self.frame_rate.max(1.0) * 4.0);
        if rec.next == 0 {
            return;
        }
        if !tools::available("ffmpeg") {
            eprintln!(
                "note: {} frames in {}; rain.mp4 needs ffmpeg (apt-get install ffmpeg)",
                rec.next,
                self.out.join("frames").display()
            );
            return;
        }
        match tools::video(&self.out, 0, fps) {
            Ok(made) => {
                for m in made {
                    eprintln!("view: wrote {}", m.display());
                }
            }
            Err(e) => eprintln!("warning: {e}"),
        }
    }

    /// Stops the simulation, writes the tip CSV and prints the summary.
    fn finish(mut self) -> anyhow::Result<()> {
        self.stop_recording();
        let _ = self.controls.send(Control::Quit);
        if let Some(sim) = self.sim.take()
            && sim.join().is_err()
        {
            anyhow::bail!("the simulation's thread failed");
        }
        let wall = self.started.elapsed().as_secs_f64();
        let shared = self.shared.lock().expect("no poison");
        let s = &shared.stats;
        let (w, h) = self.gpu.size();
        eprintln!(
            "view: {} frames drawn in {wall:.1} s, {:.1} frames/s at {w} x {h} on {}; \
             {} frames simulated, {:.1} frames/s while viewing ({:.1} frames/s stepping alone), \
             t = {:.2} s; {} pictures taken from the world, {:.1} ms each",
            self.drawn,
            self.drawn as f64 / wall,
            self.gpu.adapter(),
            s.frames_simulated,
            s.frames_simulated as f64 / wall,
            s.frames_simulated as f64 / s.stepping_s.max(1e-9),
            s.time,
            s.pictures,
            s.pictures_s * 1e3 / s.pictures.max(1) as f64
        );
        if let Some(path) = &self.tip_csv {
            let mut csv = String::from("time_s,leaf,tip_displacement_m\n");
            for (t, k, d) in &shared.tip_log {
                csv.push_str(&format!("{t:.6},{k},{d:.9e}\n"));
            }
            std::fs::write(path, csv)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        if let Some(e) = &shared.failure {
            anyhow::bail!("{e}");
        }
        Ok(())
    }
}

/// The error for a machine without a Vulkan adapter that can draw into
/// the window.
fn no_vulkan(reason: &str) -> anyhow::Error {
    bad_input(format!(
        "no Vulkan adapter for the viewer's window ({reason}); install a GPU driver, or \
         Mesa's software Vulkan: apt-get install mesa-vulkan-drivers"
    ))
}
