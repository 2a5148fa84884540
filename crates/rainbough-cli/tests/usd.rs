//! `anim.usda` against usd-core (PyPI `usd-core`: the stage opens, its
//! compliance checker reports nothing, the animation has one time sample
//! per frame and the drop instancer holds every drop on the leaves) and
//! Blender's USD importer. usd-core is found through
//! `RAINBOUGH_USD_PYTHON`, a Python that imports `pxr` (CI makes a virtual
//! environment for it); Blender is the `blender` command. Where they are
//! missing the tests say so and pass, unless `RAINBOUGH_REQUIRE_TOOLS` is
//! set (CI sets it).

use std::process::Command;

mod common;

use common::{missing, run_default as run, support};

/// The "RAINBOUGH {json}" line a support script printed.
fn report(out: &std::process::Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("RAINBOUGH "))
        .unwrap_or_else(|| {
            panic!(
                "no report:\n{text}\n{}",
                String::from_utf8_lossy(&out.stderr)
            )
        });
    eprintln!("report: {line}");
    serde_json::from_str(line).unwrap()
}

#[test]
fn usd_core_opens_anim_usda_and_its_compliance_checker_is_satisfied() {
    let Some(python) = std::env::var_os("RAINBOUGH_USD_PYTHON") else {
        missing("usd-core (RAINBOUGH_USD_PYTHON, a Python that imports pxr)");
        return;
    };
    let (dir, summary) = run("usd-core", "1");
    assert_eq!(
        summary["interchange"],
        serde_json::json!(["anim.glb", "anim.usda"])
    );
    let out = Command::new(python)
        .arg(support("check_usd.py"))
        .arg(dir.join("anim.usda"))
        .output()
        .expect("python runs");
    let v = report(&out);
    assert_eq!(v["errors"], serde_json::json!([]));
    assert_eq!(v["failed_checks"], serde_json::json!([]));
    assert_eq!(v["warnings"], serde_json::json!([]));
    assert_eq!(v["up_axis"], "Z");
    assert_eq!(v["meters_per_unit"], 1.0);
    assert_eq!(v["time_codes_per_second"], 30.0);
    // Frame 0 (the rest pose) and every simulated frame.
    let frames = summary["frames"].as_u64().unwrap();
    assert_eq!(v["end"].as_f64().unwrap(), frames as f64);
    for key in [
        "bark_samples",
        "leaf_samples",
        "water_samples",
        "rain_samples",
    ] {
        assert_eq!(v[key].as_u64().unwrap(), frames + 1, "{key}");
    }
    // Every drop on the leaves, hanging ones included, at the last frame.
    let last = summary["history"].as_array().unwrap().last().unwrap();
    assert_eq!(v["water_count_at_end"], last["drops_on_leaves"]);
    assert_eq!(v["water_ids_at_end"], last["drops_on_leaves"]);
    assert_eq!(v["leaf_material"], "/rainbough/Looks/leaf_kind_0");
    assert!((v["water_ior"].as_f64().unwrap() - 1.33).abs() < 1e-6);
    assert_eq!(v["water_opacity"], 0.0);
    assert_eq!(v["cameras"], serde_json::json!(["/rainbough/camera"]));
    assert_eq!(v["lights"], serde_json::json!(["/rainbough/light_0"]));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn blender_reads_the_meshes_of_anim_usda_and_their_animation() {
    let Ok(probe) = Command::new("blender")
        .args(["-b", "--factory-startup", "--python-expr"])
        .arg("import bpy; print('RAINBOUGH', int(bpy.app.build_options.usd))")
        .output()
    else {
        missing("blender");
        return;
    };
    // Debian's Blender 3.4 package is built without USD (its importer
    // operator exists but is not compiled in): say so and pass, since no
    // tool is missing that CI could install from Debian.
    if !String::from_utf8_lossy(&probe.stdout).contains("RAINBOUGH 1") {
        eprintln!("note: this Blender is built without USD; its USD importer is not checked");
        return;
    }
    let (dir, summary) = run("blender-usd", "1");
    let out = Command::new("blender")
        .args(["-b", "--factory-startup", "--python"])
        .arg(support("blender_usd_import.py"))
        .arg("--")
        .arg(dir.join("anim.usda"))
        .output()
        .expect("blender runs");
    let v = report(&out);
    let leaves = summary["counts"]["leaves"].as_u64().unwrap() as usize;
    let meshes = v["meshes"].as_array().unwrap();
    assert!(meshes.iter().any(|m| m == "bark"), "{meshes:?}");
    assert!(meshes.len() > leaves, "{meshes:?}");
    // The bark's time-sampled points and the leaves' transforms come in
    // as caches, so the import moves.
    assert!(
        v["point_caches"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m == "bark"),
        "{v}"
    );
    assert!(
        v["transform_caches"].as_array().unwrap().len() >= leaves,
        "{v}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
