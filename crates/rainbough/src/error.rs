//! Which errors are the user's to fix. The command line maps this to its
//! exit codes: bad input (2) or a failure of the simulation or a tool (1).

use std::error::Error;

use crate::render::tools::ToolError;
use crate::rod::RodError;
use crate::run::RunError;
use crate::scene::SceneError;
use crate::world::WorldError;

/// Whether `error` (one link of a chain; callers walk the chain) says the
/// input was bad: a parameter out of range, a file that cannot be read or
/// parsed, a missing tool. An unstable simulation or a tool that ran and
/// failed is not bad input.
#[must_use]
pub fn is_bad_input(error: &(dyn Error + 'static)) -> bool {
    if let Some(e) = error.downcast_ref::<RodError>() {
        return !matches!(e, RodError::Unstable { .. });
    }
    if let Some(e) = error.downcast_ref::<WorldError>() {
        return e.is_bad_input();
    }
    if let Some(e) = error.downcast_ref::<RunError>() {
        // `RunError::World` is transparent: its source skips the
        // `WorldError`, so it is looked at here.
        return matches!(e, RunError::World(w) if w.is_bad_input());
    }
    if let Some(e) = error.downcast_ref::<ToolError>() {
        return matches!(e, ToolError::Missing { .. });
    }
    error.is::<SceneError>()
}
