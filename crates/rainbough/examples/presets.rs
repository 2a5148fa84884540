//! The same rain on the same branch under the two presets (SPEC.md section
//! 9): `physical` (backward Euler, momentum-conserving impacts, reaction
//! forces of the water, Furmidge's retention) and `paper` (the published
//! method's choices: explicit integration, impacts that hand over
//! (1 - eps) of the drop's energy, pressure P = -G2 scaled by d / L, a
//! constant hydrophilic force). It prints how far the leaf tips move under
//! each.
//!
//! Run with `cargo run --release -p rainbough --example presets [SECONDS]`.

use rainbough::rain::Schedule;
use rainbough::scene::Preset;
use rainbough::scene::builtin::builtin;
use rainbough::world::World;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(2.0);
    println!("single-leaf scene settled for 2 s, then {seconds} s of a steady 40 mm/h, seed 1");
    println!(
        "{:<10} {:>9} {:>8} {:>8} {:>16} {:>16}",
        "preset", "impacts", "merges", "drips", "mean tip (mm)", "largest tip (mm)"
    );
    let mut means = Vec::new();
    for preset in [Preset::Physical, Preset::Paper] {
        let mut scene = builtin("single-leaf")?;
        scene.preset = preset;
        // The same steady downpour under both: the rain-rate schedule (the
        // paper's own would count drops instead).
        scene.rain.schedule = Some(Schedule::RainRate);
        scene.rain.peak_time = 0.0;
        scene.rain.spread = 1e3;
        scene.simulation.duration = seconds;
        let mut world = World::build(&scene, "single-leaf")?;
        // Settle under gravity first, dry, so that only the rain moves it.
        let rain = std::mem::replace(&mut world.rain.params.enabled, false);
        while world.time() < 2.0 {
            world.step_frame()?;
        }
        world.rain.params.enabled = rain;
        let rest = world.leaf_apices()[0];
        let (mut sum, mut largest, mut n) = (0.0, 0.0f64, 0);
        while world.time() < 2.0 + seconds {
            world.step_frame()?;
            let d = world.leaf_apices()[0].distance(rest);
            sum += d;
            largest = largest.max(d);
            n += 1;
        }
        let e = world.events;
        let name = if preset == Preset::Paper {
            "paper"
        } else {
            "physical"
        };
        let mean = sum / n as f64;
        means.push(mean);
        println!(
            "{name:<10} {:>9} {:>8} {:>8} {:>16.3} {:>16.3}",
            e.impacts,
            e.merges,
            e.drips,
            mean * 1e3,
            largest * 1e3
        );
    }
    println!(
        "the paper's tips move {:.1} times as far on average",
        means[1] / means[0].max(f64::MIN_POSITIVE)
    );
    Ok(())
}
