//! Scenes: what to simulate, as a TOML file users read and write by hand
//! (`docs/scene-format.md` documents every field), and the built-in
//! scenes.
//!
//! [`Scene`] is the file; [`Scene::from_toml`] parses it, refusing unknown
//! fields; [`Scene::validate`] checks numbers and limits before anything is
//! allocated; `crate::world::World::build` turns it into a simulation.

pub mod builtin;
mod validate;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::leaf::LeafParams;
use crate::mesh::MeshImport;
use crate::param::{ParamError, check, non_negative, positive};
use crate::rain::{DragModel, RainParams, Schedule};
use crate::rod::{DampingModel, Integrator, RodMaterial};
use crate::skeleton::SkeletonParams;
use crate::skeleton::procedural::{PetiolePlacement, ProceduralBranch};
use crate::water::WaterParams;

// The model enums live with the subsystem that uses them.
pub use crate::collide::impact::ImpactModel;
pub use crate::water::{PressureModel, RetentionModel};

/// Most leaves a scene may have.
pub const MAX_LEAVES: usize = 100_000;

/// Scenes whose estimated memory exceeds this are refused before any
/// allocation: the project's machines have 24 GiB.
pub const MAX_MEMORY_BYTES: u64 = 16 << 30;

/// Errors of scene files.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene {path}: {reason}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        reason: std::io::Error,
    },
    /// The TOML is malformed, a field is unknown or has the wrong type.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// File.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong, and the nearest valid field name if unknown.
        message: String,
    },
    /// A value is out of range.
    #[error("{path}: {field} = {value}: expected {expected}")]
    Invalid {
        /// File.
        path: String,
        /// Dotted field path.
        field: String,
        /// The value.
        value: String,
        /// What is allowed.
        expected: String,
    },
    /// No built-in scene has that name.
    #[error("no built-in scene {name:?} (built-in scenes: {known})")]
    UnknownBuiltin {
        /// Name asked for.
        name: String,
        /// Names that exist.
        known: String,
    },
}

/// The model preset (SPEC.md section 9).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// What measurement supports (default).
    #[default]
    Physical,
    /// Every choice as the paper made it.
    Paper,
}

/// The `physical` preset: what measurement supports (SPEC.md section 9).
pub const PHYSICAL: ResolvedModel = ResolvedModel {
    preset: Preset::Physical,
    integrator: Integrator::Ros34,
    back_spring_ratio: 0.0,
    impact: ImpactModel::Physical,
    pressure: PressureModel::Physical,
    retention: RetentionModel::Furmidge,
    damping: DampingModel::AlongSprings,
    drag: DragModel::Terminal,
    rain_schedule: Schedule::RainRate,
};

/// The `paper` preset: every choice as the paper made it (SPEC.md
/// section 9).
pub const PAPER: ResolvedModel = ResolvedModel {
    preset: Preset::Paper,
    integrator: Integrator::SymplecticEuler,
    back_spring_ratio: 0.5,
    impact: ImpactModel::Paper,
    pressure: PressureModel::Paper,
    retention: RetentionModel::Constant,
    damping: DampingModel::Mass,
    drag: DragModel::None,
    rain_schedule: Schedule::DropCount,
};

impl Preset {
    /// Every choice of the preset, for the fields a scene leaves unset.
    #[must_use]
    pub const fn choices(self) -> &'static ResolvedModel {
        match self {
            Self::Physical => &PHYSICAL,
            Self::Paper => &PAPER,
        }
    }

    /// The name used in files and on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Physical => "physical",
            Self::Paper => "paper",
        }
    }
}

/// Longest scene name, characters.
pub const MAX_NAME_CHARS: usize = 200;

/// The state the rods start in (SPEC.md section 2, "Rest state").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StartState {
    /// Rest lengths chosen so that the modelled shape is the static
    /// equilibrium under gravity and the leaves' weight: nothing moves
    /// until rain falls.
    #[default]
    SagFree,
    /// The modelled shape is the unloaded one: the branch sags at t = 0.
    Rest,
}

impl StartState {
    /// Every start state.
    pub const ALL: [Self; 2] = [Self::SagFree, Self::Rest];

