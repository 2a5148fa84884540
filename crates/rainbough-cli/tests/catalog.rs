//! The hostile-input catalog: bad scene files, command-line flags, meshes
//! and init targets, each with the exit code (2: bad input) and a phrase
//! the message must contain, so that every class of bad input found so far
//! stays refused with a message that names its cause.

mod common;

use common::{rainbough_in, refused, temp_dir};

/// Scene files: the text, and what the message must say.
const SCENES: &[(&str, &str)] = &[
    ("name = 5", "expected a string"),
    ("name = \"a\\u0007b\"", "name = \"a\\u{7}b\""),
    ("preset = \"paperish\"", "unknown variant `paperish`"),
    ("[model]\nintegrator = \"rk4\"", "unknown variant `rk4`"),
    (
        "[model]\nback_spring_ratio = -1.0",
        "model.back_spring_ratio = -1",
    ),
    ("[model]\nimpact = \"elastic\"", "unknown variant `elastic`"),
    ("[model]\ndamping = \"none\"", "unknown variant `none`"),
    ("[simulation]\nduration = 0.0", "simulation.duration = 0"),
    (
        "[simulation]\nduration = 1e9",
        "simulation.duration = 1000000000",
    ),
    (
        "[simulation]\nframe_rate = 1e-6",
        "simulation.frame_rate = 0.000001",
    ),
    (
        "[simulation]\nsteps_per_frame = 0",
        "simulation.steps_per_frame = 0",
    ),
    (
        "[simulation]\nsteps_per_frame = 1000000",
        "simulation.steps_per_frame = 1000000",
    ),
    (
        "[simulation]\nstart = \"floating\"",
        "unknown variant `floating`",
    ),
    ("[simulation]\ngravity = [0.0, 0.0]", "invalid length 2"),
    ("[simulation]\nseed = -1", "expected a whole number >= 0"),
    (
        "[simulation]\npokes = [{ time = -1.0, leaf = 0, impulse = [0.0, 0.0, 1.0] }]",
        "simulation.pokes[0].time",
    ),
    (
        "[simulation]\npokes = [{ time = 0.1, leaf = 99, impulse = [0.0, 0.0, 1.0] }]",
        "simulation.pokes[0].leaf = 99",
    ),
    ("[wood]\nyoungs_modulus = -1.0", "wood.youngs_modulus = -1"),
    ("[wood]\nyoungs_modulus = nan", "wood.youngs_modulus = NaN"),
    ("[wood]\ndensity = 0.0", "wood.density = 0"),
    ("[wood]\npoisson_ratio = 0.7", "wood.poisson_ratio = 0.7"),
    ("[wood]\ndamping_ratio = -0.1", "wood.damping_ratio = -0.1"),
    (
        "[petiole]\nyoungs_modulus = 0.0",
        "petiole.youngs_modulus = 0",
    ),
    ("[wood]\nyoungs_modulus = 1e3", "too weak to hold"),
    (
        "[wood]\nyoungs_modulus = 1e300",
        "wood.youngs_modulus = 1e300",
    ),
    ("[wood]\ndensity = 1e30", "wood.density = 1e30"),
    (
        "[branch.source.procedural]\nbase_radius = 1e6",
        "branch.source.procedural.base_radius",
    ),
    (
        "[model]\nintegrator = \"explicit-euler\"\ndamping = \"along-springs\"",
        "too stiff or too damped for an explicit integrator",
    ),
    (
        "[rain]\npeak_rain_rate_mm_h = -5.0",
        "rain.peak_rain_rate_mm_h = -5",
    ),
    (
        "[rain]\npeak_rain_rate_mm_h = 1e9",
        "rain.peak_rain_rate_mm_h = 1000000000",
    ),
    ("[rain]\nspread = 0.0", "rain.spread = 0"),
    ("[rain]\nperturbation = 2.0", "rain.perturbation = 2"),
    ("[rain]\nwind = [1e6, 0.0, 0.0]", "rain.wind"),
    ("[rain]\nshutter = -1.0", "rain.shutter = -1"),
    ("[rain]\nimpact_loss = 1.5", "rain.impact_loss = 1.5"),
    ("[rain]\nheight = -1.0", "rain.height = -1"),
    (
        "[rain.sizes]\nmin_mm = 10.0",
        "missing field `distribution`",
    ),
    (
        "[water]\ncontact_angle_deg = 200.0",
        "water.contact_angle_deg = 200",
    ),
    (
        "[water]\nadvancing_angle_deg = 10.0",
        "water.advancing_angle_deg = 10",
    ),
    (
        "[water]\nreceding_angle_deg = 90.0",
        "water.receding_angle_deg = 90",
    ),
    (
        "[water]\nsurface_tension = 0.0",
        "water.surface_tension = 0",
    ),
    ("[water]\nfriction = -1.0", "water.friction = -1"),
    ("[water]\nattraction = -1.0", "water.attraction = -1"),
    ("[water]\ntail_ratio = 2.0", "water.tail_ratio = 2"),
    ("[water]\ntail_count = 1000", "water.tail_count = 1000"),
    ("[water]\nphi_cap = 0.0", "water.phi_cap = 0"),
    (
        "[water]\ntrace_decay_time = 1.5",
        "water.trace_decay_time = 1.5",
    ),
    ("[[leaves]]\ncount = -1", "expected a whole number >= 0"),
    (
        "[[leaves]]\ncount = 100000000",
        "leaves[].count = 100000000",
    ),
    ("[[leaves]]\nresolution = 3", "leaves[0].resolution = 3"),
    (
        "[[leaves]]\nresolution = 100000",
        "leaves[0].resolution = 100000",
    ),
    ("[[leaves]]\nlength = 0.0", "leaves[0].length = 0"),
    (
        "[[leaves]]\nshape = \"hexagon\"",
        "unknown variant `hexagon`",
    ),
    ("[[leaves]]\noutline_png = \"missing.png\"", "missing.png"),
    ("[branch]\nbark_sides = 2", "branch.bark_sides = 2"),
    (
        "[branch]\npetiole_sides = 1000",
        "branch.petiole_sides = 1000",
    ),
    (
        "[branch.source.procedural]\nlength = -1.0",
        "branch.source.procedural.length = -1",
    ),
    (
        "[branch.source.procedural]\npoints = 1",
        "branch.source.procedural.points = 1",
    ),
    (
        "[branch.source.procedural]\nchildren = 1000",
        "branch.source.procedural.children = 1000",
    ),
    (
        "[branch.source.procedural]\nchild_length_ratio = 2.0",
        "branch.source.procedural.child_length_ratio = 2",
    ),
    (
        "[branch.source.mesh]\nfile = \"missing.obj\"",
        "missing.obj",
    ),
    (
        "[branch.source.mesh]\nfile = \"apart.obj\"",
        "pieces = \"largest\"",
    ),
    (
        "[branch.source.mesh]\nfile = \"apart.obj\"\n[branch.source.mesh.import]\nunit = \"km\"",
        "unknown variant `km`",
    ),
    (
        "[branch.source.mesh]\nfile = \"apart.obj\"\n[branch.source.mesh.import]\npieces = \"all\"",
        "unknown variant `all`",
    ),
    ("[camera]\nwidth = 1", "camera.width = 1"),
    ("[camera]\nfov_deg = 500.0", "camera.fov_deg = 500"),
    ("[output]\nobj_every = -1", "expected a whole number >= 0"),
    ("unknown_field = 1", "unknown field `unknown_field`"),
    (
        "[rain]\npeak_rain_rat_mm_h = 5.0",
        "unknown field `peak_rain_rat_mm_h`",
    ),
    ("this is not toml", "key with no value"),
    // Too weak to carry itself from an unloaded start: found by validate,
    // not 0.2 s into the run.
    (
        "[simulation]\nstart = \"rest\"\n[wood]\nyoungs_modulus = 1e4",
        "too weak to carry its own weight from an unloaded start",
    ),
    // A mesh in metres read as millimetres: the failure that follows says
    // the branch's size and the unit it was read in.
    (
        "[branch.source.mesh]\nfile = \"apart.obj\"\n[branch.source.mesh.import]\nunit = \"mm\"\npieces = \"largest\"",
        "across read in mm (branch.source.mesh.import.unit",
    ),
];

