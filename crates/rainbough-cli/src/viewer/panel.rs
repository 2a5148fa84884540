//! The viewer's controls and HUD, drawn with egui over the picture:
//! [`Egui`] ties egui to the window (egui-winit) and to wgpu (egui-wgpu);
//! [`Panel`] is what the controls hold between frames and
//! [`Panel::show`] draws them and says what the user asked for.

use std::path::Path;

use rainbough::rain::DropSizes;
use rainbough::render::gpu::Layers;
use winit::window::Window;

use super::sim::{Control, MAX_TIME_SCALE, MIN_TIME_SCALE, PLOT_SECONDS, Stats};

/// Fonts the controls are written in, the first found: egui's own are not
/// built in (to keep the build small), DejaVu Sans is on most Linux
/// desktops (Debian package fonts-dejavu-core).
const FONTS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// The default impulse of a shift-click, N s: a large drop's momentum (a
/// 4 mm drop, 34 mg, at 8.8 m/s).
const POKE_IMPULSE: f64 = 3e-4;

/// egui on the window.
pub struct Egui {
    ctx: egui::Context,
    state: egui_winit::State,
    renderer: egui_wgpu::Renderer,
}

impl Egui {
    /// None (after saying why) when no font is found.
    pub fn new(
        window: &Window,
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
    ) -> Option<Self> {
        let Some(font) = FONTS.iter().find_map(|p| std::fs::read(Path::new(p)).ok()) else {
            eprintln!(
                "note: no DejaVu Sans font found (apt-get install fonts-dejavu-core): the \
                 controls are off; the keys and the mouse work"
            );
            return None;
        };
        let ctx = egui::Context::default();
        let mut fonts = egui::FontDefinitions::empty();
        fonts.font_data.insert(
            "dejavu".into(),
            std::sync::Arc::new(egui::FontData::from_owned(font)),
        );
        for family in [egui::FontFamily::Proportional, egui::FontFamily::Monospace] {
            fonts.families.insert(family, vec!["dejavu".into()]);
        }
        ctx.set_fonts(fonts);
        // A software adapter shades every pixel on the CPU: no soft shadow
        // around the panel, and no dithering of its gradients.
        ctx.all_styles_mut(|style| style.visuals.window_shadow = egui::Shadow::NONE);
        let state = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            window,
            Some(window.scale_factor() as f32),
            None,
            None,
        );
        let renderer =
            egui_wgpu::Renderer::new(device, format, egui_wgpu::RendererOptions::default());
        Some(Self {
            ctx,
            state,
            renderer,
        })
    }

    /// Whether egui takes the event (a click on the controls).
    pub fn on_event(&mut self, window: &Window, event: &winit::event::WindowEvent) -> bool {
        self.state.on_window_event(window, event).consumed
    }

    /// Runs `ui` and records the controls onto `target`; returns command
    /// buffers to submit before the encoder's.
    pub fn paint(
        &mut self,
        window: &Window,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        mut ui: impl FnMut(&egui::Context),
    ) -> Vec<wgpu::CommandBuffer> {
        let input = self.state.take_egui_input(window);
        let out = self.ctx.run_pass(input, |ctx| ui(ctx));
        self.state
            .handle_platform_output(window, out.platform_output);
        let jobs = self.ctx.tessellate(out.shapes, out.pixels_per_point);
        for (id, deltas) in &out.textures_delta.set {
            for delta in deltas {
                self.renderer.update_texture(device, queue, *id, delta);
            }
        }
        let size = window.inner_size();
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [size.width, size.height],
            pixels_per_point: out.pixels_per_point,
        };
        let buffers = self
            .renderer
            .update_buffers(device, queue, encoder, &jobs, &screen);
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("controls"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: target,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Load,
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                })
                .forget_lifetime();
            self.renderer.render(&mut pass, &jobs, &screen);
        }
        for id in &out.textures_delta.free {
            self.renderer.free_texture(id);
        }
        buffers
    }
}

