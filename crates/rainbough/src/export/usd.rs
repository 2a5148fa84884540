//! USD (placeholder while the writer is built).
use std::path::Path;

use crate::export::ExportError;
use crate::export::recording::Recording;
use crate::world::World;

/// Writes the recorded animation as USD text.
pub fn write_usda(
    _world: &World,
    _rec: &Recording,
    _dir: &Path,
    _name: &str,
) -> Result<(), ExportError> {
    Ok(())
}