    /// The name used in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::SagFree => "sag-free",
            Self::Rest => "rest",
        }
    }

    /// Parses a name as written by [`StartState::name`].
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// Model choices; unset ones follow the preset.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelChoices {
    /// Rod integrator (physical: ros34; paper: symplectic-euler,
    /// the explicit Euler of mass-spring animation: the literal forward
    /// Euler, `explicit-euler`, amplifies every undamped oscillation at any
    /// step).
    pub integrator: Option<Integrator>,
    /// Back spring ratio (physical: 0; paper: 0.5).
    pub back_spring_ratio: Option<f64>,
    /// Impact model, used by the rain stage (physical or paper).
    pub impact: Option<ImpactModel>,
    /// Pressure model, used by the water stage (physical or paper).
    pub pressure: Option<PressureModel>,
    /// Retention model, used by the water stage (physical: furmidge;
    /// paper: constant).
    pub retention: Option<RetentionModel>,
    /// Rod damping, for materials that do not set theirs (physical:
    /// along-springs, Kelvin-Voigt; paper: mass, the paper's diagonal
    /// damping matrix D).
    pub damping: Option<DampingModel>,
    /// Air drag on falling drops (physical: terminal, calibrated to Gunn
    /// and Kinzer; paper: none, Newton with gravity alone).
    pub drag: Option<DragModel>,
}

/// The model choices after applying the preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResolvedModel {
    /// Preset.
    pub preset: Preset,
    /// Rod integrator.
    pub integrator: Integrator,
    /// Back spring ratio.
    pub back_spring_ratio: f64,
    /// Impact model.
    pub impact: ImpactModel,
    /// Pressure model.
    pub pressure: PressureModel,
    /// Retention model.
    pub retention: RetentionModel,
    /// Rod damping model.
    pub damping: DampingModel,
    /// Air drag on falling drops.
    pub drag: DragModel,
    /// What the rain's normal curve shapes (from `rain.schedule`).
    pub rain_schedule: Schedule,
}

/// Where the branch comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "lowercase")]
pub enum BranchSource {
    /// Grown procedurally.
    Procedural(ProceduralBranch),
    /// From a mesh file.
    Mesh(MeshBranch),
}

impl Default for BranchSource {
    fn default() -> Self {
        Self::Procedural(ProceduralBranch::default())
    }
}

/// A branch from a mesh file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshBranch {
    /// OBJ file, relative to the scene file.
    pub file: PathBuf,
    /// Conventions of the file.
    #[serde(default)]
    pub import: MeshImport,
    /// Skeleton extraction.
    #[serde(default)]
    pub skeleton: SkeletonParams,
}

/// The branch section of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BranchSection {
    /// Where the branch comes from (default: procedural).
    pub source: BranchSource,
    /// Sides of the bark tubes of procedural branches (default: 10).
    pub bark_sides: usize,
    /// Sides of the petiole tubes (default: 6).
    pub petiole_sides: usize,
    /// Petioles, one per leaf.
    pub petioles: PetiolePlacement,
}

impl Default for BranchSection {
    fn default() -> Self {
        Self {
            source: BranchSource::default(),
            bark_sides: 10,
            petiole_sides: 6,
            petioles: PetiolePlacement::default(),
        }
    }
}

/// A scripted poke: an impulse at a time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Poke {
    /// When, s.
    pub time: f64,
    /// Which leaf (its centre is poked); counts from 0.
    pub leaf: usize,
    /// Impulse, N s, world axes (z up).
    pub impulse: [f64; 3],
}

/// Simulation settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSection {
    /// Simulated time, s (default: 2).
    pub duration: f64,
    /// Frames per simulated second (default: 30).
    pub frame_rate: f64,
    /// Steps per frame of the whole simulation: rods, rain, water
    /// (default: the integrator's own, [`Integrator::steps_per_frame`]:
    /// 2 for ROS34, 4 for the others; explicit integrators substep the
    /// rods further as they need). At 30 frames a second, ROS34's 2 steps
    /// keep an 8 Hz mode's frequency within 0.3 % and ROS2's 4 within 0.8
    /// %, with under 0.007 of damping ratio (docs/rod-model.md); BDF2
    /// needs 8 steps for 1.6 %; backward Euler damps motions with `omega
    /// h` near 1 and needs far more steps to let leaves ring. See
    /// [`Scene::steps_per_frame`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps_per_frame: Option<usize>,
    /// Seed of every random choice (default: 1).
    pub seed: u64,
    /// The state the rods start in (default: sag-free: the modelled shape
    /// is the shape under gravity; `rest`: unloaded, so the branch sags at
    /// t = 0 as in the paper).
    pub start: StartState,
    /// Gravity, m/s^2, z up (default: [0, 0, -9.81]).
    pub gravity: [f64; 3],
    /// Scripted pokes (default: none).
    pub pokes: Vec<Poke>,
}