/// What the HUD reads.
pub struct Hud<'a> {
    pub stats: &'a Stats,
    /// Frames drawn per second.
    pub fps: f64,
    pub adapter: &'a str,
    pub recording: bool,
    /// The script's line running now.
    pub script_line: Option<usize>,
}

/// What the user asked for in the controls.
pub enum Action {
    Control(Control),
    ResetCamera,
    FrameSelection,
    Record,
}

/// The controls' values between frames.
pub struct Panel {
    rain_mm_h: f64,
    wind: [f64; 3],
    gust: f64,
    sizes: DropSizes,
    seed: u64,
    time_scale: f64,
    /// Shift-click's impulse, N s.
    pub poke_impulse: f64,
    /// P or the button: a screenshot is due.
    pub screenshot: bool,
    /// The restart the seed was read from.
    generation: Option<u64>,
    /// A slider is being dragged: its value is the user's, not the
    /// simulation's.
    held: bool,
}

impl Panel {
    pub fn new(stats: &Stats) -> Self {
        let mut p = Self {
            rain_mm_h: 0.0,
            wind: [0.0; 3],
            gust: 0.0,
            sizes: DropSizes::default(),
            seed: 0,
            time_scale: 1.0,
            poke_impulse: POKE_IMPULSE,
            screenshot: false,
            generation: None,
            held: false,
        };
        p.sync(stats);
        p
    }

    /// The values in force in the simulation (a script, a restart or the
    /// time scale lowered change them too).
    fn sync(&mut self, s: &Stats) {
        if self.generation != Some(s.generation) {
            self.seed = s.seed;
            self.generation = Some(s.generation);
        }
        self.rain_mm_h = s.rain_mm_h;
        self.wind = s.wind.to_array();
        self.gust = s.gust;
        self.sizes = s.sizes.clone();
        self.time_scale = s.time_scale;
    }

    pub fn show(
        &mut self,
        ctx: &egui::Context,
        hud: &Hud,
        layers: &mut Layers,
        actions: &mut Vec<Action>,
    ) {
        let s = hud.stats;
        // Before the simulation's first report the stats are empty.
        if !self.held && s.frame_dt > 0.0 {
            self.sync(s);
        }
        self.held = false;
        egui::Window::new("rainbough")
            .default_pos([12.0, 12.0])
            .default_width(300.0)
            .show(ctx, |ui| {
                self.hud(ui, hud);
                ui.separator();
                self.controls(ui, hud, layers, actions);
                ui.separator();
                Self::selection(ui, s);
            });
    }

    fn hud(&self, ui: &mut egui::Ui, hud: &Hud) {
        let s = hud.stats;
        ui.label(format!(
            "t = {:.2} s (frame {}){}",
            s.time,
            s.frame,
            if s.paused { ", paused" } else { "" }
        ));
        ui.label(format!(
            "{:.0} frames/s drawn, {:.0} simulated, time x {}",
            hud.fps,
            s.sim_fps,
            scale_name(s.time_scale)
        ));
        if s.behind {
            ui.colored_label(
                egui::Color32::from_rgb(230, 160, 60),
                "the simulation cannot keep up: time scale lowered",
            );
        }
        if let Some(e) = &s.error {
            ui.colored_label(egui::Color32::from_rgb(230, 90, 90), e);
        }
        ui.label(format!(
            "drops: {} in the air, {} on leaves",
            s.drops_in_air, s.drops_on_leaves
        ));
        let e = &s.events;
        ui.label(format!(
            "drops: {} spawned, {} landed on leaves, {} splashed off wood, {} fell below",
            e.spawned, e.landed, e.splashed, e.fallen
        ));
        let l = &s.ledger;
        ui.label(format!(
            "water, mL: spawned {:.3}, air {:.3}, leaves {:.3}, hanging {:.3}, splashed {:.3}, fallen {:.3}",
            l.spawned * 1e6,
            l.in_air * 1e6,
            l.on_leaves * 1e6,
            l.hanging * 1e6,
            l.splashed * 1e6,
            l.fallen * 1e6
        ));
        egui::CollapsingHeader::new("stage timings, ms a frame").show(ui, |ui| {
            let t = &s.stages;
            for (name, v) in [
                ("rain", t.rain),
                ("collide", t.collide),
                ("impacts", t.impacts),
                ("water", t.water),
                ("forces", t.forces),
                ("integrate", t.integrate),
                ("refit", t.refit),
                ("maps", t.maps),
                ("total", t.total()),
            ] {
                ui.monospace(format!("{name:>10} {:8.3}", v * 1e3));
            }
        });
        ui.label(format!(
            "picture taken from the world in {:.1} ms",
            s.picture_s * 1e3
        ));
        egui::CollapsingHeader::new("model (read-only)").show(ui, |ui| {
            for line in s.model.lines() {
                ui.monospace(line);
            }
        });
        ui.small(hud.adapter);
        if let Some(n) = hud.script_line {
            ui.small(format!("script line {n}"));
        }
    }

