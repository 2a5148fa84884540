//! POV-Ray 3.7 scenes, one per frame (SPEC.md section 7): the deformed
//! bark as a `mesh2` with normals and UVs, each leaf as a `mesh2` with its
//! texture of that frame (dry and wet layers blended by the wetness, the
//! outline as the image's alpha), the water on each leaf (fine caps of its
//! drops and tails, or with `render.water = "maps"` the water body of its
//! maps), hanging drops, and the falling rain as faint tapered streaks,
//! all from the frame's [`FrameScene`]. Lengths are written in
//! millimetres (see [`UNITS_PER_METRE`]).
//!
//! The look: a late-afternoon sky (bright horizon, blue zenith, a glow
//! toward the first light) for the water to reflect, mottled ground well
//! below the branch; water a clear dielectric (ior 1.33, Fresnel
//! reflection) whose caps sit into the blade so the light they refract
//! meets the leaf; leaves waxy, translucent from behind (back-side
//! diffuse), bumped by the vein relief of their normal map, and glossier
//! where water has been (a wetness mask of the frame picks a wet finish).
//! The `final` quality adds photons with a spacing below the smallest drop
//! radius (caustics), area lights (soft shadows), focal blur when the
//! camera has an aperture, and anti-aliasing; `draft` renders the same
//! scene without them.
//!
//! POV-Ray is left-handed with y up; rainbough is right-handed with z up:
//! a point (x, y, z) is written <x, z, y>, which is the same place in the
//! same picture.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::frame::{FrameScene, WaterLook, camera_pose};
use crate::files::{ExportError, Journal, write_atomic};
use crate::water::drop::sphere_radius;
use crate::world::World;

/// How hard POV-Ray works.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quality {
    /// No photons, no anti-aliasing: a quick look.
    Draft,
    /// Photons for the caustics of the drops, anti-aliasing.
    Final,
}

impl Quality {
    /// Its name on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Draft => "draft",
            Self::Final => "final",
        }
    }
}

/// POV-Ray units per metre: scenes are written in millimetres. POV-Ray
/// skips intersections closer than about 1e-4 units to a ray's start (to
/// keep a ray from meeting the surface it leaves), so in metres a ray that
/// enters a drop through its base never meets the leaf 30 micrometres above
/// it, and the drop shows the sky through the leaf like a hole.
pub const UNITS_PER_METRE: f64 = 1000.0;

/// A length in POV-Ray units.
fn pl(metres: f64) -> f64 {
    metres * UNITS_PER_METRE
}

/// A point in POV-Ray's axes and units.
fn pv(p: DVec3) -> String {
    let p = p * UNITS_PER_METRE;
    format!("<{:.4},{:.4},{:.4}>", p.x, p.z, p.y)
}

/// A direction in POV-Ray's axes (not scaled).
fn pd(d: DVec3) -> String {
    format!("<{:.6},{:.6},{:.6}>", d.x, d.z, d.y)
}

fn normals_of(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let f = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += f;
        }
    }
    n.into_iter()
        .map(|v| v.try_normalize().unwrap_or(DVec3::Z))
        .collect()
}

/// Appends a `mesh2` of the given triangles (world coordinates).
fn mesh2(
    out: &mut String,
    positions: &[DVec3],
    uvs: Option<&[[f64; 2]]>,
    triangles: &[[u32; 3]],
    material: &str,
) {
    let normals = normals_of(positions, triangles);
    out.push_str("mesh2 {\n  vertex_vectors { ");
    let _ = write!(out, "{}", positions.len());
    for p in positions {
        let _ = write!(out, ", {}", pv(*p));
    }
    out.push_str(" }\n  normal_vectors { ");
    let _ = write!(out, "{}", normals.len());
    for n in &normals {
        let _ = write!(out, ", {}", pd(*n));
    }
    out.push_str(" }\n");
    if let Some(uvs) = uvs {
        let _ = write!(out, "  uv_vectors {{ {}", uvs.len());
        for uv in uvs {
            // POV-Ray's image v runs up; the texture's rows run down.
            let _ = write!(out, ", <{:.6},{:.6}>", uv[0], 1.0 - uv[1]);
        }
        out.push_str(" }\n");
    }
    let _ = write!(out, "  face_indices {{ {}", triangles.len());
    for t in triangles {
        let _ = write!(out, ", <{},{},{}>", t[0], t[1], t[2]);
    }
    out.push_str(" }\n");
    if uvs.is_some() {
        out.push_str("  uv_mapping\n");
    }
    let _ = writeln!(out, "  {material}\n}}");
}

const WATER: &str = "material { texture { pigment { rgbf <0.97,0.99,1.0,0.96> } finish { ambient 0 diffuse 0 specular 0.9 roughness 0.008 reflection { 0.02, 1.0 fresnel on } conserve_energy } } interior { ior 1.33 } }";

