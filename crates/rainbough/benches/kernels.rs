//! Criterion benches of the hot kernels, named by what runs and how big.
//! `cargo bench -p rainbough` measures them; `cargo test --benches` runs
//! each once as a check. Whole-frame figures against the paper come from
//! `rainbough bench table1` and `rainbough bench tree`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DVec2, DVec3};
use rainbough::bench::speed::{configure, tree_scene};
use rainbough::leaf::{LeafParams, LeafTemplate};
use rainbough::rod::Integrator;
use rainbough::scene::builtin::builtin;
use rainbough::water::maps::LeafMaps;
use rainbough::water::{LeafMotion, LeafWater, WaterParams};
use rainbough::world::World;

fn world(name: &str, integrator: Option<Integrator>) -> World {
    let mut scene = if name == "tree" {
        tree_scene(1000).expect("the tree builds")
    } else {
        builtin(name).expect("a built-in scene")
    };
    scene.model.integrator = integrator;
    configure(&mut scene, 128, 0.0);
    World::build(&scene, name).expect("the scene builds")
}

fn rods(c: &mut Criterion) {
    let mut g = c.benchmark_group("rods");
    g.sample_size(20);
    let mut w = world("table1-2", Some(Integrator::BackwardEuler));
    let nodes = w.rods.node_count();
    g.bench_function(format!("backward_euler_step/table1-2/{nodes}_nodes"), |b| {
        b.iter(|| w.rods.step(black_box(1.0 / 300.0)).expect("stable"));
    });
    let mut w = world("table1-2", Some(Integrator::SymplecticEuler));
    let h = 0.9 * w.rods.explicit_stability_limit();
    g.bench_function(
        format!("symplectic_euler_substep/table1-2/{nodes}_nodes"),
        |b| {
            b.iter(|| w.rods.step(black_box(h)).expect("stable"));
        },
    );
    let mut w = world("tree", None);
    let nodes = w.rods.node_count();
    g.bench_function(format!("backward_euler_step/tree/{nodes}_nodes"), |b| {
        b.iter(|| w.rods.step(black_box(1.0 / 30.0)).expect("stable"));
    });
    g.finish();
}

/// A leaf with `count` drops landed on a grid across its blade.
fn wet_leaf(count: usize, resolution: usize) -> (LeafTemplate, WaterParams, LeafWater) {
    let params = LeafParams {
        resolution,
        ..LeafParams::default()
    };
    let template = LeafTemplate::new(&params, Path::new(".")).expect("the leaf builds");
    let water = WaterParams::default();
    let mut lw = LeafWater::default();
    let side = (count as f64).sqrt().ceil() as usize;
    for k in 0..count {
        let (i, j) = (k % side, k / side);
        let q = DVec2::new(
            params.length * (0.2 + 0.6 * (i as f64 + 0.5) / side as f64),
            params.width * (0.4 * ((j as f64 + 0.5) / side as f64) - 0.2),
        );
        lw.land(&template, &water, q, 5e-9, 0.0);
    }
    (template, water, lw)
}

fn water(c: &mut Criterion) {
    let mut g = c.benchmark_group("water");
    let (template, params, mut lw) = wet_leaf(20, 256);
    let gravity = DVec3::new(0.0, -3.0, -9.3);
    let motion = LeafMotion::default();
    let mut t = 0.0;
    g.bench_function("leaf_step/20_drops", |b| {
        b.iter(|| {
            let mut out = Vec::new();
            lw.step(
                &template,
                &params,
                rainbough::scene::RetentionModel::Furmidge,
                gravity,
                &motion,
                1.0 / 300.0,
                t,
                &mut out,
            );
            t += 1.0 / 300.0;
            black_box(out.len())
        });
    });
    for res in [128, 512] {
        let (template, params, lw) = wet_leaf(20, res);
        let mut maps = LeafMaps::new(res);
        let mut now = 0.0;
        g.bench_function(format!("maps_update/{res}_cells/20_resting_drops"), |b| {
            b.iter(|| {
                now += 1.0 / 30.0;
                maps.update(black_box(&lw), &template, &params, now);
            });
        });
        g.bench_function(
            format!("maps_from_scratch/{res}_cells/20_resting_drops"),
            |b| {
                b.iter(|| black_box(lw.height_map(&template, &params)));
            },
        );
    }
    g.finish();
}

fn frames(c: &mut Criterion) {
    let mut g = c.benchmark_group("world");
    g.sample_size(10);
    let mut scene = builtin("table1-2").expect("a built-in scene");
    scene.model.integrator = Some(Integrator::BackwardEuler);
    configure(&mut scene, 128, 200.0);
    let mut w = World::build(&scene, "table1-2").expect("the scene builds");
    for _ in 0..60 {
        w.step_frame().expect("stable");
    }
    g.bench_function("frame/table1-2/128_cells/200_drops_per_s", |b| {
        b.iter(|| w.step_frame().expect("stable"));
    });
    g.finish();
}

criterion_group!(benches, rods, water, frames);
criterion_main!(benches);