    fn controls(
        &mut self,
        ui: &mut egui::Ui,
        hud: &Hud,
        layers: &mut Layers,
        actions: &mut Vec<Action>,
    ) {
        let s = hud.stats;
        let mut send = |c| actions.push(Action::Control(c));
        ui.horizontal(|ui| {
            if ui.button(if s.paused { "play" } else { "pause" }).clicked() {
                send(if s.paused {
                    Control::Play
                } else {
                    Control::Pause
                });
            }
            if ui.button("step").clicked() {
                send(Control::Step(1));
            }
            if ui.button("restart").clicked() {
                send(Control::Restart(self.seed));
            }
            ui.label("seed");
            ui.add(egui::DragValue::new(&mut self.seed));
        });
        let scale = ui.add(
            egui::Slider::new(&mut self.time_scale, MIN_TIME_SCALE..=MAX_TIME_SCALE)
                .logarithmic(true)
                .text("time scale"),
        );
        self.held |= scale.dragged();
        if scale.changed() {
            send(Control::TimeScale(self.time_scale));
        }
        let rain = ui.add(
            egui::Slider::new(&mut self.rain_mm_h, 0.0..=300.0)
                .text("rain, mm/h")
                .logarithmic(true)
                .smallest_positive(0.1),
        );
        self.held |= rain.dragged();
        if rain.drag_stopped() || (rain.changed() && !rain.dragged()) {
            send(Control::Rain(self.rain_mm_h));
        }
        let mut wind = false;
        for (k, name) in ["wind x, m/s", "wind y, m/s", "wind z, m/s"]
            .iter()
            .enumerate()
        {
            let r = ui.add(egui::Slider::new(&mut self.wind[k], -20.0..=20.0).text(*name));
            self.held |= r.dragged();
            wind |= r.drag_stopped() || (r.changed() && !r.dragged());
        }
        let r = ui.add(egui::Slider::new(&mut self.gust, 0.0..=10.0).text("gusts, m/s"));
        self.held |= r.dragged();
        wind |= r.drag_stopped() || (r.changed() && !r.dragged());
        if wind {
            send(Control::Wind(glam::DVec3::from_array(self.wind), self.gust));
        }
        let mut sizes = Vec::new();
        match &mut self.sizes {
            DropSizes::Fixed { diameter_mm } => {
                sizes.push(
                    ui.add(egui::Slider::new(diameter_mm, 0.5..=5.8).text("drop diameter, mm")),
                );
            }
            DropSizes::MarshallPalmer { min_mm, max_mm }
            | DropSizes::Uniform { min_mm, max_mm } => {
                sizes.push(ui.add(egui::Slider::new(min_mm, 0.1..=5.0).text("smallest drop, mm")));
                sizes.push(ui.add(egui::Slider::new(max_mm, 0.6..=8.0).text("largest drop, mm")));
            }
        }
        self.held |= sizes.iter().any(egui::Response::dragged);
        let sizes_changed = sizes
            .iter()
            .any(|r| r.drag_stopped() || (r.changed() && !r.dragged()));
        if sizes_changed {
            send(Control::Sizes(self.sizes.clone()));
        }
        ui.label(format!("preset sizes: {}", sizes_name(&self.sizes)));
        ui.horizontal_wrapped(|ui| {
            ui.checkbox(&mut layers.streaks, "streaks");
            ui.checkbox(&mut layers.wet, "wet traces");
            ui.checkbox(&mut layers.water, "water");
            ui.checkbox(&mut layers.bark, "bark");
            ui.checkbox(&mut layers.leaves, "leaves");
        });
        ui.horizontal(|ui| {
            if ui.button("screenshot (P)").clicked() {
                self.screenshot = true;
            }
            if ui
                .button(if hud.recording {
                    "stop recording"
                } else {
                    "record"
                })
                .clicked()
            {
                actions.push(Action::Record);
            }
            if ui.button("reset camera (R)").clicked() {
                actions.push(Action::ResetCamera);
            }
            if ui.button("frame (F)").clicked() {
                actions.push(Action::FrameSelection);
            }
        });
        ui.add(
            egui::Slider::new(&mut self.poke_impulse, 1e-5..=1e-2)
                .logarithmic(true)
                .text("poke, N s (shift-click)"),
        );
    }

