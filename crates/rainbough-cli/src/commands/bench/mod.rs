//! `rainbough bench ...`: the benchmarks, in the families of the library's
//! `bench` module.

pub mod rain;
pub mod rod;
pub mod speed;

use crate::bad_input;

/// Refuses a time step outside (0, 1] s.
fn check_step(dt: f64) -> anyhow::Result<()> {
    if dt.is_finite() && dt > 0.0 && dt <= 1.0 {
        Ok(())
    } else {
        Err(bad_input(format!("--dt {dt}: expected a step in (0, 1] s")))
    }
}
