//! The sag-free rest state (SPEC.md section 2, "Rest state"): a modelled
//! branch is the shape it has under gravity, so with no rain nothing moves.
//!
//! Expected numbers: the issue that asked for it sets the bar at no node
//! faster than 1 mm/s and no leaf apex more than 1 mm from its modelled
//! place over one simulated second. The solve balances the weights at the
//! modelled geometry exactly, so the measured figures are rounding
//! (1e-8 m/s and below). Under `simulation.start = "rest"` the same scenes
//! sag by centimetres, which shows the check can fail.

use std::path::Path;

use rainbough::mesh::MeshImport;
use rainbough::scene::builtin::builtin;
use rainbough::scene::{BranchSource, MeshBranch, Preset, Scene, StartState};
use rainbough::skeleton::SkeletonParams;
use rainbough::world::{World, WorldError};

/// Largest node speed allowed at rest, m/s.
const STILL_SPEED: f64 = 1e-3;
/// Largest leaf apex displacement allowed at rest, m.
const STILL_TIP: f64 = 1e-3;

/// Largest node speed and apex displacement over `seconds`.
fn motion(scene: &Scene, seconds: f64) -> (f64, f64) {
    let mut world = World::build(scene, &scene.name).unwrap();
    let apices = world.leaf_apices();
    let (mut speed, mut tip) = (0.0f64, 0.0f64);
    while world.time() < seconds - 1e-9 {
        world.step_frame().unwrap();
        speed = speed.max(world.max_speed());
        for (a, b) in world.leaf_apices().iter().zip(&apices) {
            tip = tip.max(a.distance(*b));
        }
    }
    (speed, tip)
}

fn dry(name: &str) -> Scene {
    let mut scene = builtin(name).unwrap();
    scene.rain.enabled = false;
    scene
}

fn forked_limb() -> Scene {
    let mut scene = dry("default");
    scene.name = "quaternius-dead-tree-forked.obj".into();
    scene.branch.source = BranchSource::Mesh(MeshBranch {
        file: Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/meshes/quaternius-dead-tree-forked.obj"),
        import: MeshImport::default(),
        skeleton: SkeletonParams::default(),
    });
    scene
}

#[test]
fn scenes_without_rain_stay_in_their_modelled_shape() {
    let mut paper = dry("default");
    paper.name = "default (paper preset)".into();
    paper.preset = Preset::Paper;
    for scene in [dry("default"), paper, dry("tree"), forked_limb()] {
        let (speed, tip) = motion(&scene, 1.0);
        eprintln!(
            "{}: sag-free, largest node speed {speed:.2e} m/s, largest apex move {tip:.2e} m",
            scene.name
        );
        assert!(speed < STILL_SPEED, "{}: {speed} m/s", scene.name);
        assert!(tip < STILL_TIP, "{}: {tip} m", scene.name);
    }
}

#[test]
fn the_unloaded_start_sags_as_the_paper_does() {
    for mut scene in [dry("default"), forked_limb()] {
        scene.simulation.start = StartState::Rest;
        let (speed, tip) = motion(&scene, 0.3);
        eprintln!(
            "{}: rest start, largest node speed {speed:.2e} m/s, largest apex move {tip:.2e} m",
            scene.name
        );
        assert!(speed > 10.0 * STILL_SPEED, "{}: {speed} m/s", scene.name);
    }
}

#[test]
fn validate_reports_the_prestrain_and_the_sag_it_removes() {
    let scene = dry("default");
    let world = World::build(&scene, "default").unwrap();
    let report = world.sag_free.expect("sag-free is the default start");
    // Wood at E = 10 GPa holds its own weight with strains near 1e-3 to
    // 1e-2 in its stiffest springs; the branch would have fallen by
    // centimetres (the rest start's measured sag).
    assert!(
        report.max_prestrain > 1e-5 && report.max_prestrain < 0.05,
        "{report:?}"
    );
    assert!(report.removed_sag > 1e-3, "{report:?}");
}

#[test]
fn a_branch_too_weak_for_its_shape_is_refused_naming_the_rod() {
    let mut scene = dry("default");
    // Jelly: E = 1 kPa cannot hold a 45 cm branch out horizontally.
    scene.wood.youngs_modulus = 1e3;
    scene.petiole.youngs_modulus = 1e3;
    let err = World::build(&scene, "jelly").err().expect("refused");
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(matches!(err, WorldError::RestState { .. }));
    assert!(err.is_bad_input());
    assert!(
        msg.contains("rod ") && msg.contains("simulation.start"),
        "{msg}"
    );
}
