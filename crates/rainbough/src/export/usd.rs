//! USD (`anim.usda`): the animation in USD's text format, for pipelines
//! that exchange scenes as USD (Houdini, Omniverse, Maya, Blender).
//!
//! No maintained Rust crate writes USD's binary crate format, so this is a
//! small writer of the text format: the stage's metadata (metres, z up,
//! `timeCodesPerSecond` the scene's frame rate, one time code per frame),
//! the bark as a mesh with time-sampled points, each leaf as an `Xform`
//! with a time-sampled transform over its rigid blade mesh (a leaf is a
//! rigid plate, SPEC.md section 3) with its UVs, `UsdPreviewSurface`
//! materials (the leaf's colour texture, its opacity from the outline,
//! its normal map; the bark; glass water: ior 1.33, opacity 0), the drops
//! on the leaves (hanging ones included) and the falling rain as two
//! `UsdGeomPointInstancer`s of one sphere with time-sampled positions,
//! scales and ids, the scene's camera and its lights (`DistantLight`s,
//! as in the glTF). The textures are PNG files in `textures/` beside the
//! stage, named relative to it.
//!
//! What does not live here: the recording of the frames
//! ([`crate::export::recording`]).

use std::path::Path;

use glam::{DMat4, DQuat, DVec3};

use crate::export::gltf::{BARK_COLOUR, BARK_ROUGHNESS, WATER_IOR, look_rotation, png_bytes};
use crate::export::recording::{DropSphere, Recording};
use crate::files::{ExportError, Journal, write_atomic};
use crate::world::World;

/// The folder of the stage's textures, relative to the stage.
pub const TEXTURE_DIR: &str = "textures";

/// The stage's root prim.
const ROOT: &str = "rainbough";

/// Horizontal aperture of the camera, in the stage's tenths of a unit as
/// USD counts apertures: USD's default (a 35 mm film back, 20.955 mm, when
/// a unit is a centimetre); only its ratio to the focal length matters.
const HORIZONTAL_APERTURE: f64 = 20.955;

/// Intensity of a light, in USD's nits-like units: USD's default, so a
/// light of colour 1 gives the exposure USD renderers expect.
const LIGHT_INTENSITY: f64 = 1.0;

/// Alpha below which a leaf texel is outside the outline (as in the glTF).
const OPACITY_THRESHOLD: f64 = 0.5;

/// A float as USD text: the shortest form that reads back as the same
/// `f32` (USD's point arrays are single precision).
fn num(x: f64) -> String {
    let v = x as f32;
    if v == 0.0 { "0".into() } else { format!("{v}") }
}

/// A name inside a USD string: quotes and backslashes escaped.
fn quoted(name: &str) -> String {
    name.replace('\\', "\\\\").replace('"', "\\\"")
}

fn vec3(p: DVec3) -> String {
    format!("({}, {}, {})", num(p.x), num(p.y), num(p.z))
}

fn list<T>(items: &[T], f: impl Fn(&T) -> String) -> String {
    let mut s = String::from("[");
    for (i, x) in items.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(&f(x));
    }
    s.push(']');
    s
}

/// A transform as USD's `matrix4d`: row vectors, so the rows are the
/// local axes and the origin.
fn matrix(rotation: DQuat, origin: DVec3) -> String {
    let m = DMat4::from_rotation_translation(rotation, origin).to_cols_array_2d();
    let row = |r: [f64; 4]| format!("({}, {}, {}, {})", r[0], r[1], r[2], r[3]);
    format!(
        "( {}, {}, {}, {} )",
        row(m[0]),
        row(m[1]),
        row(m[2]),
        row(m[3])
    )
}

fn extent(points: &[DVec3]) -> String {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    if points.is_empty() {
        (lo, hi) = (DVec3::ZERO, DVec3::ZERO);
    }
    format!("[{}, {}]", vec3(lo), vec3(hi))
}

/// Text with indentation.
struct Text {
    s: String,
    depth: usize,
}

impl Text {
    fn line(&mut self, line: &str) {
        for _ in 0..self.depth {
            self.s.push_str("    ");
        }
        self.s.push_str(line);
        self.s.push('\n');
    }

    /// `def Type "name" (metadata) {`, then the body, then `}`.
    fn prim(&mut self, header: &str, body: impl FnOnce(&mut Self)) {
        self.line(header);
        self.line("{");
        self.depth += 1;
        body(self);
        self.depth -= 1;
        self.line("}");
    }