impl Default for SimulationSection {
    fn default() -> Self {
        Self {
            duration: 2.0,
            frame_rate: 30.0,
            steps_per_frame: None,
            seed: 1,
            start: StartState::SagFree,
            gravity: [0.0, 0.0, -9.81],
            pokes: Vec::new(),
        }
    }
}

/// Camera, for rendering.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSection {
    /// Position, m (default: none, framed from the scene's bounds).
    pub position: Option<[f64; 3]>,
    /// Point looked at, m (default: none, the scene's centre).
    pub look_at: Option<[f64; 3]>,
    /// Horizontal field of view, degrees (default: 40).
    pub fov_deg: f64,
    /// Image width, pixels (default: 800, as in the paper).
    pub width: u32,
    /// Image height, pixels (default: 600).
    pub height: u32,
    /// Lens aperture for focal blur in POV-Ray's final quality, m; 0 a
    /// pinhole, everything sharp (default: 0; the `closeup` scene: 4 mm).
    pub aperture: f64,
    /// The point in focus, m (default: none, `look_at`).
    pub focus: Option<[f64; 3]>,
}

impl Default for CameraSection {
    fn default() -> Self {
        Self {
            position: None,
            look_at: None,
            fov_deg: 40.0,
            width: 800,
            height: 600,
            aperture: 0.0,
            focus: None,
        }
    }
}

/// How the renderers draw the water on the leaves (`render.water`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WaterRoute {
    /// Each renderer's own: the previews shade the water from the leaf
    /// maps, POV-Ray draws analytic caps (default).
    #[default]
    Auto,
    /// Analytic caps of the drops and their tails, everywhere.
    Caps,
    /// The paper's route everywhere: the water surface from each leaf's
    /// height and normal maps (SPEC.md section 6), heights scaled by omega
    /// or lambda^kappa.
    Maps,
}

impl WaterRoute {
    /// Every route, in the order the docs list them.
    pub const ALL: [Self; 3] = [Self::Auto, Self::Caps, Self::Maps];

    /// The name in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Caps => "caps",
            Self::Maps => "maps",
        }
    }
}

/// Rendering choices that are not the camera's or the lights'.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSection {
    /// How the water on the leaves is drawn (default: "auto").
    pub water: WaterRoute,
}

/// A light, for rendering.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    /// Position, m.
    pub position: [f64; 3],
    /// Colour, linear RGB (default: white).
    #[serde(default = "white")]
    pub colour: [f64; 3],
}

fn white() -> [f64; 3] {
    [1.0, 1.0, 1.0]
}

/// Output settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSection {
    /// Output folder, relative to the scene file's folder (default: "out";
    /// `run --out DIR` overrides it, relative to the working directory).
    pub dir: PathBuf,
    /// Write the deformed meshes as OBJ every this many frames; 0 never
    /// (default: 1).
    pub obj_every: usize,
    /// Write the animation as binary glTF, `anim.glb` (default: true).
    pub gltf: bool,
    /// Give each leaf of `anim.glb` the wet look of the last frame: its
    /// own colour texture, the dry colour blended toward the wet one where
    /// water has been. glTF cannot animate a texture, so the look is the
    /// run's end for every frame (default: false, every leaf of a kind
    /// shares the dry texture).
    pub gltf_wet_textures: bool,
    /// USD export of the animation: "ascii" writes `anim.usda` and its
    /// textures into `textures/`, "off" nothing (default: "ascii").
    pub usd: UsdFormat,
    /// Save the run's state into `checkpoint.bin` every this many
    /// simulated seconds, for `rainbough resume`; 0 never (default: 1).
    pub checkpoint_every: f64,
}

