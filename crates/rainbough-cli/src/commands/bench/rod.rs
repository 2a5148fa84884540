//! `rainbough bench rod`: a cantilever against beam theory.

use anyhow::Context as _;
use rainbough::bench::rod::{CantileverConfig, CantileverMode, CantileverResult, run_cantilever};

use crate::args::RodBench;

pub fn rod(args: &RodBench) -> anyhow::Result<()> {
    let cfg = CantileverConfig::from(args);
    let result = run_cantilever(&cfg).with_context(|| {
        format!(
            "cantilever benchmark ({} mode, {} elements)",
            cfg.mode.name(),
            cfg.elements
        )
    })?;
    print(&result, cfg.mode, args.json);
    Ok(())
}

/// What the measured value is called, its unit, and its JSON key.
fn measured(mode: CantileverMode) -> (&'static str, &'static str, &'static str) {
    match mode {
        CantileverMode::Freq => ("first natural frequency", "Hz", "f1_hz"),
        CantileverMode::Twist => ("tip twist", "rad", "twist_rad"),
        CantileverMode::Sag | CantileverMode::TipLoad => {
            ("tip deflection", "m", "tip_deflection_m")
        }
    }
}

fn print(r: &CantileverResult, mode: CantileverMode, json: bool) {
    let (label, unit, key) = measured(mode);
    out!(
        "cantilever {} with {} elements, {}",
        r.mode,
        r.elements,
        r.integrator
    );
    out!("  {label:<24} {:.6e} {unit}", r.value);
    out!("  {:<24} {:.6e} {unit}", "Euler-Bernoulli", r.reference);
    out!("  {:<24} {:+.4} %", "relative error", r.rel_error * 100.0);
    out!(
        "  {:<24} {:.3e} s (substep {:.3e} s)",
        "time step",
        r.dt,
        r.substep_dt
    );
    out!(
        "  {:<24} {:.3} s simulated in {:.3} s",
        "time",
        r.sim_time,
        r.wall_s
    );
    out!(
        "  {:<24} {:.4} s per simulated s",
        "speed",
        r.wall_per_sim_s
    );
    if let Some(z) = r.damping_ratio {
        out!("  {:<24} {z:.5}", "damping ratio");
    }
    if json {
        // The documented keys name the value by what it measures and give
        // the tip speed's unit; `CantileverResult`'s fields do not (yet).
        let mut v = serde_json::to_value(r).expect("results serialise");
        let obj = v.as_object_mut().expect("a struct serialises to an object");
        for (field, documented) in [("value", key), ("final_tip_speed", "final_tip_speed_m_s")] {
            if let Some(x) = obj.remove(field) {
                obj.insert(documented.to_string(), x);
            }
        }
        crate::output::json(&v);
    }
}