    /// An attribute sampled at every recorded frame.
    fn samples(&mut self, decl: &str, frames: &[u64], value: impl Fn(usize) -> String) {
        self.line(&format!("{decl}.timeSamples = {{"));
        self.depth += 1;
        for (i, f) in frames.iter().enumerate() {
            let v = value(i);
            self.line(&format!("{f}: {v},"));
        }
        self.depth -= 1;
        self.line("}");
    }
}

fn bound(mat: &str) -> String {
    format!("rel material:binding = </{ROOT}/Looks/{mat}>")
}

const BOUND_MESH: &str = "(\n    prepend apiSchemas = [\"MaterialBindingAPI\"]\n)";

fn preview_surface(t: &mut Text, inputs: &[String]) {
    t.prim("def Shader \"surface\"", |t| {
        t.line("uniform token info:id = \"UsdPreviewSurface\"");
        for i in inputs {
            t.line(i);
        }
        t.line("token outputs:surface");
    });
}

fn material(t: &mut Text, name: &str, body: impl FnOnce(&mut Text)) {
    t.prim(&format!("def Material \"{name}\""), |t| {
        t.line(&format!(
            "token outputs:surface.connect = </{ROOT}/Looks/{name}/surface.outputs:surface>"
        ));
        body(t);
    });
}

/// A leaf kind's material: colour and opacity from one texture, normals
/// from another (USD's normal-map convention: raw colour space, scale 2,
/// bias -1).
fn leaf_material(t: &mut Text, name: &str, colour: &str, normal: &str) {
    material(t, name, |t| {
        let me = format!("/{ROOT}/Looks/{name}");
        preview_surface(
            t,
            &[
                format!("color3f inputs:diffuseColor.connect = <{me}/colour.outputs:rgb>"),
                format!("float inputs:opacity.connect = <{me}/colour.outputs:a>"),
                format!("float inputs:opacityThreshold = {OPACITY_THRESHOLD}"),
                format!("normal3f inputs:normal.connect = <{me}/normal.outputs:rgb>"),
                "float inputs:roughness = 0.6".into(),
                "float inputs:metallic = 0".into(),
            ],
        );
        t.prim("def Shader \"st\"", |t| {
            t.line("uniform token info:id = \"UsdPrimvarReader_float2\"");
            t.line("string inputs:varname = \"st\"");
            t.line("float2 outputs:result");
        });
        for (shader, file, space, outputs) in [
            (
                "colour",
                colour,
                "sRGB",
                &["float3 outputs:rgb", "float outputs:a"][..],
            ),
            ("normal", normal, "raw", &["float3 outputs:rgb"][..]),
        ] {
            t.prim(&format!("def Shader \"{shader}\""), |t| {
                t.line("uniform token info:id = \"UsdUVTexture\"");
                t.line(&format!("asset inputs:file = @./{TEXTURE_DIR}/{file}@"));
                t.line(&format!(
                    "float2 inputs:st.connect = <{me}/st.outputs:result>"
                ));
                t.line(&format!("token inputs:sourceColorSpace = \"{space}\""));
                t.line("token inputs:wrapS = \"clamp\"");
                t.line("token inputs:wrapT = \"clamp\"");
                if shader == "normal" {
                    t.line("float4 inputs:scale = (2, 2, 2, 1)");
                    t.line("float4 inputs:bias = (-1, -1, -1, 0)");
                }
                for o in outputs {
                    t.line(o);
                }
            });
        }
    });
}

fn instancer(t: &mut Text, name: &str, frames: &[u64], drops: &[Vec<DropSphere>]) {
    t.prim(&format!("def PointInstancer \"{name}\""), |t| {
        t.line(&format!(
            "rel prototypes = [</{ROOT}/{name}/prototypes/drop>]"
        ));
        t.samples("int[] protoIndices", frames, |i| {
            format!("[{}]", vec!["0"; drops[i].len()].join(", "))
        });
        t.samples("int64[] ids", frames, |i| {
            list(&(0..drops[i].len()).collect::<Vec<_>>(), |k| k.to_string())
        });
        t.samples("point3f[] positions", frames, |i| {
            list(&drops[i], |d| vec3(d.centre))
        });
        t.samples("float3[] scales", frames, |i| {
            list(&drops[i], |d| vec3(DVec3::splat(d.radius)))
        });
        t.prim("def Scope \"prototypes\"", |t| {
            t.prim(&format!("def Sphere \"drop\" {BOUND_MESH}"), |t| {
                t.line("double radius = 1");
                t.line("float3[] extent = [(-1, -1, -1), (1, 1, 1)]");
                t.line(&bound("water"));
            });
        });
    });
}

