//! `rainbough bench terminal-velocity` and `bench rain`: falling drops.

use anyhow::Context as _;
use rainbough::bench::rain::{RainBenchResult, rain_scaling, terminal_velocity};
use rainbough::rain::MAX_DROPS_IN_AIR;
use rainbough::rain::drag::{MAX_DIAMETER, MIN_DIAMETER};
use rainbough::scene::builtin::builtin;
use serde::Serialize;

use super::check_step;
use crate::args::{RainBench, TerminalBench};
use crate::bad_input;
use crate::commands::set_threads;

pub fn terminal(args: &TerminalBench) -> anyhow::Result<()> {
    let (lo, hi) = (MIN_DIAMETER * 1e3, MAX_DIAMETER * 1e3);
    if !(args.diameter_mm.is_finite() && (lo..=hi).contains(&args.diameter_mm)) {
        return Err(bad_input(format!(
            "--diameter-mm {}: expected a diameter in [{lo}, {hi}] mm",
            args.diameter_mm
        )));
    }
    check_step(args.dt)?;
    let mut r = terminal_velocity(args.diameter_mm * 1e-3, args.dt);
    // Report the diameter as given, not as it round-trips through metres.
    r.diameter_mm = args.diameter_mm;
    out!(
        "drop of {} mm falling from rest in still air",
        r.diameter_mm
    );
    out!(
        "  {:<24} {:.4} m/s (settled after {:.2} s)",
        "terminal velocity",
        r.terminal_velocity_m_s,
        r.settle_time_s
    );
    match (r.reference_m_s, r.rel_error) {
        (Some(v), Some(e)) => {
            out!("  {:<24} {v:.4} m/s", "Gunn-Kinzer (1949)");
            out!("  {:<24} {:+.3} %", "relative error", e * 100.0);
        }
        _ => out!("  Gunn-Kinzer (1949) measured 0.1 to 5.8 mm only: no reference"),
    }
    if args.json {
        crate::output::json(&r);
    }
    Ok(())
}

/// The JSON line of `bench rain`.
#[derive(Serialize)]
struct RainReport<'a> {
    #[serde(flatten)]
    result: &'a RainBenchResult,
    threads: usize,
}

pub fn rain(args: &RainBench) -> anyhow::Result<()> {
    set_threads(args.threads)?;
    if args.drops as f64 > MAX_DROPS_IN_AIR {
        return Err(bad_input(format!(
            "--drops {}: at most {MAX_DROPS_IN_AIR} drops fit the benchmark's memory",
            args.drops
        )));
    }
    let scene = builtin(&args.builtin)?;
    let dt = args
        .dt
        .unwrap_or(1.0 / scene.simulation.frame_rate / scene.steps_per_frame() as f64);
    check_step(dt)?;
    let origin = format!("built-in scene {}", args.builtin);
    eprintln!(
        "building {origin} and filling the air with {} drops ...",
        args.drops
    );
    let r = rain_scaling(&scene, &origin, args.drops, args.steps, 5, dt)
        .with_context(|| format!("rain benchmark on {origin}"))?;
    let threads = rayon::current_num_threads();
    out!(
        "rain on {}: {} drops in the air, {} leaves, {} triangles, {threads} threads",
        r.scene,
        r.drops,
        r.leaves,
        r.triangles
    );
    out!("  {:<26} {:.3e} s", "time step", r.dt);
    out!("  {:<26} {:.1}", "impacts per step", r.impacts_per_step);
    out!("  {:<26} {:.3} ms", "advance drops", r.rain_s * 1e3);
    out!(
        "  {:<26} {:.3} ms ({:.0} ns per drop)",
        "collide",
        r.collide_s * 1e3,
        r.collide_per_drop_s * 1e9
    );
    out!("  {:<26} {:.3} ms", "impacts", r.impacts_s * 1e3);
    out!(
        "  {:<26} {:.3} ms",
        "rain stages together",
        r.rain_stages_s * 1e3
    );
    out!("  {:<26} {:.3} ms", "whole step", r.step_s * 1e3);
    if args.json {
        crate::output::json(&RainReport {
            result: &r,
            threads,
        });
    }
    Ok(())
}
