//! `anim.glb` against the Khronos glTF-Validator and Blender 3.4's
//! importer. The validator is the npm package `gltf-validator`, found
//! through `RAINBOUGH_GLTF_VALIDATOR` (its `node_modules` folder); Blender is
//! the `blender` command. Where they are missing the tests say so and pass,
//! unless `RAINBOUGH_REQUIRE_TOOLS` is set (CI sets it).

use std::process::Command;

mod common;

use common::{missing, run_default as run, support};

#[test]
fn anim_glb_passes_the_khronos_validator() {
    let Some(modules) = std::env::var_os("RAINBOUGH_GLTF_VALIDATOR") else {
        missing("the glTF validator (RAINBOUGH_GLTF_VALIDATOR)");
        return;
    };
    let (dir, _) = run("validator", "1");
    let out = Command::new("node")
        .arg(support("validate_gltf.js"))
        .arg(dir.join("anim.glb"))
        .env("NODE_PATH", modules)
        .output()
        .expect("node runs");
    let report = String::from_utf8_lossy(&out.stdout);
    eprintln!("glTF-Validator: {report}");
    assert!(
        out.status.success(),
        "{report} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(report.trim()).unwrap();
    assert_eq!(v["errors"], 0);
    assert_eq!(v["warnings"], 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn blender_imports_anim_glb_with_its_joints_animation_and_look() {
    if Command::new("blender").arg("--version").output().is_err() {
        missing("blender");
        return;
    }
    let (dir, summary) = run("blender", "1");
    let out = Command::new("blender")
        .args(["-b", "--factory-startup", "--python"])
        .arg(support("blender_import.py"))
        .arg("--")
        .arg(dir.join("anim.glb"))
        .output()
        .expect("blender runs");
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("RAINBOUGH "))
        .unwrap_or_else(|| {
            panic!(
                "no report from Blender:\n{text}\n{}",
                String::from_utf8_lossy(&out.stderr)
            )
        });
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    let rings = summary["counts"]["rings"].as_u64().unwrap();
    let leaves = summary["counts"]["leaves"].as_u64().unwrap();
    eprintln!("Blender saw {line}");
    // One armature: a bone per ring and per leaf.
    assert_eq!(v["armatures"], 1);
    assert_eq!(v["bones"].as_u64().unwrap(), rings + leaves);
    assert!(v["meshes"].as_u64().unwrap() >= 1);
    // The skeleton's action lasts the run: 1 s at Blender's frame rate.
    let fps = v["fps"].as_f64().unwrap();
    let actions = v["actions"].as_array().unwrap();
    let skeleton = actions
        .iter()
        .find(|a| a[0].as_str().unwrap().ends_with("skeleton"))
        .expect("an action for the skeleton");
    let length = (skeleton[1][1].as_f64().unwrap() - skeleton[1][0].as_f64().unwrap()) / fps;
    assert!((length - 1.0).abs() < 1.5 / fps, "{length} s");
    // Textured leaves: colour and normal images, the outline's alpha wired
    // to the shader and cut (alphaMode MASK imports as CLIP).
    let materials = v["materials"].as_object().unwrap();
    let leaf = &materials["leaf_kind_0"];
    assert_eq!(leaf["blend_method"], "CLIP", "{leaf}");
    assert_eq!(leaf["alpha_linked"], true, "{leaf}");
    assert_eq!(leaf["normal_map"], true, "{leaf}");
    assert_eq!(leaf["images"].as_array().unwrap().len(), 2, "{leaf}");
    // Glass-like water: fully transmissive, ior 1.33.
    let water = &materials["water"];
    assert_eq!(water["transmission"].as_f64().unwrap(), 1.0, "{water}");
    assert!(
        (water["ior"].as_f64().unwrap() - 1.33).abs() < 1e-6,
        "{water}"
    );
    // The scene's camera: 40 degrees across at 4:3 is 30.5 degrees up.
    let cameras = v["cameras"].as_array().unwrap();
    assert_eq!(cameras.len(), 1, "{cameras:?}");
    let yfov = 2.0 * (20f64.to_radians().tan() * 600.0 / 800.0).atan();
    assert!(
        (cameras[0][2].as_f64().unwrap() - yfov).abs() < 1e-4,
        "{cameras:?}"
    );
    // The scene's light, and the frame rate for the user to set.
    let lights = v["lights"].as_array().unwrap();
    assert_eq!(lights.len(), 1, "{lights:?}");
    assert_eq!(lights[0][1], "SUN");
    assert_eq!(v["extras"]["frame_rate"], 30.0);
    // Drops are nodes of one mesh: the branch and the drop are the only
    // mesh data, however many drop objects there are.
    assert_eq!(v["mesh_data"], 2);
    let _ = std::fs::remove_dir_all(&dir);
}