/// A stem, and a second one 20 cm away that touches nothing (y up).
fn apart_obj() -> String {
    let (sides, loops) = (8, 4);
    let mut s = String::new();
    let mut faces = String::new();
    for (k, x) in [0.0f64, 0.2].iter().enumerate() {
        let first = 1 + k * sides * loops;
        for i in 0..loops {
            for j in 0..sides {
                let a = std::f64::consts::TAU * j as f64 / sides as f64;
                s += &format!(
                    "v {} {} {}\n",
                    x + 0.01 * a.cos(),
                    0.15 * i as f64,
                    0.01 * a.sin()
                );
            }
        }
        for i in 0..loops - 1 {
            for j in 0..sides {
                let a = first + i * sides + j;
                let b = first + i * sides + (j + 1) % sides;
                faces += &format!("f {a} {b} {} {}\n", b + sides, a + sides);
            }
        }
    }
    s + &faces
}

#[test]
fn every_bad_scene_is_refused_naming_its_cause() {
    let d = temp_dir("catalog");
    std::fs::write(d.join("apart.obj"), apart_obj()).unwrap();
    for (i, (text, phrase)) in SCENES.iter().enumerate() {
        let name = format!("s{i}.toml");
        std::fs::write(d.join(&name), text).unwrap();
        refused(&rainbough_in(&["validate", &name], &d), &[phrase]);
    }
}

