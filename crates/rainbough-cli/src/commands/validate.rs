//! `rainbough validate`: what a scene builds.

use rainbough::rod::SagFreeReport;
use rainbough::world::WorldCounts;
use serde::Serialize;

use super::{build_world, load_scene};
use crate::args::ValidateArgs;

/// The JSON line: the counts, named by the scene.
#[derive(Serialize)]
struct Validated<'a> {
    scene: &'a str,
    #[serde(flatten)]
    counts: &'a WorldCounts,
    /// `simulation.start`.
    start: &'static str,
    /// Largest spring prestrain of the sag-free rest state.
    max_prestrain: Option<f64>,
    /// How far the branch would have sagged, m.
    removed_sag_m: Option<f64>,
    /// Peak memory of `run` with the scene's defaults, bytes.
    memory_estimate_bytes: u64,
    /// Bytes that run writes.
    disk_estimate_bytes: u64,
}

pub fn validate(args: &ValidateArgs) -> anyhow::Result<()> {
    let (scene, origin) = load_scene(&args.scene)?;
    let world = build_world(&scene, &origin)?;
    let c = world.counts();
    let estimate = rainbough::run::estimate::default_run(&world);
    let model = &world.model;
    out!("{origin}: valid");
    let preset = model.preset.name();
    out!("  preset {preset}, integrator {}", model.integrator.name());
    out!(
        "  rods {} ({} petioles), rings {}, nodes {}, springs {} (+{} back springs)",
        c.rods,
        c.petioles,
        c.rings,
        c.nodes,
        c.springs,
        c.back_springs
    );
    out!("  leaves {}, grid sizes {:?}", c.leaves, c.grid_sizes);
    out!("  mesh vertices {}, facets {}", c.vertices, c.facets);
    out!(
        "  estimates for `run` with the scene's defaults: peak memory {:.1} MiB, disk {}",
        estimate.memory_bytes as f64 / f64::from(1 << 20),
        crate::output::bytes(estimate.disk_bytes)
    );
    match &world.sag_free {
        Some(r) => out!(
            "  start sag-free: largest spring prestrain {:.3} %, sag removed {:.1} mm",
            r.max_prestrain * 100.0,
            r.removed_sag * 1e3
        ),
        None => out!("  start rest (unloaded: the branch sags at t = 0)"),
    }
    if args.json {
        crate::output::json(&Validated {
            scene: &scene.name,
            counts: &c,
            start: scene.simulation.start.name(),
            max_prestrain: world.sag_free.map(|r: SagFreeReport| r.max_prestrain),
            removed_sag_m: world.sag_free.map(|r| r.removed_sag),
            memory_estimate_bytes: estimate.memory_bytes,
            disk_estimate_bytes: estimate.disk_bytes,
        });
    }
    Ok(())
}
