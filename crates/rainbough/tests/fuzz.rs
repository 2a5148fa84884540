//! Fuzzing the parsers on stable Rust with property tests: arbitrary and
//! mutated scene files, OBJ meshes and PNG textures never panic; each
//! either loads or gives an error with a message. The case count is
//! proptest's (256 by default; `PROPTEST_CASES` changes it).

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use rainbough::leaf::{LeafParams, LeafTemplate};
use rainbough::mesh::{MeshImport, load_obj};
use rainbough::scene::Scene;

const STARTER: &str = include_str!("../src/scene/starter.toml");

fn config() -> ProptestConfig {
    ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A fresh file name in this process's temporary folder (tests run on
/// several threads at once).
fn temp_file(name: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("rainbough-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(format!("{k}-{name}"))
}

/// A scene text from the starter with `edits` applied: each replaces a
/// line's value (what follows `=`) with a fuzzed one, or deletes the line.
fn mutated_starter(edits: &[(usize, u8, String)]) -> String {
    let mut lines: Vec<String> = STARTER.lines().map(String::from).collect();
    for (at, kind, value) in edits {
        if lines.is_empty() {
            break;
        }
        let i = at % lines.len();
        match kind % 4 {
            0 => {
                lines.remove(i);
            }
            1 | 2 => {
                if let Some((key, _)) = lines[i].split_once('=') {
                    lines[i] = format!("{key}= {value}");
                }
            }
            _ => lines[i] = value.clone(),
        }
    }
    lines.join("\n")
}

/// Values that reach the parser's and the validators' corners.
fn fuzzed_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:?}")),
        any::<i64>().prop_map(|x| x.to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("[]".to_string()),
        Just("[1.0, 2.0]".to_string()),
        Just("\"\"".to_string()),
        Just("{}".to_string()),
        "\"[a-z-]{0,12}\"",
        ".{0,20}",
    ]
}

fn check_scene(text: &str) {
    match Scene::from_toml(text, "fuzz.toml") {
        Ok(scene) => {
            if let Err(e) = scene.validate("fuzz.toml") {
                assert!(!e.to_string().is_empty());
            }
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_text_as_a_scene_never_panics(text in ".{0,400}") {
        check_scene(&text);
    }

    #[test]
    fn a_mutated_starter_scene_never_panics(
        edits in prop::collection::vec((any::<usize>(), any::<u8>(), fuzzed_value()), 1..6)
    ) {
        check_scene(&mutated_starter(&edits));
    }
}

/// OBJ lines: mostly well-formed records with fuzzed numbers and indices,
/// some garbage.
fn obj_line() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        (-10.0f64..10.0).prop_map(|x| format!("{x}")),
        any::<f64>().prop_map(|x| format!("{x:?}")),
        Just("nan".to_string()),
        Just("1e400".to_string()),
    ];
    let index = prop_oneof![
        (-20i64..40).prop_map(|i| i.to_string()),
        any::<i64>().prop_map(|i| i.to_string())
    ];
    prop_oneof![
        4 => (number.clone(), number.clone(), number.clone()).prop_map(|(a, b, c)| format!("v {a} {b} {c}")),
        3 => prop::collection::vec(index.clone(), 1..6).prop_map(|v| format!("f {}", v.join(" "))),
        1 => (index.clone(), index.clone(), index).prop_map(|(a, b, c)| format!("f {a}/{a} {b}//{b} {c}/1/2")),
        1 => (number.clone(), number).prop_map(|(a, b)| format!("vt {a} {b}")),
        1 => "[gou] [a-z_]{0,8}".prop_map(String::from),
        1 => ".{0,30}",
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_obj_files_never_panic(lines in prop::collection::vec(obj_line(), 0..80)) {
        let path = temp_file("fuzz.obj");
        std::fs::write(&path, lines.join("\n")).unwrap();
        let loaded = load_obj(&path, &MeshImport::default());
        let _ = std::fs::remove_file(&path);
        match loaded {
            Ok(mesh) => prop_assert!(mesh.bark.triangles.iter().flatten().all(|&i| (i as usize) < mesh.bark.positions.len())),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}

/// A small valid PNG outline at the leaf's resolution (64): an ellipse of
/// alpha.
fn outline_png() -> Vec<u8> {
    let img = image::RgbaImage::from_fn(64, 64, |x, y| {
        let (u, v) = (x as f64 / 32.0 - 1.0, y as f64 / 20.0 - 1.6);
        let a = if u * u + v * v < 1.0 { 255 } else { 0 };
        image::Rgba([60, 140, 40, a])
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn load_outline(bytes: &[u8]) -> Result<(), String> {
    let path = temp_file("fuzz.png");
    std::fs::write(&path, bytes).unwrap();
    let params = LeafParams {
        outline_png: Some(path),
        resolution: 64,
        ..LeafParams::default()
    };
    let loaded = LeafTemplate::new(&params, Path::new("."));
    let _ = std::fs::remove_file(params.outline_png.as_ref().unwrap());
    loaded.map(|_| ()).map_err(|e| e.to_string())
}

#[test]
fn the_unmutated_png_loads() {
    load_outline(&outline_png()).unwrap();
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_png_textures_never_panic(
        flips in prop::collection::vec((any::<usize>(), any::<u8>()), 0..8),
        cut in any::<usize>(),
        truncate in any::<bool>(),
    ) {
        let mut bytes = outline_png();
        for (at, b) in flips {
            let i = at % bytes.len();
            bytes[i] = b;
        }
        if truncate {
            bytes.truncate(cut % (bytes.len() + 1));
        }
        if let Err(e) = load_outline(&bytes) {
            prop_assert!(!e.is_empty());
        }
    }

    #[test]
    fn arbitrary_bytes_as_a_png_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        if let Err(e) = load_outline(&bytes) {
            prop_assert!(!e.is_empty());
        }
    }
}
