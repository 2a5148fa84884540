//! Bad input gets a clear error naming what was wrong, never a panic.

use glam::DVec3;
use rainbough::rod::{RingId, RodError, RodMaterial, RodParams, RodSpec, RodSystem};

fn system() -> RodSystem {
    RodSystem::new(RodParams::default()).unwrap()
}

fn spec() -> RodSpec {
    RodSpec::straight(
        DVec3::ZERO,
        DVec3::X * 0.3,
        10,
        2.5e-3,
        RodMaterial::default(),
    )
}

fn err(spec: RodSpec) -> String {
    system()
        .add_rod(spec)
        .expect_err("must be refused")
        .to_string()
}

#[test]
fn too_few_skeleton_points() {
    let mut s = spec();
    s.skeleton.truncate(1);
    s.radii.truncate(1);
    assert!(err(s).contains("at least 2 skeleton points"));
}

#[test]
fn repeated_skeleton_point() {
    let mut s = spec();
    s.skeleton[4] = s.skeleton[3];
    let msg = err(s);
    assert!(msg.contains("point 4 repeats point 3"), "{msg}");
}

#[test]
fn non_finite_point_and_radius() {
    let mut s = spec();
    s.skeleton[2].y = f64::NAN;
    assert!(err(s).contains("skeleton point 2 is not finite"));
    let mut s = spec();
    s.radii[5] = -1e-3;
    assert!(err(s).contains("radius 5 is -0.001"));
    let mut s = spec();
    s.radii[0] = f64::INFINITY;
    assert!(err(s).contains("radius 0"));
}

#[test]
fn radii_count_must_match() {
    let mut s = spec();
    s.radii.pop();
    assert!(err(s).contains("10 radii for 11 skeleton points"));
}

#[test]
fn skeleton_folding_back() {
    let mut s = spec();
    s.skeleton[6] = s.skeleton[4] + DVec3::new(0.001, 0.001, 0.0);
    assert!(err(s).contains("turns back on itself"));
}

#[test]
fn bad_material_values_name_the_field() {
    for (field, set) in [
        (
            "youngs_modulus",
            Box::new(|m: &mut RodMaterial| m.youngs_modulus = 0.0) as Box<dyn Fn(&mut RodMaterial)>,
        ),
        (
            "youngs_modulus",
            Box::new(|m: &mut RodMaterial| m.youngs_modulus = f64::NAN),
        ),
        (
            "density",
            Box::new(|m: &mut RodMaterial| m.density = -900.0),
        ),
        (
            "poisson_ratio",
            Box::new(|m: &mut RodMaterial| m.poisson_ratio = 0.7),
        ),
        (
            "shear_modulus",
            Box::new(|m: &mut RodMaterial| m.shear_modulus = Some(0.0)),
        ),
        (
            "damping_ratio",
            Box::new(|m: &mut RodMaterial| m.damping_ratio = -0.1),
        ),
    ] {
        let mut s = spec();
        set(&mut s.material);
        let msg = err(s);
        assert!(msg.starts_with(&format!("invalid {field}:")), "{msg}");
    }
}

#[test]
fn attaching_to_a_missing_or_distant_ring() {
    let mut sys = system();
    let e = sys.add_rod(spec().attached_to(RingId(99))).unwrap_err();
    assert_eq!(
        e,
        RodError::NoSuch {
            kind: "ring",
            index: 99
        }
    );
    let parent = sys.add_rod(spec()).unwrap();
    let ring = sys.rod(parent).unwrap().rings[5];
    let far = RodSpec::straight(
        DVec3::new(0.1, 0.5, 0.0),
        DVec3::new(0.1, 0.8, 0.0),
        5,
        1e-3,
        RodMaterial::default(),
    );
    let msg = sys.add_rod(far.attached_to(ring)).unwrap_err().to_string();
    assert!(msg.contains("from the centre of ring"), "{msg}");
}

#[test]
fn non_positive_time_step() {
    let mut sys = system();
    sys.add_rod(spec()).unwrap();
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let msg = sys.step(dt).unwrap_err().to_string();
        assert!(msg.starts_with("invalid dt:"), "{msg}");
    }
}

#[test]
fn bad_params() {
    let p = RodParams {
        back_spring_ratio: -1.0,
        ..RodParams::default()
    };
    assert!(
        RodSystem::new(p)
            .unwrap_err()
            .to_string()
            .contains("back_spring_ratio")
    );
    let p = RodParams {
        gravity: DVec3::new(0.0, f64::NAN, 0.0),
        ..RodParams::default()
    };
    assert!(
        RodSystem::new(p)
            .unwrap_err()
            .to_string()
            .contains("gravity")
    );
}

#[test]
fn bad_prism_point() {
    let mut sys = system();
    let rod = sys.add_rod(spec()).unwrap();
    assert!(sys.prism_point_weights(rod, 10, 0, 0.5, 0.5).is_err());
    assert!(sys.prism_point_weights(rod, 0, 3, 0.5, 0.5).is_err());
    assert!(
        sys.prism_point_weights(rod, 0, 0, 1.5, 0.5)
            .unwrap_err()
            .to_string()
            .contains("invalid u")
    );
}
