//! End-to-end tests of `run`, `validate`, `init` and `scenes`, and of bad
//! input: every case exits with code 2 and a message naming the file and
//! the field or line, never a panic.

mod common;

use std::path::Path;

use common::{rainbough_in, refused, stderr, temp_dir};

/// The built-in scenes, as the docs list them.
const BUILTINS: [&str; 7] = [
    "default",
    "single-leaf",
    "closeup",
    "table1-1",
    "table1-2",
    "table1-3",
    "tree",
];

#[test]
fn scenes_lists_the_builtins() {
    let d = temp_dir("scenes");
    let o = rainbough_in(&["scenes"], &d);
    let text = String::from_utf8_lossy(&o.stdout);
    for name in BUILTINS {
        assert!(text.contains(name), "{text}");
    }
}

#[test]
fn a_builtin_printed_as_a_scene_file_runs_as_the_builtin() {
    // Every built-in prints as a scene file that validates; the closeup's
    // runs to the same summary bytes as `--builtin closeup`. A name that
    // is not a built-in is refused with the list.
    let d = temp_dir("scenes-toml");
    for name in BUILTINS {
        let o = rainbough_in(&["scenes", "--toml", name], &d);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let file = format!("{name}.toml");
        std::fs::write(d.join(&file), &o.stdout).unwrap();
        let o = rainbough_in(&["validate", &file], &d);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
    }
    for (source, out) in [("closeup.toml", "from-file"), ("--builtin", "builtin")] {
        let mut args = vec!["run"];
        if source == "--builtin" {
            args.extend(["--builtin", "closeup"]);
        } else {
            args.push(source);
        }
        args.extend(["--duration", "0.3", "--out", out, "--quiet", "--no-video"]);
        let o = rainbough_in(&args, &d);
        assert!(o.status.success(), "{source}: {}", stderr(&o));
    }
    let a = std::fs::read(d.join("from-file/summary.json")).unwrap();
    let b = std::fs::read(d.join("builtin/summary.json")).unwrap();
    assert!(
        a == b,
        "the printed closeup runs differently from the built-in"
    );
    let o = rainbough_in(&["scenes", "--toml", "no-such-scene"], &d);
    refused(&o, &["no-such-scene", "closeup"]);
}