/// Writes the recorded animation of `world` as USD text to `dir/name`,
/// and its textures into `dir/textures/`. The recording must have been
/// made with the bark ([`Recording::new`]`(true)`).
pub fn write_usda(
    world: &World,
    rec: &Recording,
    dir: &Path,
    name: &str,
    journal: Journal<'_>,
) -> Result<(), ExportError> {
    let frames = &rec.frames;
    let fps = world.scene.simulation.frame_rate;
    let mut t = Text {
        s: String::new(),
        depth: 0,
    };
    t.line("#usda 1.0");
    t.prim_metadata(&[
        format!("defaultPrim = \"{ROOT}\""),
        format!(
            "doc = \"rainbough {}: scene {}, z up, metres\"",
            env!("CARGO_PKG_VERSION"),
            quoted(&world.scene.name)
        ),
        "metersPerUnit = 1".into(),
        "upAxis = \"Z\"".into(),
        format!("startTimeCode = {}", frames.first().copied().unwrap_or(0)),
        format!("endTimeCode = {}", frames.last().copied().unwrap_or(0)),
        format!("timeCodesPerSecond = {fps}"),
        format!("framesPerSecond = {fps}"),
    ]);
    t.line("");
    let mut textures = Vec::new();
    t.prim(&format!("def Xform \"{ROOT}\""), |t| {
        t.prim("def Scope \"Looks\"", |t| {
            let [r, g, b] = BARK_COLOUR.map(f64::from);
            material(t, "bark", |t| {
                preview_surface(
                    t,
                    &[
                        format!(
                            "color3f inputs:diffuseColor = {}",
                            vec3(DVec3::new(r, g, b))
                        ),
                        format!(
                            "float inputs:roughness = {}",
                            num(f64::from(BARK_ROUGHNESS))
                        ),
                        "float inputs:metallic = 0".into(),
                    ],
                );
            });
            material(t, "water", |t| {
                preview_surface(
                    t,
                    &[
                        "color3f inputs:diffuseColor = (1, 1, 1)".into(),
                        format!("float inputs:ior = {}", num(f64::from(WATER_IOR))),
                        "float inputs:opacity = 0".into(),
                        "float inputs:roughness = 0".into(),
                        "float inputs:metallic = 0".into(),
                        "int inputs:useSpecularWorkflow = 0".into(),
                    ],
                );
            });
            for (k, template) in world.templates.iter().enumerate() {
                let (colour, normal) = (
                    format!("leaf_kind_{k}_colour.png"),
                    format!("leaf_kind_{k}_normal.png"),
                );
                leaf_material(t, &format!("leaf_kind_{k}"), &colour, &normal);
                textures.push((colour, &template.textures.dry));
                textures.push((normal, &template.textures.normal));
            }
        });

        // The bark (and file foliage): time-sampled points.
        let (rest, _, tris) = world.bark_influences_rest();
        t.prim(&format!("def Mesh \"bark\" {BOUND_MESH}"), |t| {
            t.line("uniform token subdivisionScheme = \"none\"");
            t.line("uniform bool doubleSided = 1");
            t.line(&format!(
                "int[] faceVertexCounts = [{}]",
                vec!["3"; tris.len()].join(", ")
            ));
            t.line(&format!(
                "int[] faceVertexIndices = {}",
                list(&tris.concat(), u32::to_string)
            ));
            if rec.bark.is_empty() {
                t.line(&format!("point3f[] points = {}", list(&rest, |p| vec3(*p))));
                t.line(&format!("float3[] extent = {}", extent(&rest)));
            } else {
                t.samples("point3f[] points", frames, |i| {
                    list(&rec.bark[i], |p| vec3(*p))
                });
                t.samples("float3[] extent", frames, |i| extent(&rec.bark[i]));
            }
            t.line(&bound("bark"));
        });

        // The leaves: rigid blades, each under its moving frame.
        let rings = world.rods.ring_count();
        t.prim("def Xform \"leaves\"", |t| {
            for (k, leaf) in world.leaves.iter().enumerate() {
                let template = &world.templates[leaf.template];
                let mesh = &template.mesh;
                t.prim(&format!("def Xform \"leaf_{k}\""), |t| {
                    t.samples("matrix4d xformOp:transform", frames, |i| {
                        let f = rec.joints[i][rings + k];
                        matrix(f.rotation, f.origin)
                    });
                    t.line("uniform token[] xformOpOrder = [\"xformOp:transform\"]");
                    t.prim(&format!("def Mesh \"blade\" {BOUND_MESH}"), |t| {
                        t.line("uniform token subdivisionScheme = \"none\"");
                        t.line("uniform bool doubleSided = 1");
                        t.line(&format!(
                            "int[] faceVertexCounts = [{}]",
                            vec!["3"; mesh.triangles.len()].join(", ")
                        ));
                        t.line(&format!(
                            "int[] faceVertexIndices = {}",
                            list(&mesh.triangles.concat(), u32::to_string)
                        ));
                        t.line(&format!(
                            "point3f[] points = {}",
                            list(&mesh.positions, |p| vec3(*p))
                        ));
                        t.line(&format!("float3[] extent = {}", extent(&mesh.positions)));
                        // USD's t runs up the image, the leaf's v down it.
                        t.line(&format!(
                            "texCoord2f[] primvars:st = {} (\n    interpolation = \"vertex\"\n)",
                            list(&mesh.uvs, |uv| format!(
                                "({}, {})",
                                num(uv[0]),
                                num(1.0 - uv[1])
                            ))
                        ));
                        t.line(&bound(&format!("leaf_kind_{}", leaf.template)));
                    });
                });
            }
        });

        instancer(t, "water", frames, &rec.drops);
        instancer(t, "rain", frames, &rec.rain);

        // The camera: USD cameras look down -z with y up, as glTF's.
        let (eye, look, fov_deg) = crate::render::frame::camera_pose(world);
        let cam = &world.scene.camera;
        let aspect = f64::from(cam.width) / f64::from(cam.height.max(1));
        let size = (world.rest_bounds().1 - world.rest_bounds().0)
            .length()
            .max(0.05);
        t.prim("def Camera \"camera\"", |t| {
            t.line(&format!(
                "matrix4d xformOp:transform = {}",
                matrix(look_rotation(eye, look), eye)
            ));
            t.line("uniform token[] xformOpOrder = [\"xformOp:transform\"]");
            t.line("token projection = \"perspective\"");
            t.line(&format!("float horizontalAperture = {HORIZONTAL_APERTURE}"));
            t.line(&format!(
                "float verticalAperture = {}",
                num(HORIZONTAL_APERTURE / aspect)
            ));
            t.line(&format!(
                "float focalLength = {}",
                num(0.5 * HORIZONTAL_APERTURE / (0.5 * fov_deg.to_radians()).tan())
            ));
            t.line(&format!(
                "float2 clippingRange = ({}, {})",
                num(1e-3 * size),
                num(1e3 * size)
            ));
        });
        for (i, l) in world.scene.lights.iter().enumerate() {
            let p = DVec3::from_array(l.position);
            t.prim(&format!("def DistantLight \"light_{i}\""), |t| {
                t.line(&format!(
                    "matrix4d xformOp:transform = {}",
                    matrix(look_rotation(p, look), p)
                ));
                t.line("uniform token[] xformOpOrder = [\"xformOp:transform\"]");
                t.line(&format!(
                    "color3f inputs:color = {}",
                    vec3(DVec3::from_array(l.colour))
                ));
                t.line(&format!("float inputs:intensity = {LIGHT_INTENSITY}"));
            });
        }
    });
    for (file, img) in textures {
        let path = dir.join(TEXTURE_DIR).join(file);
        journal(&path)?;
        write_atomic(&path, &png_bytes(img))?;
    }
    journal(&dir.join(name))?;
    write_atomic(&dir.join(name), t.s.as_bytes())
}