fn camera(world: &World) -> String {
    let (position, look, fov) = camera_pose(world);
    let cam = &world.scene.camera;
    // Focal blur in the final quality only: it costs samples.
    let blur = if cam.aperture > 0.0 {
        let focus = cam.focus.map_or(look, DVec3::from_array);
        format!(
            " #if (Final) aperture {:.6} blur_samples 24 focal_point {} confidence 0.95 variance 1/256 #end",
            pl(cam.aperture),
            pv(focus)
        )
    } else {
        String::new()
    };
    format!(
        "camera {{ perspective location {} look_at {} right x*image_width/image_height up y sky <0,1,0> angle {:.4}{blur} }}\n",
        pv(position),
        pv(look),
        fov
    )
}

/// Writes the current frame's scene (`frame_NNNNN.pov`) and the leaf
/// textures it needs into `dir`; returns the scene's path. The image size
/// and the quality are chosen when it is rendered: the camera follows the
/// image's aspect, and photons are on when the scene is rendered with
/// `Declare=Photons=1` (what the `final` quality passes). `journal` hears
/// of each file before it is written.
pub fn write_frame(
    world: &World,
    dir: &Path,
    journal: Journal<'_>,
) -> Result<PathBuf, ExportError> {
    let frame = world.frame;
    let now = world.time();
    let water = &world.scene.water;
    let theta = water.theta();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "// rainbough frame {frame} at t = {now:.6} s\n#version 3.7;\n#ifndef (Photons) #declare Photons = 0; #end\n#ifndef (Final) #declare Final = 0; #end"
    );
    // Photons: spacing below the smallest drop radius on the leaves.
    let smallest = world
        .leaves
        .waters()
        .iter()
        .flat_map(|w| w.drops.iter())
        .map(|d| sphere_radius(d.volume, theta) * theta.sin())
        .fold(f64::INFINITY, f64::min);
    let spacing = if smallest.is_finite() {
        (0.5 * smallest).max(5e-5)
    } else {
        1e-3
    };
    let _ = writeln!(
        s,
        "global_settings {{ assumed_gamma 1.0 max_trace_level 12 #if (Photons) photons {{ spacing {:.4} autostop 0 jitter 0.4 }} #end }}",
        pl(spacing)
    );
    s.push_str(&camera(world));
    let (lo, hi) = world.rest_bounds();
    let size = (hi - lo).length().max(0.05);
    for l in &world.scene.lights {
        let c = l.colour;
        let at = DVec3::from_array(l.position);
        // Final quality: an area light, a tenth of its distance across,
        // for the soft shadows of an overcast sun.
        let across = pl(0.1 * at.distance(0.5 * (lo + hi)));
        let _ = writeln!(
            s,
            "light_source {{ {} color rgb <{:.4},{:.4},{:.4}> #if (Final) area_light <{across:.4},0,0>, <0,0,{across:.4}>, 5, 5 adaptive 1 jitter circular orient #end #if (Photons) photons {{ refraction on reflection on }} #end }}",
            pv(at),
            c[0],
            c[1],
            c[2],
        );
    }
    // A late-afternoon sky, bright at the horizon, blue at the zenith,
    // with a glow toward the first light: something for the water to
    // reflect and refract.
    let sun = world
        .scene
        .lights
        .first()
        .map_or(DVec3::new(2.0, -3.0, 5.0), |l| {
            DVec3::from_array(l.position)
        })
        .normalize_or(DVec3::Z);
    let _ = writeln!(
        s,
        "sky_sphere {{\n  pigment {{ gradient y color_map {{ [0 color rgb <0.86,0.84,0.78>] [0.25 color rgb <0.62,0.72,0.86>] [1 color rgb <0.28,0.42,0.68>] }} }}\n  pigment {{ function {{ max(0, x*{:.4} + y*{:.4} + z*{:.4}) }} poly_wave 24 color_map {{ [0 color rgbt <1,1,1,1>] [1 color rgbt <1.0,0.92,0.75,0>] }} }}\n}}",
        sun.x, sun.z, sun.y
    );
    // The ground well below the branch, mottled soil and grass, out of
    // the way of the light and soft in a focal blur.
    let ground = world.rain.floor_z.min(lo.z) - (2.0 * size).max(0.3);
    let _ = writeln!(
        s,
        "plane {{ y, {:.4} pigment {{ bozo scale {:.4} color_map {{ [0 color rgb <0.10,0.14,0.06>] [0.5 color rgb <0.17,0.14,0.09>] [1 color rgb <0.09,0.18,0.07>] }} }} finish {{ diffuse 0.8 }} }}",
        pl(ground),
        pl(0.05 * size.max(0.2))
    );
    // Bark and file foliage.
    let scene = FrameScene::of(world, WaterLook::povray(world.scene.render.water));
    mesh2(
        &mut s,
        &scene.bark,
        None,
        &world.bark.triangles,
        "texture { pigment { color rgb <0.32,0.22,0.14> } normal { bumps 0.3 scale 2 } finish { diffuse 0.7 specular 0.08 roughness 0.05 } }",
    );
    if !scene.foliage.is_empty() {
        mesh2(
            &mut s,
            &scene.foliage,
            None,
            &world.foliage.triangles,
            "texture { pigment { color rgb <0.2,0.4,0.12> } finish { diffuse 0.7 } }",
        );
    }
    // Leaves with the texture of this frame, and their water. The finish
    // is waxy (a faint specular sheen) and lets light through from behind
    // (POV-Ray 3.7's back-side diffuse, stronger than the front's since
    // light scattered through a blade is lighter than the light it
    // reflects: a backlit leaf glows, and the drops on its far side show
    // through as shadows); where water
    // has been (the frame's wetness mask) it is glossier, as eq. 10
    // darkens the colour. The vein relief of the leaf's normal map bumps
    // the surface.
    let tex_dir = dir.join("tex");
    for (k, paint) in scene.leaves.iter().enumerate() {
        let template = &world.templates[paint.template];
        let relief = format!("kind_{}_relief.png", paint.template);
        let relief_path = tex_dir.join(&relief);
        if !relief_path.exists() {
            journal(&relief_path)?;
            write_png(&relief_path, template.textures.relief())?;
        }
        let bump = format!(
            "normal {{ uv_mapping bump_map {{ png \"tex/{relief}\" interpolate 2 bump_size 1.5 }} }}"
        );
        let dry_finish = "finish { diffuse 0.7, 1.8 specular 0.12 roughness 0.04 }";
        let wet_finish = "finish { diffuse 0.6, 1.5 specular 0.55 roughness 0.006 reflection { 0.0, 0.06 fresnel on } }";
        let texture = if let Some(wet) = &paint.wet {
            let name = format!("leaf_{k}_{frame:05}.png");
            let mask = format!("leaf_{k}_{frame:05}_wet.png");
            journal(&tex_dir.join(&name))?;
            write_png(&tex_dir.join(&name), &wet.colour)?;
            journal(&tex_dir.join(&mask))?;
            write_png(&tex_dir.join(&mask), &wet.wetness)?;
            // Every texture of a texture_map maps on its own.
            let pigment = format!(
                "pigment {{ uv_mapping image_map {{ png \"tex/{name}\" interpolate 2 }} }}"
            );
            format!(
                "texture {{ uv_mapping image_pattern {{ png \"tex/{mask}\" interpolate 2 }} texture_map {{ [0 {pigment} {bump} {dry_finish}] [1 {pigment} {bump} {wet_finish}] }} }}"
            )
        } else {
            let name = format!("kind_{}_dry.png", paint.template);
            let path = tex_dir.join(&name);
            if !path.exists() {
                journal(&path)?;
                write_png(&path, &template.textures.dry)?;
            }
            format!(
                "texture {{ uv_mapping pigment {{ image_map {{ png \"tex/{name}\" interpolate 2 }} }} {bump} {dry_finish} }}"
            )
        };
        mesh2(
            &mut s,
            &paint.positions,
            Some(&template.mesh.uvs),
            &template.mesh.triangles,
            &texture,
        );
        let (points, triangles) = &paint.water;
        if triangles.is_empty() {
            continue;
        }
        mesh2(
            &mut s,
            points,
            None,
            triangles,
            // No regular shadow: light passes clear water, and what the
            // drops do to it (the caustics) is the photons' to draw. With
            // photons on, POV-Ray takes a target's regular shadow as
            // opaque, and a drop seen through a backlit leaf was black.
            &format!(
                "{WATER} no_shadow #if (Photons) photons {{ target refraction on reflection on }} #end"
            ),
        );
    }
    // Falling rain as streaks.
    if !scene.streaks.is_empty() {
        s.push_str("union {\n");
        for streak in &scene.streaks {
            let (a, b, r) = (streak.tail, streak.head, streak.radius);
            // A wedge: as wide as the drop at its head, nothing at the
            // tail, the motion blur of a drop over the shutter time.
            // Half the drop's radius: a falling drop is a blur of light
            // narrower than the drop.
            let r = 0.5 * r;
            if a.distance(b) < 1e-6 {
                let _ = writeln!(s, "  sphere {{ {}, {:.4} }}", pv(b), pl(r));
            } else {
                let _ = writeln!(s, "  cone {{ {}, {:.4}, {}, 0 }}", pv(b), pl(r), pv(a));
            }
        }
        // Motion-blurred streaks are mostly transparent and read as faint
        // light, not as lenses.
        let _ = writeln!(
            s,
            "  pigment {{ rgbt <0.9,0.94,1.0,0.85> }} finish {{ emission 0.25 diffuse 0.2 }}\n  no_shadow\n}}"
        );
    }
    let path = dir.join(format!("frame_{frame:05}.pov"));
    journal(&path)?;
    write_atomic(&path, s.as_bytes())?;
    Ok(path)
}

/// Writes an image (colour or grey) as PNG, atomically.
fn write_png<P: image::PixelWithColorType>(
    path: &Path,
    img: &image::ImageBuffer<P, Vec<P::Subpixel>>,
) -> Result<(), ExportError>
where
    [P::Subpixel]: image::EncodableLayout,
{
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(|e| ExportError {
        path: path.display().to_string(),
        reason: std::io::Error::other(e),
    })?;
    write_atomic(path, &bytes)
}