#[test]
fn init_writes_a_scene_that_validates_and_runs() {
    let d = temp_dir("init");
    let o = rainbough_in(&["init", "my.toml"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = rainbough_in(&["init", "my.toml"], &d);
    refused(&o, &["my.toml exists", "--force"]);
    let o = rainbough_in(&["validate", "my.toml", "--json"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let last = String::from_utf8_lossy(&o.stdout)
        .lines()
        .last()
        .unwrap()
        .to_string();
    let v: serde_json::Value = serde_json::from_str(&last).unwrap();
    for key in [
        "rods", "rings", "nodes", "springs", "leaves", "vertices", "facets",
    ] {
        assert!(v[key].as_u64().is_some_and(|n| n > 0), "{key} in {v}");
    }
    let o = rainbough_in(
        &[
            "run",
            "my.toml",
            "--duration",
            "0.2",
            "--render",
            "none",
            "--out",
            "o",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["frames"], 6);
    assert!(d.join("o/frames/frame_00006.obj").exists());
    assert!(d.join("o/timings.json").exists());
}

#[test]
fn validate_a_bare_mesh() {
    let d = temp_dir("mesh");
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../rainbough/tests/data/meshes/quaternius-willow-y-fork-branch.obj");
    let o = rainbough_in(
        &[
            "validate",
            "--mesh",
            mesh.to_str().unwrap(),
            "--up",
            "y",
            "--unit",
            "m",
            "--json",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // The same mesh read as centimetres is a hundred times smaller but
    // still a branch.
    let o = rainbough_in(
        &["validate", "--mesh", mesh.to_str().unwrap(), "--unit", "cm"],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_missing_scene_file() {
    let d = temp_dir("missing");
    refused(
        &rainbough_in(&["validate", "nope.toml"], &d),
        &["nope.toml"],
    );
    refused(
        &rainbough_in(&["validate", "--mesh", "nope.obj"], &d),
        &["nope.obj"],
    );
    refused(
        &rainbough_in(&["validate", "--builtin", "forest"], &d),
        &["forest", "default"],
    );
}

fn scene_error(name: &str, text: &str, needles: &[&str]) {
    let d = temp_dir(name);
    std::fs::write(d.join("s.toml"), text).unwrap();
    refused(&rainbough_in(&["validate", "s.toml"], &d), needles);
}

#[test]
fn malformed_toml_names_line_and_column() {
    scene_error(
        "malformed",
        "name = \"x\"\n[simulation\nduration = 2\n",
        &["s.toml:2:"],
    );
}

#[test]
fn unknown_field_suggests_the_nearest() {
    scene_error(
        "unknown",
        "[wood]\nyoungs_modulos = 1e9\n",
        &[
            "s.toml:2:1",
            "youngs_modulos",
            "did you mean `youngs_modulus`",
        ],
    );
}

#[test]
fn wrong_type() {
    scene_error(
        "type",
        "[simulation]\nduration = \"long\"\n",
        &["s.toml:2:", "string"],
    );
}

#[test]
fn out_of_range_and_non_finite_numbers() {
    scene_error(
        "range",
        "[simulation]\nduration = -1.0\n",
        &["s.toml", "simulation.duration", "-1"],
    );
    scene_error(
        "nan",
        "[wood]\ndensity = nan\n",
        &["s.toml", "wood.density", "NaN"],
    );
    scene_error(
        "res",
        "[[leaves]]\nresolution = 8192\n",
        &["s.toml", "leaves[0].resolution", "4096"],
    );
    scene_error(
        "mem",
        "[[leaves]]\ncount = 100000\nresolution = 4096\n",
        &["s.toml", "memory", "GiB"],
    );
    scene_error(
        "poke",
        "[simulation]\npokes = [{ time = 0.1, leaf = 9, impulse = [0.0, 0.0, 1.0] }]\n",
        &["pokes[0].leaf"],
    );
}

fn obj_error(name: &str, obj: &str, needles: &[&str]) {
    let d = temp_dir(name);
    std::fs::write(d.join("m.obj"), obj).unwrap();
    refused(&rainbough_in(&["validate", "--mesh", "m.obj"], &d), needles);
}

#[test]
fn bad_meshes() {
    obj_error(
        "noface",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\n",
        &["m.obj", "no", "faces"],
    );
    obj_error(
        "nan",
        "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
        &["m.obj", "line 3", "non-finite"],
    );
    obj_error(
        "index",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n",
        &["m.obj", "line 4", "vertex 7"],
    );
    // A long thin strip, but only four vertices.
    obj_error(
        "small",
        "v 0 0 0\nv 0.1 0 0\nv 0 5 0\nv 0.1 5 0\nf 1 2 4\nf 1 4 3\n",
        &["m.obj", "distinct vertices"],
    );
    // A sphere is too round to be a branch.
    let mut sphere = String::new();
    let (n, m) = (16, 12);
    for i in 0..=m {
        let th = std::f64::consts::PI * i as f64 / m as f64;
        for j in 0..n {
            let ph = std::f64::consts::TAU * j as f64 / n as f64;
            sphere += &format!(
                "v {} {} {}\n",
                th.sin() * ph.cos(),
                th.cos(),
                th.sin() * ph.sin()
            );
        }
    }
    for i in 0..m {
        for j in 0..n {
            let a = i * n + j + 1;
            let b = i * n + (j + 1) % n + 1;
            sphere += &format!("f {a} {b} {} {}\n", b + n, a + n);
        }
    }
    obj_error("round", &sphere, &["m.obj", "too round"]);
}

#[test]
fn bad_leaf_textures() {
    let d = temp_dir("png");
    std::fs::write(d.join("notpng.png"), "hello").unwrap();
    image::RgbaImage::new(16, 16)
        .save(d.join("small.png"))
        .unwrap();
    std::fs::write(
        d.join("a.toml"),
        "[[leaves]]\noutline_png = \"notpng.png\"\n",
    )
    .unwrap();
    refused(
        &rainbough_in(&["validate", "a.toml"], &d),
        &["notpng.png", "not a PNG"],
    );
    std::fs::write(d.join("b.toml"), "[[leaves]]\ncolour_png = \"small.png\"\n").unwrap();
    refused(
        &rainbough_in(&["validate", "b.toml"], &d),
        &["small.png", "16 x 16", "128 x 128"],
    );
    // A full-size PNG with an alpha outline works.
    let mut img = image::RgbaImage::new(128, 128);
    for (x, y, p) in img.enumerate_pixels_mut() {
        let (u, v) = (x as f64 / 128.0, (y as f64 / 128.0 - 0.5) * 2.0);
        let inside = v.abs() < (u * (1.0 - u)).sqrt() * 2.0;
        *p = image::Rgba([40, 120, 30, if inside { 255 } else { 0 }]);
    }
    img.save(d.join("outline.png")).unwrap();
    std::fs::write(
        d.join("c.toml"),
        "[[leaves]]\noutline_png = \"outline.png\"\n",
    )
    .unwrap();
    let o = rainbough_in(&["validate", "c.toml"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn an_output_path_that_is_a_file_is_refused_before_running() {
    let d = temp_dir("outfile");
    std::fs::write(d.join("afile"), "x").unwrap();
    refused(
        &rainbough_in(&["run", "--builtin", "single-leaf", "--out", "afile"], &d),
        &["afile", "is a file"],
    );
    std::fs::create_dir_all(d.join("adir")).unwrap();
    refused(&rainbough_in(&["init", "adir"], &d), &["adir", "folder"]);
}

#[test]
fn an_explicit_integrator_with_dashpots_is_refused_at_once() {
    // Kelvin-Voigt dashpots under symplectic Euler need nanosecond steps:
    // the scene is refused before the run (bad input, exit 2), saying what
    // to do, instead of running for hours.
    let d = temp_dir("explicit");
    std::fs::write(
        d.join("s.toml"),
        "[model]\nintegrator = \"symplectic-euler\"\n",
    )
    .unwrap();
    let o = rainbough_in(
        &[
            "run",
            "s.toml",
            "--duration",
            "0.5",
            "--render",
            "none",
            "--out",
            "o",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("model.damping = \"mass\""),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("o/summary.json").exists());
    // With mass damping it runs.
    std::fs::write(
        d.join("m.toml"),
        "[model]\nintegrator = \"symplectic-euler\"\ndamping = \"mass\"\n",
    )
    .unwrap();
    let o = rainbough_in(
        &[
            "run",
            "m.toml",
            "--duration",
            "0.1",
            "--render",
            "none",
            "--out",
            "o2",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// An OBJ tube (closed sides, open ends) along y from `base` up `height`,
/// tilted by `lean` toward +x, with its vertices numbered from `first`.
fn tube_obj(base: [f64; 3], height: f64, lean: f64, radius: f64, first: usize) -> String {
    let (sides, loops) = (10, 8);
    let mut s = String::new();
    for i in 0..loops {
        let t = i as f64 / (loops - 1) as f64;
        for j in 0..sides {
            let a = std::f64::consts::TAU * j as f64 / sides as f64;
            s += &format!(
                "v {} {} {}\n",
                base[0] + lean * t * height + radius * a.cos(),
                base[1] + t * height,
                base[2] + radius * a.sin()
            );
        }
    }
    for i in 0..loops - 1 {
        for j in 0..sides {
            let a = first + i * sides + j;
            let b = first + i * sides + (j + 1) % sides;
            s += &format!("f {a} {b} {} {}\n", b + sides, a + sides);
        }
    }
    s
}

#[test]
fn a_mesh_in_pieces_keeps_what_touches_and_refuses_debris() {
    let d = temp_dir("pieces");
    // A stem, and a second stem 20 cm away that touches nothing.
    let apart = tube_obj([0.0, 0.0, 0.0], 0.5, 0.0, 0.01, 1)
        + &tube_obj([0.2, 0.0, 0.0], 0.4, 0.0, 0.01, 81);
    std::fs::write(d.join("apart.obj"), &apart).unwrap();
    refused(
        &rainbough_in(&["validate", "--mesh", "apart.obj"], &d),
        &[
            "apart.obj",
            "1 bark piece",
            "140 triangles, 80 vertices",
            "pieces = \"largest\"",
        ],
    );
    // With import.pieces = "largest" the stray stem is dropped, with a
    // warning.
    std::fs::write(
        d.join("largest.toml"),
        "[branch.source.mesh]\nfile = \"apart.obj\"\n[branch.source.mesh.import]\npieces = \"largest\"\n",
    )
    .unwrap();
    let o = rainbough_in(&["validate", "largest.toml"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("dropped 1 bark piece"),
        "{}",
        stderr(&o)
    );
    // A branch pushed into the stem (no shared vertex) is part of it.
    let pierced = tube_obj([0.0, 0.0, 0.0], 0.5, 0.0, 0.01, 1)
        + &tube_obj([-0.005, 0.25, 0.0], 0.3, 0.8, 0.006, 81);
    std::fs::write(d.join("pierced.obj"), &pierced).unwrap();
    let o = rainbough_in(&["validate", "--mesh", "pierced.obj"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
}