impl Text {
    /// The stage's metadata block.
    fn prim_metadata(&mut self, lines: &[String]) {
        self.line("(");
        self.depth += 1;
        for l in lines {
            self.line(l);
        }
        self.depth -= 1;
        self.line(")");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_as_the_same_f32() {
        for x in [0.0, 1.0, -0.25, 1.0 / 3.0, 1e-7, 123_456.78] {
            let back: f32 = num(x).parse().unwrap();
            assert_eq!(back, x as f32, "{x}");
        }
    }

    #[test]
    fn a_matrix_has_the_axes_and_the_origin_as_rows() {
        let q = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let m = matrix(q, DVec3::new(1.0, 2.0, 3.0));
        let rows: Vec<Vec<f64>> = m
            .trim_matches(|c| c == '(' || c == ')' || c == ' ')
            .split("), (")
            .map(|r| r.split(", ").map(|x| x.parse().unwrap()).collect())
            .collect();
        // The local x axis turns to world y.
        assert!((rows[0][1] - 1.0).abs() < 1e-12 && rows[0][0].abs() < 1e-12);
        assert_eq!(rows[3], vec![1.0, 2.0, 3.0, 1.0]);
    }

    #[test]
    fn samples_are_keyed_by_frame() {
        let mut t = Text {
            s: String::new(),
            depth: 0,
        };
        t.samples("float x", &[0, 1, 2], |i| num(i as f64 * 0.5));
        assert_eq!(
            t.s,
            "float x.timeSamples = {\n    0: 0,\n    1: 0.5,\n    2: 1,\n}\n"
        );
    }
}