impl Default for OutputSection {
    fn default() -> Self {
        Self {
            dir: PathBuf::from("out"),
            obj_every: 1,
            gltf: true,
            gltf_wet_textures: false,
            usd: UsdFormat::Ascii,
            checkpoint_every: 1.0,
        }
    }
}

/// How the run writes USD.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UsdFormat {
    /// USD's text format, `anim.usda` (default).
    #[default]
    Ascii,
    /// No USD file.
    Off,
}

impl UsdFormat {
    /// Every format, in the order the docs list them.
    pub const ALL: [Self; 2] = [Self::Ascii, Self::Off];

    /// The name in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Ascii => "ascii",
            Self::Off => "off",
        }
    }

    /// The format of a name, if it is one.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// A scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// A name for summaries.
    pub name: String,
    /// Model preset (default: physical).
    pub preset: Preset,
    /// Single choices overriding the preset.
    pub model: ModelChoices,
    /// The branch.
    pub branch: BranchSection,
    /// Material of the wood.
    pub wood: RodMaterial,
    /// Material of the petioles.
    pub petiole: RodMaterial,
    /// Kinds of leaves.
    pub leaves: Vec<LeafParams>,
    /// Rain.
    pub rain: RainParams,
    /// Water on leaves.
    pub water: WaterParams,
    /// Simulation settings.
    pub simulation: SimulationSection,
    /// Camera.
    pub camera: CameraSection,
    /// Lights (default: one sun-like light).
    pub lights: Vec<Light>,
    /// Rendering choices.
    pub render: RenderSection,
    /// Output.
    pub output: OutputSection,
    /// Where relative paths in the scene start (the scene file's folder).
    #[serde(skip)]
    pub base_dir: PathBuf,
}

/// Default petiole tissue: softer than wood and, as measured on real
/// petioles, far easier to twist than to bend (Vogel 1992 reports
/// twist-to-bend ratios EI/GJ of 13 to 100).
#[must_use]
pub fn default_petiole_material() -> RodMaterial {
    RodMaterial {
        youngs_modulus: 0.3e9,
        poisson_ratio: 0.3,
        shear_modulus: Some(0.01e9),
        density: 1000.0,
        damping_ratio: 0.08,
        damping_model: None,
    }
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            name: "scene".into(),
            preset: Preset::Physical,
            model: ModelChoices::default(),
            branch: BranchSection::default(),
            wood: RodMaterial::default(),
            petiole: default_petiole_material(),
            leaves: vec![LeafParams::default()],
            rain: RainParams::default(),
            water: WaterParams::default(),
            simulation: SimulationSection::default(),
            camera: CameraSection::default(),
            lights: vec![Light {
                position: [2.0, -3.0, 5.0],
                colour: white(),
            }],
            render: RenderSection::default(),
            output: OutputSection::default(),
            base_dir: PathBuf::from("."),
        }
    }
}

/// Levenshtein distance, for "did you mean".
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Adds "did you mean" to serde's unknown-field messages.
fn suggest(message: &str) -> String {
    // Serde speaks Rust; users read numbers.
    let message = &message
        .replace("expected usize", "expected a whole number >= 0")
        .replace("expected u64", "expected a whole number >= 0")
        .replace("expected u32", "expected a whole number >= 0")
        .replace("expected f64", "expected a number");
    if message.contains("wanted exactly 1 element") {
        return format!(
            "{message} (a branch has one source: give either [branch.source.procedural] or [branch.source.mesh])"
        );
    }
    // serde: "unknown field `x`, expected one of `a`, `b`" or "expected `a` or `b`".
    let Some(rest) = message.strip_prefix("unknown field `") else {
        return message.to_string();
    };
    let Some(end) = rest.find('`') else {
        return message.to_string();
    };
    let field = &rest[..end];
    let candidates: Vec<&str> = rest[end + 1..].split('`').skip(1).step_by(2).collect();
    match candidates.iter().min_by_key(|c| edit_distance(field, c)) {
        Some(best) if edit_distance(field, best) <= 3 => {
            format!("{message} (did you mean `{best}`?)")
        }
        _ => message.to_string(),
    }
}