#[test]
fn bad_flags_are_refused_naming_the_flag() {
    let d = temp_dir("catalog-flags");
    for (args, phrase) in [
        (&["run", "--threads", "0"][..], "--threads"),
        (&["run", "--threads", "100000"], "1..=1024"),
        (&["run", "--jobs", "100000"], "--jobs"),
        (&["run", "--width", "1"], "--width"),
        (&["run", "--height", "100000"], "--height"),
        (&["run", "--duration=-1", "--quiet"], "duration"),
        (&["run", "--render", "blender"], "blender"),
        (&["run", "--builtin", "forest"], "forest"),
        (&["run", "--mesh", "m.obj", "--unit", "km"], "km"),
        (&["run", "--mesh", "m.obj", "--up", "x"], "--up"),
        (&["run", "--quality", "ultra"], "ultra"),
        (
            &["validate", "--builtin", "default", "--mesh", "m.obj"],
            "cannot be used with",
        ),
        (&["bench", "rod", "--elements", "1"], "elements"),
        (&["bench", "rod", "--mode", "bend"], "bend"),
        (&["bench", "rod", "--integrator", "rk4"], "rk4"),
        (&["bench", "tree", "--leaves", "0"], "leaves"),
        (&["bench", "tree", "--threads", "2000"], "--threads"),
        (&["render", "nowhere"], "nowhere"),
        (&["fly"], "fly"),
    ] {
        refused(&rainbough_in(args, &d), &[phrase]);
    }
}

#[test]
fn init_writes_only_regular_files() {
    let d = temp_dir("catalog-init");
    std::fs::create_dir_all(d.join("folder")).unwrap();
    refused(
        &rainbough_in(&["init", "folder"], &d),
        &["folder", "folder; give a file name"],
    );
    std::fs::write(d.join("taken.toml"), "x").unwrap();
    refused(
        &rainbough_in(&["init", "taken.toml"], &d),
        &["taken.toml", "--force"],
    );
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(d.join("taken.toml"), d.join("link.toml")).unwrap();
        refused(
            &rainbough_in(&["init", "link.toml", "--force"], &d),
            &["link.toml", "not a regular file"],
        );
        assert_eq!(std::fs::read_to_string(d.join("taken.toml")).unwrap(), "x");
    }
}