    fn selection(ui: &mut egui::Ui, s: &Stats) {
        let Some(k) = s.selected else {
            ui.label("click a leaf to select it, shift-click to poke it");
            return;
        };
        let w = &s.selected_water;
        ui.label(format!(
            "leaf {k} of {}: {} drops, {:.1} mg hanging, {} wet cells",
            s.leaves,
            w.drops,
            w.hanging_mass * 1e6,
            w.wet_cells
        ));
        let last = s.tip.back().map_or(0.0, |p| p[1]);
        ui.label(format!("tip displacement {:.2} mm", last * 1e3));
        tip_plot(ui, s);
    }
}

/// The selected leaf's tip displacement over the last seconds.
fn tip_plot(ui: &mut egui::Ui, s: &Stats) {
    let (response, painter) =
        ui.allocate_painter(egui::vec2(ui.available_width(), 90.0), egui::Sense::hover());
    let rect = response.rect;
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(24));
    let top = s.tip.iter().map(|p| p[1]).fold(1e-6, f64::max);
    let t1 = s.time;
    let t0 = t1 - PLOT_SECONDS;
    let points: Vec<egui::Pos2> = s
        .tip
        .iter()
        .map(|p| {
            let x = rect.left() + rect.width() * ((p[0] - t0) / PLOT_SECONDS) as f32;
            let y = rect.bottom() - rect.height() * (p[1] / top) as f32;
            egui::pos2(x, y)
        })
        .collect();
    painter.add(egui::Shape::line(
        points,
        egui::Stroke::new(1.5, egui::Color32::from_rgb(120, 200, 255)),
    ));
    painter.text(
        rect.left_top() + egui::vec2(4.0, 2.0),
        egui::Align2::LEFT_TOP,
        format!("{:.2} mm", top * 1e3),
        egui::FontId::proportional(11.0),
        egui::Color32::GRAY,
    );
    painter.text(
        rect.left_bottom() + egui::vec2(4.0, -2.0),
        egui::Align2::LEFT_BOTTOM,
        format!("last {PLOT_SECONDS:.0} s"),
        egui::FontId::proportional(11.0),
        egui::Color32::GRAY,
    );
}

fn scale_name(s: f64) -> String {
    if s >= 1.0 {
        format!("{s:.2}")
    } else {
        format!("1/{:.0}", 1.0 / s)
    }
}

fn sizes_name(s: &DropSizes) -> &'static str {
    match s {
        DropSizes::Fixed { .. } => "fixed",
        DropSizes::MarshallPalmer { .. } => "Marshall-Palmer",
        DropSizes::Uniform { .. } => "uniform",
    }
}