/// The commented starter scene `rainbough init` writes: every default,
/// explained.
pub const STARTER: &str = include_str!("starter.toml");

impl Scene {
    /// Reads and parses a scene file; relative paths in it resolve from its
    /// folder.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|reason| SceneError::Io {
            path: path.display().to_string(),
            reason,
        })?;
        let mut scene = Self::from_toml(&text, &path.display().to_string())?;
        scene.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        if scene.base_dir.as_os_str().is_empty() {
            scene.base_dir = PathBuf::from(".");
        }
        Ok(scene)
    }

    /// Parses TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, SceneError> {
        toml::from_str::<Self>(text).map_err(|e| {
            let (line, column) = e
                .span()
                .map(|s| {
                    let before = &text[..s.start.min(text.len())];
                    let line = before.matches('\n').count() + 1;
                    let column = before
                        .rfind('\n')
                        .map_or(before.len(), |i| before.len() - i - 1)
                        + 1;
                    (line, column)
                })
                .unwrap_or((1, 1));
            SceneError::Parse {
                path: origin.to_string(),
                line,
                column,
                message: suggest(e.message()),
            }
        })
    }

    /// The scene as TOML.
    #[must_use]
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("scenes serialise")
    }

    /// The model choices after the preset.
    #[must_use]
    pub fn resolved_model(&self) -> ResolvedModel {
        let preset = self.preset.choices();
        let m = &self.model;
        ResolvedModel {
            preset: self.preset,
            integrator: m.integrator.unwrap_or(preset.integrator),
            back_spring_ratio: m.back_spring_ratio.unwrap_or(preset.back_spring_ratio),
            impact: m.impact.unwrap_or(preset.impact),
            pressure: m.pressure.unwrap_or(preset.pressure),
            retention: m.retention.unwrap_or(preset.retention),
            damping: m.damping.unwrap_or(preset.damping),
            drag: m.drag.unwrap_or(preset.drag),
            rain_schedule: self.rain.schedule.unwrap_or(preset.rain_schedule),
        }
    }

    /// Steps a frame: `simulation.steps_per_frame`, or the resolved
    /// integrator's own ([`Integrator::steps_per_frame`]).
    #[must_use]
    pub fn steps_per_frame(&self) -> usize {
        self.simulation
            .steps_per_frame
            .unwrap_or_else(|| self.resolved_model().integrator.steps_per_frame())
    }

    /// Total number of leaves.
    #[must_use]
    pub fn leaf_count(&self) -> usize {
        self.leaves.iter().map(|k| k.count).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_round_trips_through_toml() {
        let s = Scene::default();
        let text = s.to_toml();
        let back = Scene::from_toml(&text, "x").unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn the_starter_scene_is_the_default_scene() {
        // Docs and defaults must agree: the commented starter file lists
        // every default.
        let s = Scene::from_toml(STARTER, "starter.toml").unwrap();
        assert_eq!(s, Scene::default());
    }

    #[test]
    fn unknown_field_gets_a_suggestion_and_a_position() {
        let err =
            Scene::from_toml("name = \"a\"\n[simulation]\ndurtion = 3\n", "s.toml").unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("s.toml:3:1:"), "{msg}");
        assert!(msg.contains("did you mean `duration`"), "{msg}");
    }

    #[test]
    fn type_errors_speak_plainly() {
        let msg = Scene::from_toml("[[leaves]]\ncount = -1\n", "s.toml")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("a whole number >= 0"), "{msg}");
    }

    #[test]
    fn presets_resolve() {
        let paper = Scene {
            preset: Preset::Paper,
            ..Scene::default()
        };
        assert_eq!(
            paper.resolved_model().integrator,
            Integrator::SymplecticEuler
        );
        let mut over = paper.clone();
        over.model.integrator = Some(Integrator::BackwardEuler);
        assert_eq!(over.resolved_model().integrator, Integrator::BackwardEuler);
        assert_eq!(over.resolved_model().impact, ImpactModel::Paper);
        assert_eq!(
            Scene::default().resolved_model().retention,
            RetentionModel::Furmidge
        );
    }

    /// A value at a dotted path (`leaves[0].count`) of a JSON tree.
    fn at<'a>(v: &'a serde_json::Value, path: &str) -> Option<&'a serde_json::Value> {
        path.split('.')
            .filter(|k| !k.is_empty())
            .try_fold(v, |v, key| match key.strip_suffix("[0]") {
                Some(k) => v.get(k)?.get(0),
                None => v.get(key),
            })
    }

    /// A documented default that is a plain number or a quoted string,
    /// as JSON; none for prose ("none (the preset's)") and lists.
    fn plain(cell: &str) -> Option<serde_json::Value> {
        let cell = cell.trim();
        if let Some(q) = cell.strip_prefix("`\"").and_then(|c| c.strip_suffix("\"`")) {
            return Some(serde_json::Value::String(q.to_string()));
        }
        let x: f64 = cell.parse().ok()?;
        Some(serde_json::json!(x))
    }

    fn same(doc: &serde_json::Value, code: &serde_json::Value) -> bool {
        match (doc.as_f64(), code.as_f64()) {
            (Some(a), Some(b)) => a == b,
            _ => doc == code,
        }
    }

    #[test]
    fn the_defaults_in_the_scene_format_doc_are_the_codes() {
        // Every table row of docs/scene-format.md whose default is a plain
        // number or string is compared with `Scene::default()` serialised
        // (and the `[model]` table's two columns with the preset tables).
        let doc = include_str!("../../../../docs/scene-format.md");
        let scene = serde_json::to_value(Scene::default()).unwrap();
        let presets = [
            ("physical", serde_json::to_value(&PHYSICAL).unwrap()),
            ("paper", serde_json::to_value(&PAPER).unwrap()),
        ];
        let mut tables: Vec<String> = vec![String::new()];
        let mut columns: Vec<String> = Vec::new();
        let (mut compared, mut wrong) = (0, Vec::new());
        for line in doc.lines() {
            if line.starts_with('#') {
                // `[branch.source.procedural]`, `[[leaves]]`: the tables the
                // section's rows belong to ("Top level": the scene itself).
                tables = line
                    .split('`')
                    .skip(1)
                    .step_by(2)
                    .filter(|t| t.starts_with('['))
                    .map(|t| {
                        let name = t.trim_matches(|c| c == '[' || c == ']');
                        if t.starts_with("[[") {
                            format!("{name}[0]")
                        } else {
                            name.to_string()
                        }
                    })
                    .collect();
                if line.contains("Top level") {
                    tables = vec![String::new()];
                }
                columns.clear();
                continue;
            }
            let Some(row) = line.strip_prefix('|') else {
                columns.clear();
                continue;
            };
            let cells: Vec<&str> = row
                .trim_end_matches('|')
                .split('|')
                .map(str::trim)
                .collect();
            if columns.is_empty() {
                columns = cells.iter().map(|c| c.to_string()).collect();
                continue;
            }
            if cells[0].starts_with("---") {
                continue;
            }
            let field = cells[0].trim_matches('`');
            for (column, cell) in columns.iter().zip(&cells).skip(1) {
                let Some(value) = plain(cell) else { continue };
                let found = match column.as_str() {
                    "physical" | "paper" => presets
                        .iter()
                        .find(|(name, _)| name == column)
                        .and_then(|(_, p)| at(p, field)),
                    // A field may be written as its full path
                    // (`camera.fov_deg`, `lights[].colour`).
                    "default" => tables
                        .iter()
                        .map(|t| format!("{t}.{field}"))
                        .chain([field.replace("[]", "[0]")])
                        .find_map(|path| at(&scene, &path)),
                    table if tables.iter().any(|t| t == table) => {
                        at(&scene, &format!("{table}.{field}"))
                    }
                    _ => continue,
                };
                // A table the default scene does not have (a mesh branch).
                if found.is_none()
                    && column == "default"
                    && tables.iter().all(|t| at(&scene, t).is_none())
                {
                    continue;
                }
                compared += 1;
                if !found.is_some_and(|code| same(&value, code)) {
                    wrong.push(format!(
                        "{tables:?} {field} ({column}): doc {value}, code {found:?}"
                    ));
                }
            }
        }
        assert!(wrong.is_empty(), "{wrong:#?}");
        assert!(compared >= 60, "only {compared} defaults compared");
    }
}
